#!/usr/bin/env bash
# A SUMO fine-tuning run killed with SIGKILL mid-way and started again with the same command
# continues from its checkpoint and ends with a final policy byte-identical to an uninterrupted
# run: the co-simulation is deterministic, and the checkpoint is complete.
# Usage: sumo_resume_test.sh HLMPC_TRAIN SOURCE_RUN_DIR WORK_DIR
set -euo pipefail
train=$1
source_run=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
args=(--method mpc-crl --sim sumo --resume "$source_run" --updates 4 --checkpoint-every 1)

"$train" "${args[@]}" --out "$work/full" > "$work/full.log" 2>&1

"$train" "${args[@]}" --out "$work/killed" > "$work/killed.log" 2>&1 &
pid=$!
for _ in $(seq 1 1200); do
  if [[ -f "$work/killed/checkpoint.json" ]] && grep -q '"updates_done":2' "$work/killed/checkpoint.json"; then
    break
  fi
  sleep 0.02
done
kill -9 "$pid" 2> /dev/null || true
wait "$pid" 2> /dev/null || true
if [[ -f "$work/killed/policy.json" ]]; then
  echo "the run finished before it could be killed; the test proves nothing" >&2
  exit 1
fi
echo "killed after checkpoint $(grep -o '"updates_done":[0-9]*' "$work/killed/checkpoint.json")"

"$train" "${args[@]}" --out "$work/killed" > "$work/resumed.log" 2>&1
grep -q "resuming" "$work/resumed.log"
cmp "$work/full/policy.json" "$work/killed/policy.json"
diff <(cut -d, -f1-6 "$work/full/training.csv") <(cut -d, -f1-6 "$work/killed/training.csv")
echo "resumed SUMO fine-tuning: final policy byte-identical to the uninterrupted run"
