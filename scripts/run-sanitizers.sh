#!/usr/bin/env bash
# Sanitizer runs (presets in CMakePresets.json):
#   asan       the unit-test suite (hlmpc_tests) under AddressSanitizer + UndefinedBehaviorSanitizer
#   asan-full  the whole CTest suite (programs included) under ASan + UBSan (slow to build)
#   tsan       the parallel evaluation and training tests under ThreadSanitizer
#   all        asan and tsan
#              and, where SUMO is installed, the SUMO co-simulation's tests (hlmpc_sumo_tests; leaks
#              inside SUMO's own libraries suppressed: scripts/lsan-sumo.supp)
#   ci         what CI runs within its time budget: asan without its six slowest cases (solver
#              stress, SLSQP cold start, the decision search's end-to-end case, and the three
#              threaded tests, which tsan covers), and tsan on the three determinism tests
# Usage: scripts/run-sanitizers.sh [asan|asan-full|tsan|all|ci]   (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
jobs=${HLMPC_JOBS:-$(nproc)}
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1
export TSAN_OPTIONS=halt_on_error=1
slow='SLSQP from a cold start*,stress: extreme*,decision search: finds*,evaluation: same seed*,curricula*,training is deterministic*,re-deciding training is deterministic*'
if [[ $what == asan || $what == all || $what == ci ]]; then
  cmake --preset asan > /dev/null
  cmake --build build-asan -j "$jobs" --target hlmpc_tests
  if [[ $what == ci ]]; then
    build-asan/bin/hlmpc_tests -tce="$slow"
  else
    build-asan/bin/hlmpc_tests
  fi
  if cmake --build build-asan --target help | grep hlmpc_sumo_tests > /dev/null; then
    cmake --build build-asan -j "$jobs" --target hlmpc_sumo_tests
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
if [[ $what == tsan || $what == all || $what == ci ]]; then
  cmake --preset tsan > /dev/null
  cmake --build build-tsan -j "$jobs" --target hlmpc_parallel_tests
  if [[ $what == ci ]]; then
    build-tsan/bin/hlmpc_parallel_tests -tc='evaluation: same seed*,training is deterministic*,re-deciding training*'
  else
    build-tsan/bin/hlmpc_parallel_tests \
      -tc='evaluation: same seed*,training is deterministic*,re-deciding training*,curricula*'
  fi
fi
echo "sanitizers ($what): ok"
