#!/usr/bin/env python3
"""Plots an episode written by hlmpc-episode: key frames like the paper's Fig. 3 and the speed and
action profiles of Fig. 4.

    python3 scripts/plot_episode.py DIR [--times 1.0 3.8 5.9]

reads DIR/episode.csv, DIR/plan.csv, DIR/traffic.csv, DIR/scene.json and writes
DIR/keyframes.png and DIR/profiles.png (written to a temporary name, then renamed); for a SUMO
run (scene.json has a centreline) also DIR/world.png, the episode in the world frame.
"""
import argparse
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402
import math  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else math.nan


def corners(x, y, heading, length, width):
    c, s = math.cos(heading), math.sin(heading)
    pts = []
    for dl, dw in ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5)):
        lx, wy = dl * length, dw * width
        pts.append((x + c * lx - s * wy, y + s * lx + c * wy))
    return pts


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    os.replace(tmp, path)
    plt.close(fig)


def key_frames(directory, steps, plan, traffic, scene, times):
    colours = {"flow": "#9aa5b1", "front": "#e8a33d", "dead_end": "#333333"}
    by_step_plan, by_step_traffic = {}, {}
    for r in plan:
        by_step_plan.setdefault(int(r["step"]), []).append(r)
    for r in traffic:
        by_step_traffic.setdefault(int(r["step"]), []).append(r)
    executed = [s for s in steps if s["px"] != ""]
    vmax = max(max(num(s, "vx") for s in executed), 1.0)
    lines = scene["lane_lines"]
    fig, axes = plt.subplots(len(times), 1, figsize=(11, 2.3 * len(times)), squeeze=False)
    norm = matplotlib.colors.Normalize(vmin=0.0, vmax=vmax)
    for ax, t in zip(axes[:, 0], times):
        step = min(range(len(executed)), key=lambda i: abs(num(executed[i], "t") - t))
        now = executed[step]
        ex, ey = num(now, "px"), num(now, "py")
        for i, y in enumerate(lines):
            edge = i in (0, len(lines) - 1)
            ax.axhline(y, color="k", lw=1.2 if edge else 0.8, ls="-" if edge else "--")
        for o in by_step_traffic.get(step, []):
            poly = corners(num(o, "x"), num(o, "y"), num(o, "heading"), num(o, "length"),
                           num(o, "width"))
            ax.add_patch(Polygon(poly, closed=True, fc=colours.get(o["kind"], "grey"),
                                 ec="k", lw=0.4))
        past = executed[: step + 1]
        sc_exec = ax.scatter([num(s, "px") for s in past], [num(s, "py") for s in past],
                             c=[num(s, "vx") for s in past], cmap="Blues", norm=norm, s=6,
                             zorder=3)
        pl = by_step_plan.get(step, [])
        sc_plan = None
        if pl:
            sc_plan = ax.scatter([num(p, "px") for p in pl], [num(p, "py") for p in pl],
                                 c=[num(p, "vx") for p in pl], cmap="Reds", norm=norm, s=6,
                                 zorder=3)
        ax.add_patch(Polygon(corners(ex, ey, num(now, "phi"), 4.0, 2.0), closed=True,
                             fc="#d62728", ec="k", lw=0.6, zorder=4))
        ax.set_xlim(ex - 25, ex + 75)
        ax.set_ylim(lines[0] - 0.5, lines[-1] + 0.5)
        ax.set_aspect("equal")
        ax.set_title(f"t = {num(now, 't'):.1f} s", fontsize=9, loc="left")
        ax.set_ylabel("y [m]")
        # Both scatters share one speed scale: one colour bar, the two colour maps named in it.
        fig.colorbar(sc_plan if sc_plan is not None else sc_exec, ax=ax, pad=0.01, fraction=0.03,
                     label="v_x [m/s]\nred: planned\nblue: executed")
    axes[-1, 0].set_xlabel("x [m]")
    where = (f" in SUMO ({scene.get('road', 'straight')} road, centreline frame)"
             if scene.get("sim") == "sumo" else "")
    fig.suptitle(f"{scene['method']}, {scene['scenario']} scenario{where}, curriculum "
                 f"{scene['curriculum']}, trial {scene['trial']} (seed {scene['seed']}): "
                 f"{scene['outcome']} after {scene['duration_s']:.1f} s", fontsize=10)
    save(fig, os.path.join(directory, "keyframes.png"))


def to_world(centreline, x, y):
    """World point of scenario-frame (x, y) on the road's centreline."""
    s = x + centreline["shift"]
    if centreline["shape"] != "ring":
        return s, y
    r = centreline["radius"]
    theta = s / r
    return (r - y) * math.sin(theta), r - (r - y) * math.cos(theta)


def world_view(directory, steps, traffic, scene, time):
    """The road, the ego's path and the traffic at `time`, in the world frame."""
    cl = scene["centreline"]
    executed = [s for s in steps if s["px"] != ""]
    xs = [num(s, "px") for s in executed]
    lo, hi = min(xs) - 40, max(xs) + 60
    fig, ax = plt.subplots(figsize=(9, 7))
    for i, d in enumerate(scene["lane_lines"]):
        pts = [to_world(cl, lo + (hi - lo) * k / 200, d) for k in range(201)]
        edge = i in (0, len(scene["lane_lines"]) - 1)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="black",
                lw=1.2 if edge else 0.7, ls="-" if edge else "--")
    index = min(range(len(executed)), key=lambda i: abs(num(executed[i], "t") - time))
    step = int(executed[index]["step"])
    colours = {"flow": "#9aa5b1", "front": "#e8a33d", "dead_end": "#333333"}
    for r in traffic:
        if int(r["step"]) != step or r["kind"] == "dead_end":
            continue
        x, y = num(r, "x"), num(r, "y")
        if not lo <= x <= hi:
            continue
        box = [to_world(cl, px, py) for px, py in corners(x, y, num(r, "heading"), num(r, "length"),
                                                          num(r, "width"))]
        ax.add_patch(Polygon(box, closed=True, fc=colours.get(r["kind"], "grey"), ec="black",
                             lw=0.4))
    path = [to_world(cl, num(s, "px"), num(s, "py")) for s in executed]
    ax.plot([p[0] for p in path], [p[1] for p in path], color="#1f4e9c", lw=1.5,
            label="ego path (executed)")
    e = executed[index]
    ego = [to_world(cl, px, py) for px, py in corners(num(e, "px"), num(e, "py"), num(e, "phi"),
                                                      4.0, 2.0)]
    ax.add_patch(Polygon(ego, closed=True, fc="#d62728", ec="black", lw=0.6, label="ego"))
    ax.set_aspect("equal")
    ax.set_xlabel("world x [m]")
    ax.set_ylabel("world y [m]")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{scene['method']} in SUMO, {cl['shape']} road (world frame), traffic at "
                 f"t = {num(e, 't'):.1f} s: {scene['outcome']}", fontsize=10)
    save(fig, os.path.join(directory, "world.png"))


def profiles(directory, steps, scene):
    applied = [s for s in steps if s["a"] != ""]
    executed = [s for s in steps if s["px"] != ""]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    axes[0].plot([num(s, "t") for s in executed], [num(s, "vx") for s in executed], label="ego v_x")
    axes[0].plot([num(s, "t") for s in applied], [num(s, "chance_vx") for s in applied],
                 ls="--", label="chance v_x")
    axes[0].set_ylabel("speed [m/s]")
    axes[0].legend(fontsize=8)
    axes[1].step([num(s, "t") for s in applied], [num(s, "a") for s in applied], where="post")
    axes[1].set_ylabel("a [m/s^2]")
    axes[2].step([num(s, "t") for s in applied], [num(s, "delta") for s in applied], where="post")
    axes[2].set_ylabel("delta [rad]")
    # The steering rate between applied inputs (the first against zero, the episode's start).
    times = [num(s, "t") for s in applied]
    deltas = [num(s, "delta") for s in applied]
    dt = times[1] - times[0] if len(times) > 1 else 0.1
    rates = [(d - p) / dt for d, p in zip(deltas, [0.0] + deltas[:-1])]
    axes[3].step(times, rates, where="post")
    axes[3].set_ylabel("d delta / dt [rad/s]")
    axes[3].set_xlabel("t [s]")
    for ax, (lo, hi) in zip(axes[1:3], scene.get("input_bounds", [])):
        ax.axhline(lo, color="grey", lw=0.6, ls=":")
        ax.axhline(hi, color="grey", lw=0.6, ls=":")
    rate_bounds = scene.get("input_rate_bounds")
    if rate_bounds and rate_bounds[1][0] is not None:
        for bound in rate_bounds[1]:
            axes[3].axhline(bound, color="grey", lw=0.6, ls=":")
    fig.suptitle(f"{scene['method']}: speed and action profiles ({scene['outcome']})", fontsize=10)
    save(fig, os.path.join(directory, "profiles.png"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory")
    parser.add_argument("--times", type=float, nargs="+",
                        help="key-frame times [s] (default: 1/6, 1/2 and 5/6 of the episode)")
    args = parser.parse_args()
    d = args.directory
    try:
        steps = read_csv(os.path.join(d, "episode.csv"))
        plan = read_csv(os.path.join(d, "plan.csv"))
        traffic = read_csv(os.path.join(d, "traffic.csv"))
        with open(os.path.join(d, "scene.json")) as f:
            scene = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"plot_episode.py: cannot read the episode in {d}: {e}")
    if not steps:
        sys.exit(f"plot_episode.py: {d}/episode.csv has no steps")
    duration = scene["duration_s"]
    times = args.times or [duration / 6, duration / 2, 5 * duration / 6]
    key_frames(d, steps, plan, traffic, scene, times)
    profiles(d, steps, scene)
    if "centreline" in scene:
        world_view(d, steps, traffic, scene, times[1])
        print(f"wrote {d}/keyframes.png, {d}/profiles.png and {d}/world.png")
    else:
        print(f"wrote {d}/keyframes.png and {d}/profiles.png")


if __name__ == "__main__":
    main()
