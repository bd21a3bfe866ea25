#!/usr/bin/env python3
"""Plots reward curves of hlmpc-train runs like the paper's Fig. 2: the nominal reward per update,
smoothed by an exponential moving average (degree 0.8), curriculum switches marked.

    python3 scripts/plot_training.py --out fig2.png RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds a training.csv (and a policy.json or checkpoint.json naming the method and
seed). Runs of the same method, decision period and estimator share a colour. Writes the PNG
(temporary name, then renamed) and prints one summary line per run.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def run_label(directory):
    for name in ("policy.json", "checkpoint.json"):
        path = os.path.join(directory, name)
        if os.path.exists(path):
            with open(path) as f:
                training = json.load(f).get("training", {})
            method = training.get("method", "?")
            period = training.get("decision_period", "once")
            if period != "once":  # a re-deciding run: its curves get a colour of their own
                method += f", every {period:g} s ({training.get('redecision_estimator', 'output')})"
            return method, training.get("seed", "?")
    return os.path.basename(os.path.normpath(directory)), "?"


def ema(values, degree):
    out, s = [], None
    for v in values:
        s = v if s is None else degree * s + (1 - degree) * v
        out.append(s)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--degree", type=float, default=0.8, help="EMA degree (paper: 0.8)")
    parser.add_argument("--linear", action="store_true", help="linear instead of symlog y axis")
    args = parser.parse_args()
    colours = {}
    palette = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
    fig, ax = plt.subplots(figsize=(9, 4.5))
    switches = set()
    labelled = set()
    for d in args.runs:
        try:
            with open(os.path.join(d, "training.csv"), newline="") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            sys.exit(f"plot_training.py: cannot read {d}/training.csv: {e}")
        if not rows:
            sys.exit(f"plot_training.py: {d}/training.csv has no updates")
        method, seed = run_label(d)
        colour = colours.setdefault(method, palette[len(colours) % len(palette)])
        updates = [int(r["update"]) for r in rows]
        rewards = [float(r["reward"]) for r in rows]
        for i in range(1, len(rows)):
            if rows[i]["curriculum"] != rows[i - 1]["curriculum"]:
                switches.add(updates[i])
        label = None if method in labelled else method
        labelled.add(method)
        ax.plot(updates, ema(rewards, args.degree), color=colour, lw=1.2, alpha=0.85, label=label)
        last = rows[-1]
        wall = float(last["wall_time_s"]) if last["wall_time_s"] else float("nan")
        tail = ema(rewards, args.degree)[-1]
        print(f"{d}: {method} seed {seed}, {len(rows)} updates, final smoothed reward {tail:.2f}, "
              f"wall {wall / 60:.1f} min")
    for s in sorted(switches):
        ax.axvline(s, color="grey", ls="--", lw=0.8)
    if not args.linear:
        ax.set_yscale("symlog", linthresh=10)
    ax.set_xlabel("update (episode of Algorithm 1)")
    ax.set_ylabel(f"reward (EMA {args.degree})")
    ax.set_title("Reward curves; dashed: curriculum switches")
    ax.legend()
    tmp = args.out + ".tmp.png"
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    os.replace(tmp, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
