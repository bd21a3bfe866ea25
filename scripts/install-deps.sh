#!/usr/bin/env bash
# Installs the Debian 12 packages hlmpc needs that are not installed yet (uses sudo when not root).
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libnlopt-cxx-dev libnlopt-dev
  doctest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
  coinor-libipopt-dev doxygen python3 python3-matplotlib
  clang libclang-rt-14-dev
  sumo
)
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
