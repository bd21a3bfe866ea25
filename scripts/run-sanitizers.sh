#!/usr/bin/env bash
# Sanitizer runs (presets in CMakePresets.json):
#   asan       the unit tests (hlmpc_tests, hlmpc_parallel_tests) under AddressSanitizer +
#              UndefinedBehaviorSanitizer
#   asan-full  the whole CTest suite (programs included) under ASan + UBSan (slow to build)
#   tsan       the tests that start threads (tests/parallel/threads.test.cpp) under ThreadSanitizer
#   all        asan and tsan
#              and, where SUMO is installed, the SUMO co-simulation's tests (hlmpc_sumo_tests; leaks
#              inside SUMO's own libraries suppressed: scripts/lsan-sumo.supp)
#   ci         what CI runs within its time budget: asan without its five slowest cases (solver
#              stress, SLSQP cold start, the decision search's end-to-end case, the rate-limited
#              evaluation, the decision environment's equality with run_episode) and without the
#              threaded tests (hlmpc_parallel_tests, not built), in shards, and tsan on the
#              determinism tests (five cases)
#   ci-asan    the first half of ci (its asan part), ci-tsan the second: .ci/run runs them side by
#              side
# Usage: scripts/run-sanitizers.sh [asan|asan-full|tsan|all|ci|ci-asan|ci-tsan]   (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
case $what in
  asan|asan-full|tsan|all|ci|ci-asan|ci-tsan) ;;
  *) echo "run-sanitizers.sh: unknown run '$what' (use asan, asan-full, tsan, all, ci, ci-asan or ci-tsan)" >&2
     exit 2 ;;
esac
jobs=${HLMPC_JOBS:-$(nproc)}
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
export TSAN_OPTIONS=halt_on_error=1
slow='SLSQP from a cold start*,stress: extreme*,decision search: finds*,an evaluation with the rate-limited MPC*,the decision environment: a policy*'

# Runs the doctest program $1 with the filters that follow in shards, at most $jobs at once: each
# shard is a range of one shuffled order (the same in every shard, so that together they run each
# case once). There are up to six shards per core, each started when one ends, so that one shard
# that draws the slow cases does not keep a core idle while the other waits. Fails when a shard
# fails, after printing every shard.
run_sharded() {
  local program=$1
  shift
  local count
  count=$("$program" "$@" --count | sed -n 's/.*passing the current filters: \([0-9]*\).*/\1/p')
  [[ -n $count ]] || { echo "could not count the test cases of $program" >&2; return 1; }
  (( count > 0 )) || { echo "no test case of $program passes the filters $*" >&2; return 1; }
  local shards=$(( 6 * jobs < count ? 6 * jobs : count ))
  local per=$(( (count + shards - 1) / shards )) failed=0 running=0
  shards=$(( (count + per - 1) / per ))
  for (( shard = 0; shard < shards; ++shard )); do
    if (( running == jobs )); then
      wait -n || failed=1
      running=$(( running - 1 ))
    fi
    "$program" "$@" --order-by=rand --rand-seed=2026 --first=$(( shard * per + 1 )) \
      --last=$(( (shard + 1) * per )) > "$program.shard$shard.log" 2>&1 &
    running=$(( running + 1 ))
  done
  while (( running > 0 )); do
    wait -n || failed=1
    running=$(( running - 1 ))
  done
  for (( shard = 0; shard < shards; ++shard )); do
    # (doctest's summary counts the cases outside a shard's range as passed, too)
    echo "== $program, shard $(( shard + 1 )) of $shards: cases $(( shard * per + 1 ))-$(( (shard + 1) * per < count ? (shard + 1) * per : count )) of $count"
    tail -n 3 "$program.shard$shard.log" | head -n 2
  done
  if (( failed )); then
    for (( shard = 0; shard < shards; ++shard )); do cat "$program.shard$shard.log"; done
    return 1
  fi
}
if [[ $what == asan || $what == all || $what == ci || $what == ci-asan ]]; then
  cmake --preset asan > /dev/null
  # One target (hlmpc_tests, and hlmpc_sumo_tests where SUMO is installed), so that the SUMO
  # tests' one file compiles beside the unit tests' batches.
  targets=(hlmpc_sanitizer_tests)
  [[ $what == ci* ]] || targets+=(hlmpc_parallel_tests)
  sumo=0
  if cmake --build build-asan --target help | grep hlmpc_sumo_tests > /dev/null; then
    sumo=1
  fi
  cmake --build build-asan -j "$jobs" --target "${targets[@]}"
  if [[ $what == ci* ]]; then
    run_sharded build-asan/bin/hlmpc_tests -tce="$slow"
  else
    build-asan/bin/hlmpc_tests
    build-asan/bin/hlmpc_parallel_tests
  fi
  if (( sumo )); then
    ASAN_OPTIONS=$ASAN_OPTIONS LSAN_OPTIONS=suppressions=$(pwd)/scripts/lsan-sumo.supp \
      build-asan/bin/hlmpc_sumo_tests
  fi
fi
if [[ $what == asan-full ]]; then
  cmake --preset asan > /dev/null
  cmake --build build-asan -j "$jobs"
  # (The allocation-counting test, which replaces operator new, is not built here.)
  ctest --test-dir build-asan --output-on-failure -j "$jobs"
fi
if [[ $what == tsan || $what == all || $what == ci || $what == ci-tsan ]]; then
  cmake --preset tsan > /dev/null
  cmake --build build-tsan -j "$jobs" --target hlmpc_parallel_tests
  if [[ $what == ci* ]]; then
    run_sharded build-tsan/bin/hlmpc_parallel_tests -tc='evaluation: same seed*,training is deterministic*,re-deciding training*'
  else
    build-tsan/bin/hlmpc_parallel_tests \
      -tc='evaluation: same seed*,training is deterministic*,re-deciding training*,curricula*,training with the hlmpc preset*'
  fi
fi
echo "sanitizers ($what): ok"
