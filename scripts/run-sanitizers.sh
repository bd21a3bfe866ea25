#!/usr/bin/env bash
# Builds and runs the whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer, and
# the parallel evaluation and training tests under ThreadSanitizer.
# Usage: scripts/run-sanitizers.sh [asan|tsan|all]   (default all)
set -euo pipefail
cd "$(dirname "$0")/.."
what=${1:-all}
jobs=${HLMPC_JOBS:-$(nproc)}
if [[ $what == asan || $what == all ]]; then
  cmake --preset asan > /dev/null
  cmake --build build-asan -j "$jobs"
  # (The allocation-counting test, which replaces operator new, is not built here.)
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs"
fi
if [[ $what == tsan || $what == all ]]; then
  cmake --preset tsan > /dev/null
  cmake --build build-tsan -j "$jobs" --target hlmpc_tests
  TSAN_OPTIONS=halt_on_error=1 build-tsan/bin/hlmpc_tests \
    -tc='evaluation: same seed*,training is deterministic*,curricula*'
fi
echo "sanitizers: ok"
