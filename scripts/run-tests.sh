#!/usr/bin/env bash
# Installs what is missing, builds hlmpc with its tests, examples and benchmarks, installs hlmpc
# into a scratch prefix and builds two downstream projects against it (find_package and
# add_subdirectory), builds the API reference, and runs the whole test suite (CTest) last.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build=${HLMPC_BUILD_DIR:-build}
jobs=${HLMPC_JOBS:-$(nproc)}
# Everything on (a build directory that scripts/run-main.sh configured has tests off).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHLMPC_BUILD_TESTS=ON -DHLMPC_BUILD_EXAMPLES=ON \
      -DHLMPC_BUILD_BENCHMARKS=ON
cmake --build "$build" -j "$jobs"

# The install checks and the API reference: one process at a time each, so side by side.
install_checks() {
  local prefix
  prefix="$(pwd)/$build/install-test"
  rm -rf "$prefix"
  cmake --install "$build" --prefix "$prefix" > /dev/null
  cmake -S examples/consumer -B "$build/consumer" -DCMAKE_PREFIX_PATH="$prefix" > /dev/null
  cmake --build "$build/consumer" -j "$jobs" > /dev/null
  "$build/consumer/hlmpc-consumer"
  cmake -S examples/subdirectory_consumer -B "$build/subdirectory-consumer" > /dev/null
  cmake --build "$build/subdirectory-consumer" -j "$jobs" > /dev/null
  "$build/subdirectory-consumer/hlmpc-subdirectory-consumer"
  # The installed programs find the installed policies (share/hlmpc/policies) on their own.
  local installed
  installed=$("$prefix/bin/hlmpc-eval" --method mpc-crl --trials 2 --threads 1 2>&1)
  grep -q "using the shipped policy $prefix/share/hlmpc/policies/mpc-crl.json" <<< "$installed" \
    || { echo "the installed hlmpc-eval did not find the installed shipped policy:"; \
         echo "$installed"; return 1; }
}
install_checks > "$build/install-checks.log" 2>&1 &
checks=$!
cmake --build "$build" --target docs > "$build/doxygen.log" 2>&1 &
docs=$!
wait $checks || { cat "$build/install-checks.log"; exit 1; }
cat "$build/install-checks.log"
wait $docs || { cat "$build/doxygen.log"; exit 1; }
echo "consumer builds (installed package, add_subdirectory), installed programs and API docs: ok"

ctest --test-dir "$build" --output-on-failure -j "$jobs"
