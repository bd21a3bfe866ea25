#!/usr/bin/env bash
# Installs the Debian 12 packages hlmpc needs that are not installed yet (uses sudo when not root).
#   install-deps.sh          everything: tests, benchmarks, IPOPT, SUMO, sanitizers, fuzzers, docs
#   install-deps.sh --main   what scripts/run-main.sh needs: the compiler, the core libraries,
#                            the programs' CLI11 and JSON, and matplotlib for the plots
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libnlopt-cxx-dev libnlopt-dev
  libcli11-dev nlohmann-json3-dev python3 python3-matplotlib
)
case "${1:-}" in
  --main) ;;
  "") packages+=(doctest-dev libbenchmark-dev coinor-libipopt-dev doxygen
                 clang libclang-rt-14-dev sumo
                 python3-dev pybind11-dev python3-pybind11 python3-numpy python3-pytest
                 python3-torch libopenmpi-dev openmpi-bin) ;;
  *) echo "install-deps.sh: unknown option '$1' (use --main or nothing)" >&2; exit 2 ;;
esac
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "installing: ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
# On a throw-away CI machine (.ci/run sets HLMPC_CI=1), dpkg may skip its fsync calls, as
# Debian's own container images configure it: unpacking the packages above takes about a fifth
# less time (python3-torch and sumo reinstalled: 17 s against 22 s). Never on a developer's machine,
# where a crash mid-install must not leave half-written files.
apt_options=()
[[ ${HLMPC_CI:-0} != 1 ]] || apt_options+=(-o Dpkg::Options::=--force-unsafe-io)
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
  "${apt_options[@]}" "${missing[@]}"
