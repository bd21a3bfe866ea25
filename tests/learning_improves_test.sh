#!/usr/bin/env bash
# One seeded training run beats another, its baseline, on a fixed set of held-out curriculum-3
# scenarios, by a margin in success rate: the default learner against the untrained policy
# (same seed, same network initialisation), or re-deciding against deciding once (same budget).
# Usage: learning_improves_test.sh HLMPC_TRAIN HLMPC_EVAL WORK_DIR MARGIN TRIALS \
#          "BASELINE TRAINING ARGS" "CANDIDATE TRAINING ARGS"
set -euo pipefail
train=$1
eval=$2
work=$3
margin=$4
trials=$5
read -r -a baseline_args <<< "$6"
read -r -a candidate_args <<< "$7"
rm -rf "$work"
mkdir -p "$work"
"$train" "${baseline_args[@]}" --out "$work/baseline" > "$work/baseline.log" 2>&1
"$train" "${candidate_args[@]}" --out "$work/candidate" > "$work/candidate.log" 2>&1
rate() {
  "$eval" --method mpc-crl --policy "$1/policy.json" --trials "$trials" --seed 9090 --threads 2 \
    --json "$1/eval.json" > /dev/null 2>&1
  sed -n 's/^ *"success": \([0-9.eE+-]*\),*$/\1/p' "$1/eval.json"
}
before=$(rate "$work/baseline")
after=$(rate "$work/candidate")
echo "success on $trials held-out curriculum-3 scenarios: baseline ($6) $before, candidate ($7) $after"
awk -v b="$before" -v a="$after" -v m="$margin" 'BEGIN { exit !(a >= b + m) }' || {
  echo "the candidate does not beat the baseline by $margin" >&2
  exit 1
}
echo "the candidate raised the success rate by at least $margin"
