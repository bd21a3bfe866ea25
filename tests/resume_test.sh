#!/usr/bin/env bash
# A training run killed with SIGKILL mid-way and resumed with --resume ends with a final policy
# byte-identical to an uninterrupted run with the same seed.
# Usage: resume_test.sh HLMPC_TRAIN WORK_DIR
set -euo pipefail
train=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
args=(--method mpc-crl --seed 7 --updates 6,3,3 --checkpoint-every 2 --threads 2)

"$train" "${args[@]}" --out "$work/full" > "$work/full.log" 2>&1

"$train" "${args[@]}" --out "$work/killed" > "$work/killed.log" 2>&1 &
pid=$!
# Wait for a checkpoint past the first curriculum switch, then kill without warning.
for _ in $(seq 1 600); do
  if [[ -f "$work/killed/checkpoint.json" ]] && grep -q '"updates_done":\(8\|10\)' "$work/killed/checkpoint.json"; then
    break
  fi
  sleep 0.05
done
kill -9 "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
if [[ -f "$work/killed/policy.json" ]]; then
  echo "the run finished before it could be killed; the test proves nothing" >&2
  exit 1
fi
done_at=$(grep -o '"updates_done":[0-9]*' "$work/killed/checkpoint.json")
echo "killed after checkpoint $done_at"

"$train" "${args[@]}" --resume "$work/killed" > "$work/resumed.log" 2>&1
cmp "$work/full/policy.json" "$work/killed/policy.json"
# The training log is complete: one row per update, the same updates as the full run.
diff <(cut -d, -f1-6 "$work/full/training.csv") <(cut -d, -f1-6 "$work/killed/training.csv")
echo "resumed run: final policy byte-identical to the uninterrupted run"
