#!/usr/bin/env bash
# Installs what is missing, builds hlmpc's programs and runs the most complete example so far:
# a closed-loop receding-horizon lane-change manoeuvre solved by the structured MPC, compared
# with the NLopt SLSQP solver on the same instance.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build=${HLMPC_BUILD_DIR:-build}
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHLMPC_BUILD_TESTS=OFF -DHLMPC_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j "$(nproc)"
"$build/bin/hlmpc-closed-loop"
