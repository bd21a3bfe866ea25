#!/usr/bin/env bash
# The main result in one command: installs what is missing, builds the two programs it needs,
# evaluates the shipped MPC-CRL policy and the hand-set MPC-HE baseline on the same 100
# curriculum-3 scenarios (the paper's Table I, with 95 % intervals and the MPC solve times), then
# records one successful MPC-CRL episode and draws its key frames and profiles as PNG.
# About 4-5 minutes on a fresh 2-core machine, apt included. Output: $HLMPC_MAIN_OUT (main-result/).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh --main
build=${HLMPC_BUILD_DIR:-build}
out=${HLMPC_MAIN_OUT:-main-result}
trials=100
seed=2026
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DHLMPC_BUILD_TESTS=OFF \
      -DHLMPC_BUILD_BENCHMARKS=OFF > /dev/null
echo "building hlmpc-eval and hlmpc-episode (about 2 minutes on 2 cores) ..."
cmake --build "$build" -j "$(nproc)" --target hlmpc-eval hlmpc-episode > "$build/main-build.log" \
  || { cat "$build/main-build.log"; exit 1; }
bin="$build/bin"

echo
echo "Table I on $trials unseen curriculum-3 scenarios (evaluation seed $seed):"
table() { "$bin/hlmpc-eval" --method "$1" --trials "$trials" --seed "$seed" \
            --csv "$out/$1" --plot "$out/$1" 2> "$out/$1.log" || { cat "$out/$1.log" >&2; exit 1; }; }
mkdir -p "$out"
crl=$(table mpc-crl)
he=$(table mpc-he)
sed -n 1,2p <<< "$crl"
sed -n 2p <<< "$he"
grep -h "shipped policy" "$out/mpc-crl.log" || true
python=/usr/bin/python3
[ -x "$python" ] || python=python3
"$python" scripts/plot_eval.py "$out/mpc-crl" "$out/mpc-he" --out "$out" > /dev/null

# The first of those scenarios that MPC-CRL merges in, replayed with every step recorded.
trial=$(awk -F, 'NR > 1 && $3 == "success" { print $1; exit }' "$out/mpc-crl/trials.csv")
if [ -z "$trial" ]; then
  echo "MPC-CRL merged in none of the $trials scenarios: no episode to draw" >&2
  exit 1
fi
echo
episode=$("$bin/hlmpc-episode" --method mpc-crl --seed "$seed" --trial "$trial" \
            --out "$out/episode" --plot 2>&1) || { echo "$episode" >&2; exit 1; }
grep -Ev "^wrote |shipped policy" <<< "$episode" || true
echo
echo "pictures:"
echo "  $out/outcomes.png       success / collision / time-out of both methods, 95 % intervals"
echo "  $out/solve_times.png    the MPC solve times of both evaluations"
echo "  $out/episode/keyframes.png  MPC-CRL merging into the gap (trial $trial), key frames"
echo "  $out/episode/profiles.png   its speed, steering and acceleration profiles"
echo "next: README.md (train your own policy: hlmpc-train --method mpc-crl --out runs/crl --plot)"
