#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for a bounded time on a
# copy of its committed corpus (fuzz/corpus/<target>/). Fails on any crash, sanitizer report or
# leak. Usage: scripts/run-fuzzers.sh [SECONDS_PER_TARGET]   (default 60)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
cmake --preset fuzz > /dev/null
cmake --build build-fuzz -j "${HLMPC_JOBS:-$(nproc)}"
for target in json_instance policy_file; do
  work=build-fuzz/corpus-$target
  rm -rf "$work"
  cp -r "fuzz/corpus/$target" "$work"
  echo "fuzzing $target for $seconds s"
  build-fuzz/bin/hlmpc-fuzz-$target -max_total_time="$seconds" -max_len=65536 -timeout=10 \
    -print_final_stats=1 -artifact_prefix=build-fuzz/ "$work" 2>&1 | tail -n 12
done
echo "fuzzers: no crash, no sanitizer report, no leak"
