#!/usr/bin/env bash
# Installs what is missing, builds hlmpc with its tests, examples and benchmarks, installs hlmpc
# into a scratch prefix and builds two downstream projects against it (find_package and
# add_subdirectory), builds the API reference, and runs the whole test suite (CTest) last.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build=${HLMPC_BUILD_DIR:-build}
jobs=${HLMPC_JOBS:-$(nproc)}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" -j "$jobs"

prefix="$(pwd)/$build/install-test"
rm -rf "$prefix"
cmake --install "$build" --prefix "$prefix" > /dev/null
cmake -S examples/consumer -B "$build/consumer" -DCMAKE_PREFIX_PATH="$prefix" > /dev/null
cmake --build "$build/consumer" -j "$jobs" > /dev/null
"$build/consumer/hlmpc-consumer"
cmake -S examples/subdirectory_consumer -B "$build/subdirectory-consumer" > /dev/null
cmake --build "$build/subdirectory-consumer" -j "$jobs" > /dev/null
"$build/subdirectory-consumer/hlmpc-subdirectory-consumer"
cmake --build "$build" --target docs > "$build/doxygen.log" 2>&1 || { cat "$build/doxygen.log"; exit 1; }
echo "consumer builds (installed package, add_subdirectory) and API docs: ok"

ctest --test-dir "$build" --output-on-failure -j "$jobs"
