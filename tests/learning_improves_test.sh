#!/usr/bin/env bash
# A short seeded training run with the default learner raises the success rate on a fixed
# evaluation set by a margin over the untrained policy (same seed, same network initialisation).
# Usage: learning_improves_test.sh HLMPC_TRAIN HLMPC_EVAL WORK_DIR MARGIN
set -euo pipefail
train=$1
eval=$2
work=$3
margin=$4
rm -rf "$work"
mkdir -p "$work"
common=(--method mpc-crl --seed 21 --threads 2)
"$train" "${common[@]}" --updates 0,0,0 --out "$work/untrained" > "$work/untrained.log" 2>&1
"$train" "${common[@]}" --updates 4,16,20 --out "$work/trained" > "$work/trained.log" 2>&1
rate() {
  "$eval" --method mpc-crl --policy "$1/policy.json" --trials 60 --seed 9090 --threads 2 \
    --json "$1/eval.json" > /dev/null 2>&1
  sed -n 's/^ *"success": \([0-9.eE+-]*\),*$/\1/p' "$1/eval.json"
}
before=$(rate "$work/untrained")
after=$(rate "$work/trained")
echo "success on 60 held-out curriculum-3 scenarios: untrained $before, trained $after"
awk -v b="$before" -v a="$after" -v m="$margin" 'BEGIN { exit !(a >= b + m) }' || {
  echo "the trained policy does not beat the untrained one by $margin" >&2
  exit 1
}
echo "training raised the success rate by at least $margin"
