#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time on a
# copy of its committed corpus (fuzz/corpus/<target>/). Fails on any crash, sanitizer report or
# leak. The targets run side by side. Usage: scripts/run-fuzzers.sh [SECONDS_PER_TARGET|--build-only]
# (default 60; --build-only builds the targets and runs nothing)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
[[ $seconds == --build-only || $seconds =~ ^[1-9][0-9]*$ ]] ||
  { echo "run-fuzzers.sh: '$seconds' is neither a number of seconds nor --build-only" >&2; exit 2; }
cmake --preset fuzz > /dev/null
cmake --build build-fuzz -j "${HLMPC_JOBS:-$(nproc)}"
[[ $seconds != --build-only ]] || { echo "fuzzers: built"; exit 0; }
# The targets run at once (one core each), each into its own log, printed when both are done.
targets=(json_instance policy_file)
pids=()
for target in "${targets[@]}"; do
  work=build-fuzz/corpus-$target
  rm -rf "$work"
  cp -r "fuzz/corpus/$target" "$work"
  echo "fuzzing $target for $seconds s"
  build-fuzz/bin/hlmpc-fuzz-$target -max_total_time="$seconds" -max_len=65536 -timeout=10 \
    -print_final_stats=1 -artifact_prefix=build-fuzz/ "$work" > "build-fuzz/$target.log" 2>&1 &
  pids+=($!)
done
failed=0
for i in "${!targets[@]}"; do
  status=0
  wait "${pids[$i]}" || status=$?
  echo "== ${targets[$i]} (exit status $status)"
  tail -n 12 "build-fuzz/${targets[$i]}.log"
  (( status == 0 )) || failed=1
done
(( failed == 0 )) || { echo "a fuzzer failed: build-fuzz/*.log, build-fuzz/crash-*" >&2; exit 1; }
echo "fuzzers: no crash, no sanitizer report, no leak"
