#!/usr/bin/env bash
# A training run killed with SIGKILL mid-way and resumed ends with a final policy byte-identical
# to an uninterrupted run with the same arguments, and with a complete training log.
# Usage: resume_test.sh HLMPC_TRAIN WORK_DIR KILL_AT HOW ARGS...
#   KILL_AT  regular expression of the checkpoint's updates_done at which to kill, e.g. '8\|10'
#   HOW      "resume": continue with --resume DIR (a numerical run);
#            "rerun": run the same command again (a SUMO fine-tuning run continues by itself)
#   ARGS     the training arguments, without --out
set -euo pipefail
train=$1
work=$2
kill_at=$3
how=$4
shift 4
args=("$@")
rm -rf "$work"
mkdir -p "$work"

"$train" "${args[@]}" --out "$work/full" > "$work/full.log" 2>&1

"$train" "${args[@]}" --out "$work/killed" > "$work/killed.log" 2>&1 &
pid=$!
for _ in $(seq 1 1500); do
  if [[ -f "$work/killed/checkpoint.json" ]] &&
     grep -q "\"updates_done\":\\($kill_at\\)[,}]" "$work/killed/checkpoint.json"; then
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

if [[ $how == resume ]]; then
  "$train" "${args[@]}" --resume "$work/killed" > "$work/resumed.log" 2>&1
else
  "$train" "${args[@]}" --out "$work/killed" > "$work/resumed.log" 2>&1
fi
grep -q "resuming" "$work/resumed.log"
cmp "$work/full/policy.json" "$work/killed/policy.json"
# The training log is complete: one row per update, the same updates as the full run.
diff <(cut -d, -f1-6 "$work/full/training.csv") <(cut -d, -f1-6 "$work/killed/training.csv")
echo "resumed run: final policy byte-identical to the uninterrupted run"
