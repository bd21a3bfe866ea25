#!/usr/bin/env bash
# hlmpc-eval and hlmpc-train under mpirun with 2 ranks against a single process:
#   mpi_test.sh eval   MPIRUN BIN WORK  the JSON summary and trials.csv are identical except the
#                                       timing fields
#   mpi_test.sh eval-sumo ...           the same with --sim sumo (one SUMO per rank)
#   mpi_test.sh train  MPIRUN BIN WORK  the policy, checkpoints and training.csv (except wall
#                                       times) are byte-identical
#   mpi_test.sh resume MPIRUN BIN WORK  rank 1 killed with SIGKILL mid-run: the job stops with a
#                                       message (no hang); --resume with 1 rank then ends with the
#                                       uninterrupted run's policy, byte for byte
# MPIRUN is the launcher; CI runs as root and has 2 cores, so it gets --allow-run-as-root and
# --oversubscribe. Open MPI's own chatter goes to WORK/*.mpi.log, not into the compared output.
set -euo pipefail
what=$1
mpirun=$2
bin=$3
work=$4
rm -rf "$work"
mkdir -p "$work"
launch=("$mpirun" --allow-run-as-root --oversubscribe -n 2)
# The single process uses both cores (its results do not depend on its thread count), each rank
# one.
export OMPI_MCA_btl_vader_single_copy_mechanism=none  # no CMA in containers: no warning

untimed_json() { grep -v '"wall_time_s"\|"p50"\|"p99"\|"max"' "$1"; }
untimed_trials() { cut -d, -f1-10,13- "$1"; }          # drop solve_ms_p50, solve_ms_max
untimed_training() { cut -d, -f1-6,8- "$1"; }          # drop wall_time_s

case $what in
  eval)
    args=(--method mpc-crl --trials 24 --seed 11)
    "$bin/hlmpc-eval" "${args[@]}" --threads 2 --json "$work/one.json" --csv "$work/one" \
      > "$work/one.log" 2>&1
    "${launch[@]}" "$bin/hlmpc-eval" "${args[@]}" --threads 1 --json "$work/two.json" --csv "$work/two" \
      > "$work/two.log" 2> "$work/two.mpi.log"
    diff <(untimed_json "$work/one.json") <(untimed_json "$work/two.json")
    diff <(untimed_trials "$work/one/trials.csv") <(untimed_trials "$work/two/trials.csv")
    [[ $(grep -c "^MPC-CRL " "$work/two.log") == 1 ]]  # one table, from rank 0
    echo "2 ranks: the same evaluation as 1 process"
    ;;
  eval-sumo)  # one SUMO per rank
    args=(--method mpc-he --trials 4 --seed 3 --sim sumo --threads 1)
    "$bin/hlmpc-eval" "${args[@]}" --json "$work/one.json" > "$work/one.log" 2>&1
    "${launch[@]}" "$bin/hlmpc-eval" "${args[@]}" --json "$work/two.json" > "$work/two.log" \
      2> "$work/two.mpi.log"
    diff <(untimed_json "$work/one.json") <(untimed_json "$work/two.json")
    echo "2 ranks with SUMO: the same evaluation as 1 process"
    ;;
  train)
    args=(--method mpc-crl --seed 5 --updates 1,1,1 --checkpoint-every 2)
    "$bin/hlmpc-train" "${args[@]}" --threads 2 --out "$work/one" > "$work/one.log" 2>&1
    "${launch[@]}" "$bin/hlmpc-train" "${args[@]}" --threads 1 --out "$work/two" > "$work/two.log" \
      2> "$work/two.mpi.log"
    for f in policy.json checkpoint.json policy_C1.json policy_C2.json policy_C3.json; do
      cmp "$work/one/$f" "$work/two/$f"
    done
    diff <(untimed_training "$work/one/training.csv") <(untimed_training "$work/two/training.csv")
    echo "2 ranks: the same training as 1 process, byte for byte"
    ;;
  resume)
    args=(--method mpc-crl --seed 9 --updates 1,2,1 --checkpoint-every 2)
    "$bin/hlmpc-train" "${args[@]}" --threads 2 --out "$work/full" > "$work/full.log" 2>&1
    "${launch[@]}" "$bin/hlmpc-train" "${args[@]}" --threads 1 --out "$work/killed" > "$work/killed.log" \
      2>&1 &
    job=$!
    for _ in $(seq 1 3000); do
      if [[ -f "$work/killed/checkpoint.json" ]] &&
         grep -q '"updates_done":2[,}]' "$work/killed/checkpoint.json"; then
        break
      fi
      sleep 0.02
    done
    # Rank 1: the hlmpc-train whose environment says so.
    victim=""
    for pid in $(pgrep -f "hlmpc-train .*$work/killed" || true); do
      if tr '\0' '\n' < "/proc/$pid/environ" 2> /dev/null | grep -qx "OMPI_COMM_WORLD_RANK=1"; then
        victim=$pid
      fi
    done
    [[ -n $victim ]] || { echo "rank 1 not found"; cat "$work/killed.log"; exit 1; }
    kill -9 "$victim"
    start=$(date +%s)
    status=0
    wait "$job" || status=$?
    (( status != 0 )) || { echo "the job did not fail after its rank 1 was killed"; exit 1; }
    (( $(date +%s) - start < 60 )) || { echo "the job took over 60 s to stop"; exit 1; }
    grep -q "rank 1.*\(signal 9\|Killed\)" "$work/killed.log" \
      || { echo "no message about the killed rank:"; cat "$work/killed.log"; exit 1; }
    [[ ! -f "$work/killed/policy.json" ]] || { echo "finished before the kill: proves nothing"; exit 1; }
    echo "stopped after rank 1 was killed at $(grep -o '"updates_done":[0-9]*' "$work/killed/checkpoint.json")"
    "$bin/hlmpc-train" "${args[@]}" --threads 2 --resume "$work/killed" > "$work/resumed.log" 2>&1
    cmp "$work/full/policy.json" "$work/killed/policy.json"
    diff <(cut -d, -f1-6 "$work/full/training.csv") <(cut -d, -f1-6 "$work/killed/training.csv")
    echo "resumed with 1 rank: final policy byte-identical to the uninterrupted run"
    ;;
  *)
    echo "mpi_test.sh: eval, eval-sumo, train or resume, not '$what'" >&2
    exit 2
    ;;
esac
