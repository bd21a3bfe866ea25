#!/usr/bin/env bash
# Counts, per object file of a build, the member functions of the real-time solvers for the
# dynamic bicycle (ActiveSetSolver<DynamicBicycle>, StructuredSolver<DynamicBicycle>) it emits
# (nm: defined text symbols, T/W/t, whose mangled name is a member of either class), and prints
# the objects that emit any. The programs library compiles them once (docs/architecture.md), so a
# build of main lists one object: src/programs/.../solvers.cpp.o.
#   bash scripts/count-solver-objects.sh [BUILD_DIR]   (default build)
set -euo pipefail
build=${1:-build}
members='^_ZNK?5hlmpc(15ActiveSetSolver|16StructuredSolver)INS_14DynamicBicycleEE'
objects=0
while IFS= read -r -d '' object; do
  n=$(nm "$object" 2>/dev/null | awk '$2 ~ /^[TWt]$/ {print $3}' | grep -cE "$members" || true)
  if [[ $n -gt 0 ]]; then
    echo "$n ${object#"$build"/}"
    objects=$((objects + 1))
  fi
done < <(find "$build" -name '*.o' -print0 | sort -z)
echo "$objects object file(s) emit the solvers' member functions"
