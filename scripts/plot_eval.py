#!/usr/bin/env python3
"""Plots evaluations written by hlmpc-eval --plot DIR: the outcome rates with their 95 % intervals
(Table I as bars) and the distribution of the MPC solve times.

    /usr/bin/python3 scripts/plot_eval.py DIR [DIR ...] [--out OUT_DIR]

Each DIR holds summary.json and solve_ms.csv. Writes OUT_DIR/outcomes.png and
OUT_DIR/solve_times.png (OUT_DIR defaults to the first DIR; temporary names, then renamed), with
one group of bars and one histogram per evaluation, so several methods can be compared.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    os.replace(tmp, path)
    plt.close(fig)
    print(f"wrote {path}")


def load(directory):
    try:
        with open(os.path.join(directory, "summary.json")) as f:
            summary = json.load(f)
        with open(os.path.join(directory, "solve_ms.csv")) as f:
            next(f)  # header
            times = [float(line) for line in f if line.strip()]
    except (OSError, ValueError, StopIteration) as e:
        sys.exit(f"plot_eval.py: cannot read the evaluation in {directory}: {e}")
    return summary, times


def label(summary):
    return f"{summary['method']} ({summary['trials']} trials, seed {summary['seed']})"


def wilson(rate, n):
    """The 95 % Wilson interval, for the rates hlmpc-eval gives no interval for (time-out)."""
    z = 1.959963984540054
    centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def plot_outcomes(evaluations, path):
    outcomes = ["success", "collision", "timeout"]
    width = 0.8 / len(evaluations)
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, (summary, _) in enumerate(evaluations):
        rates, lower, upper = [], [], []
        for o in outcomes:
            r = summary[o]
            lo, hi = summary.get(f"{o}_ci95") or wilson(r, summary["trials"])
            rates.append(100 * r)
            lower.append(max(0.0, 100 * (r - lo)))
            upper.append(max(0.0, 100 * (hi - r)))
        xs = [k + (i - (len(evaluations) - 1) / 2) * width for k in range(len(outcomes))]
        bars = ax.bar(xs, rates, width, yerr=[lower, upper], capsize=4,
                      color=COLOURS[i % len(COLOURS)], label=label(summary))
        ax.bar_label(bars, fmt="%.1f %%", padding=3, fontsize=8)
    ax.set_xticks(range(len(outcomes)), ["success", "collision", "time-out"])
    ax.set_ylabel("rate of trials (%), with 95 % interval")
    ax.set_ylim(0, 110)
    scenario = evaluations[0][0]
    ax.set_title(f"Outcomes, {scenario['scenario']} scenario, curriculum {scenario['curriculum']}")
    ax.legend(fontsize=8, loc="upper right")
    save(fig, path)


def plot_solve_times(evaluations, path):
    fig, ax = plt.subplots(figsize=(7, 4))
    positive = [t for _, times in evaluations for t in times if t > 0]
    if not positive:
        sys.exit("plot_eval.py: no solve times to plot")
    lo, hi = math.log10(min(positive)), math.log10(max(positive))
    bins = [10 ** (lo + (hi - lo) * k / 60) for k in range(61)] if hi > lo else 20
    for i, (summary, times) in enumerate(evaluations):
        colour = COLOURS[i % len(COLOURS)]
        ax.hist([t for t in times if t > 0], bins=bins, histtype="step", color=colour, lw=1.4,
                label=f"{summary['method']}: p50 {summary['mpc_solve_ms']['p50']:.2f} ms, "
                      f"p99 {summary['mpc_solve_ms']['p99']:.2f} ms")
        ax.axvline(summary["mpc_solve_ms"]["p99"], color=colour, ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel(f"MPC solve time (ms), {evaluations[0][0]['solver']} solver; dashed: p99")
    ax.set_ylabel("solves")
    ax.set_title("Closed-loop MPC solve times")
    ax.legend(fontsize=8)
    save(fig, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directories", nargs="+")
    parser.add_argument("--out", help="directory for the PNGs (default: the first DIR)")
    args = parser.parse_args()
    evaluations = [load(d) for d in args.directories]
    out = args.out or args.directories[0]
    os.makedirs(out, exist_ok=True)
    plot_outcomes(evaluations, os.path.join(out, "outcomes.png"))
    plot_solve_times(evaluations, os.path.join(out, "solve_times.png"))


if __name__ == "__main__":
    main()
