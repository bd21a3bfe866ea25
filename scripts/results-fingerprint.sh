#!/usr/bin/env bash
# Writes the timing-free results of a build's programs into OUT, so that two builds (for example
# the commits before and after a refactoring) can be compared byte for byte:
#   bash scripts/results-fingerprint.sh build-old /tmp/old
#   bash scripts/results-fingerprint.sh build     /tmp/new
#   diff -r /tmp/old /tmp/new && echo identical
# What it records: hlmpc-eval --json for MPC-HE and MPC-CRL (once and re-deciding, both
# real-time solvers; MPC-HE with the rate-limited MPC too), the policy file of a short
# hlmpc-train run, hlmpc-solve's output for every solver the build has (the paper's and the
# rate-limited instance), hlmpc-stress's counts and an hlmpc-episode's tables. Timing keys are
# removed.
set -euo pipefail
[[ $# -eq 2 ]] || { echo "usage: $0 BUILD_DIR OUT_DIR" >&2; exit 2; }
bin="$1/bin"
out="$2"
here="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$out"
# Drops the keys whose values are wall-clock measurements.
untimed() {
  jq -S 'walk(if type == "object" then
                del(.wall_time_s, .mpc_solve_ms, .solve_ms, .mean_solve_ms, .solve_time_s)
              else . end)'
}
trials=24
for solver in active-set structured; do
  "$bin/hlmpc-eval" --method mpc-he --trials $trials --seed 77 --threads 2 --solver $solver \
    --json "$out/eval-he-$solver.raw" > /dev/null 2>&1
  "$bin/hlmpc-eval" --method mpc-crl --trials $trials --seed 77 --threads 2 --solver $solver \
    --csv "$out/eval-crl-$solver" --json "$out/eval-crl-$solver.raw" > /dev/null 2>&1
done
"$bin/hlmpc-eval" --method mpc-crl --trials $trials --seed 78 --threads 2 --decision-period 1 \
  --json "$out/eval-crl-redeciding.raw" > /dev/null 2>&1
"$bin/hlmpc-eval" --method mpc-he --trials 6 --seed 79 --threads 2 --scenario reference \
  --json "$out/eval-he-reference.raw" > /dev/null 2>&1
for solver in active-set structured; do
  "$bin/hlmpc-eval" --method mpc-he --trials 6 --seed 80 --threads 2 --solver $solver \
    --mpc rate-limited --json "$out/eval-he-rate-limited-$solver.raw" > /dev/null 2>&1
done
for raw in "$out"/*.raw; do untimed < "$raw" > "${raw%.raw}.json" && rm "$raw"; done
# The per-trial CSV without its solve-time columns (the last two before z0).
for dir in "$out"/eval-crl-*/; do
  cut -d, -f1-10,13- "$dir/trials.csv" > "$dir/trials-untimed.csv" && rm "$dir/trials.csv"
done

"$bin/hlmpc-train" --method mpc-crl --updates 2,1,1 --seed 5 --threads 2 --out "$out/train" \
  > /dev/null 2>&1
"$bin/hlmpc-train" --method mpc-crl --updates 1,1,1 --seed 6 --threads 2 --decision-period 1 \
  --out "$out/train-redeciding" > /dev/null 2>&1
for dir in "$out/train" "$out/train-redeciding"; do
  cut -d, -f1-6,8- "$dir/training.csv" > "$dir/training-untimed.csv"
  rm "$dir/training.csv"
done

solvers="active-set structured slsqp"
"$bin/hlmpc-solve" --help | grep -q ipopt && solvers="$solvers ipopt"
for solver in $solvers; do
  "$bin/hlmpc-solve" --solver $solver "$here/tests/data/instance.json" | untimed \
    > "$out/solve-$solver.json"
  "$bin/hlmpc-solve" --solver $solver "$here/tests/data/instance_rate_limited.json" | untimed \
    > "$out/solve-rate-limited-$solver.json"
done
"$bin/hlmpc-stress" --instances 60 --episodes 4 --threads 2 --json "$out/stress.raw" > /dev/null 2>&1
untimed < "$out/stress.raw" > "$out/stress.json" && rm "$out/stress.raw"
"$bin/hlmpc-episode" --method mpc-crl --seed 2026 --trial 3 --out "$out/episode" > /dev/null 2>&1
# episode.csv's solve_ms column (the 14th) is a timing.
cut -d, -f1-13,15- "$out/episode/episode.csv" > "$out/episode/episode-untimed.csv"
rm "$out/episode/episode.csv"
echo "wrote $out"
