#!/usr/bin/env python3
"""Where the ego touches what: replays the collision trials of an evaluation with hlmpc-episode
and reports, at the first contact, the car touched (a flow car of the gap's lane or a front
vehicle of the ego lane), whether it was ahead of or behind the ego, and where the ego stood
relative to the gap's centre.

    build/bin/hlmpc-eval --method mpc-crl --trials 300 --seed 5151 --csv eval
    /usr/bin/python3 scripts/collision_geometry.py --trials-csv eval/trials.csv --seed 5151 \\
        --out collisions.csv [--policy P] [--decision-period S] [--limit 40]

Prints one line per collision and a summary; writes the same rows as CSV (temporary name, then
renamed). Uses only the standard library.
"""
import argparse
import collections
import csv
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def first_contact(episode_dir):
    with open(os.path.join(episode_dir, "episode.csv")) as f:
        rows = list(csv.DictReader(f))
    hit = next((r for r in rows if r["contact"] not in ("none", "")), None)
    if hit is None:
        return None
    with open(os.path.join(episode_dir, "traffic.csv")) as f:
        scene = [r for r in csv.DictReader(f) if r["step"] == hit["step"]]
    ex, ey = float(hit["px"]), float(hit["py"])
    nearest = min(scene, key=lambda r: (float(r["x"]) - ex) ** 2 + (float(r["y"]) - ey) ** 2)
    dx = float(nearest["x"]) - ex
    return {
        "t_s": float(hit["t"]),
        "contact": hit["contact"],
        "touched": nearest["kind"],
        "side": "ahead of" if dx > 0 else "behind",
        "touched_dx_m": round(dx, 2),
        "ego_py_m": round(ey, 2),
        "ego_vx_m_s": round(float(hit["vx"]), 2),
        "touched_speed_m_s": round(float(nearest["speed"]), 2),
        "ego_minus_gap_centre_m": round(ex - float(hit["chance_x"]), 2),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials-csv", required=True, help="hlmpc-eval --csv DIR's trials.csv")
    p.add_argument("--seed", required=True, help="the evaluation's --seed")
    p.add_argument("--method", default="mpc-crl")
    p.add_argument("--policy", help="the evaluation's --policy (default: the shipped one)")
    p.add_argument("--decision-period", default="policy")
    p.add_argument("--goal", default="policy", help="the evaluation's --goal")
    p.add_argument("--limit", type=int, default=40, help="collision trials replayed at most")
    p.add_argument("--bin", default=os.path.join(HERE, "..", "build", "bin"))
    p.add_argument("--out", required=True, help="CSV to write")
    a = p.parse_args()

    with open(a.trials_csv) as f:
        trials = [r["trial"] for r in csv.DictReader(f) if r["outcome"] == "collision"][: a.limit]
    rows, summary = [], collections.Counter()
    with tempfile.TemporaryDirectory() as tmp:
        for trial in trials:
            episode_dir = os.path.join(tmp, trial)
            cmd = [os.path.join(a.bin, "hlmpc-episode"), "--method", a.method, "--seed", a.seed,
                   "--trial", trial, "--decision-period", a.decision_period, "--goal", a.goal,
                   "--out", episode_dir]
            if a.policy:
                cmd += ["--policy", a.policy]
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode != 0:
                sys.exit(f"hlmpc-episode failed on trial {trial}: {run.stderr.strip()}")
            hit = first_contact(episode_dir)
            if hit is None:
                sys.exit(f"trial {trial}: the evaluation says collision, the replay has no contact")
            hit = {"trial": int(trial), **hit}
            rows.append(hit)
            summary[(hit["touched"], hit["side"])] += 1
            print(", ".join(f"{k} {v}" for k, v in hit.items()))
    if not rows:
        print("no collision trials")
        return
    tmp_out = a.out + ".tmp"
    with open(tmp_out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp_out, a.out)
    for (touched, side), n in summary.most_common():
        print(f"{n} of {len(rows)}: a {touched} car {side} the ego")
    behind = [r["ego_minus_gap_centre_m"] for r in rows if r["touched"] == "flow"]
    if behind:
        print(f"ego centre relative to the gap centre at contact with a flow car: "
              f"{min(behind):.1f} to {max(behind):.1f} m")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
