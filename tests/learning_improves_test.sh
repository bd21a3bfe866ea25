#!/usr/bin/env bash
# One seeded training run beats another, its baseline, on a fixed set of held-out curriculum-3
# scenarios, by a margin in success rate: the default learner against the untrained policy
# (same seed, same network initialisation), or re-deciding against deciding once (same budget).
# Usage: learning_improves_test.sh HLMPC_TRAIN HLMPC_EVAL WORK_DIR MARGIN TRIALS BASELINE CANDIDATE
#   BASELINE, CANDIDATE  "TRAINING ARGS" for a run trained here, or @DIR for a run that another
#                        test trained (DIR/policy.json), so that two tests can share a baseline
set -euo pipefail
train=$1
eval=$2
work=$3
margin=$4
trials=$5
rm -rf "$work"
mkdir -p "$work"
# The run directory of a BASELINE or CANDIDATE argument ($1), trained into $work/$2 if need be.
run_of() {
  if [[ $1 == @* ]]; then
    [[ -f ${1#@}/policy.json ]] || { echo "no trained policy in ${1#@}" >&2; exit 1; }
    echo "${1#@}"
    return
  fi
  local args
  read -r -a args <<< "$1"
  "$train" "${args[@]}" --out "$work/$2" > "$work/$2.log" 2>&1
  echo "$work/$2"
}
baseline=$(run_of "$6" baseline)
candidate=$(run_of "$7" candidate)
rate() {
  "$eval" --method mpc-crl --policy "$1/policy.json" --trials "$trials" --seed 9090 --threads 2 \
    --json "$2" > /dev/null 2>&1
  sed -n 's/^ *"success": \([0-9.eE+-]*\),*$/\1/p' "$2"
}
before=$(rate "$baseline" "$work/baseline-eval.json")
after=$(rate "$candidate" "$work/candidate-eval.json")
echo "success on $trials held-out curriculum-3 scenarios: baseline ($6) $before, candidate ($7) $after"
awk -v b="$before" -v a="$after" -v m="$margin" 'BEGIN { exit !(a >= b + m) }' || {
  echo "the candidate does not beat the baseline by $margin" >&2
  exit 1
}
echo "the candidate raised the success rate by at least $margin"
