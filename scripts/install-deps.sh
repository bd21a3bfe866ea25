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
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
