#!/usr/bin/env python3
"""Summarises the runs of bench/learning_quality.sh: a markdown table (stdout) and one SVG of
learning curves per environment and algorithm (docs/curves/). Standard library only.

    python3 bench/learning_quality_report.py runs/quality docs/curves > docs/results-table.md
"""
import csv
import json
import math
import pathlib
import statistics
import sys

TARGETS = {  # the project's targets and the paper's GBRL PPO numbers (mean of the last 100 episodes)
    ("CartPole-v1", "ppo"): (475, 500.0),
    ("Acrobot-v1", "ppo"): (-95, -87.8),
    ("MountainCar-v0", "ppo"): (-120, -110.6),
    ("MountainCarContinuous-v0", "ppo"): (80, 89.4),
    ("Pendulum-v1", "ppo"): (-300, -246.9),
    ("CartPole-v1", "a2c"): (475, 500.0),
    # MiniGrid (the categorical RL work; the paper's Table 5, GBRL PPO): 1M steps, Fetch and FourRooms
    # within 10M.
    ("MiniGrid-DoorKey-5x5-v0", "ppo"): (0.95, 0.96),
    ("MiniGrid-Empty-Random-5x5-v0", "ppo"): (0.95, 0.96),
    ("MiniGrid-GoToDoor-5x5-v0", "ppo"): (0.95, 0.96),
    ("MiniGrid-Fetch-5x5-N2-v0", "ppo"): (0.95, 0.96),
    ("MiniGrid-FourRooms-v0", "ppo"): (0.56, 0.56),
    # AWR (the reference's settings, one environment; paper Table 2, GBRL AWR), and LunarLander at 1.5M steps.
    ("CartPole-v1", "awr"): (495, 497.5),
    ("Acrobot-v1", "awr"): (-100, -118.1),
    ("MountainCar-v0", "awr"): (-140, -146.7),
    ("MountainCarContinuous-v0", "awr"): (60, 44.4),
    ("Pendulum-v1", "awr"): (-600, -1257.6),
    ("LunarLander-v2", "awr"): (150, 76.0),
    ("LunarLander-v2", "ppo"): (240, 248.7),
    ("LunarLander-v2", "a2c"): (48, 47.9),
    ("MiniGrid-DoorKey-5x5-v0", "a2c"): (0.95, None),
    ("MiniGrid-Empty-Random-5x5-v0", "a2c"): (0.95, None),
}
COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]


def load_runs(root):
    runs = {}
    for folder in sorted(pathlib.Path(root).iterdir()):
        summary = folder / "summary.json"
        if not (folder / "config.json").exists() or not (folder / "progress.csv").exists():
            continue
        config = json.loads((folder / "config.json").read_text())
        with open(folder / "progress.csv") as f:
            rows = [r for r in csv.DictReader(f)]
        if summary.exists():
            result = json.loads(summary.read_text())
        elif rows:  # stopped at its time limit: its last logged progress, marked as such
            last = rows[-1]
            result = {"mean_return_last_100": float(last["mean_return"]), "seconds": float(last["seconds"]),
                      "steps_per_second": float(last["steps_per_second"]), "trees": float(last["trees"]),
                      "steps": float(last["steps"]), "partial": True}
        else:
            continue
        key = (config["env"], config["algo"], config["actor_critic"])
        runs.setdefault(key, []).append((config["seed"], result, rows))
    return runs


def fmt(values, digits=1):
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.{digits}f}"
    return f"{statistics.mean(values):.{digits}f} ± {statistics.stdev(values):.{digits}f}"


def svg(path, title, curves):
    width, height, left, right, top, bottom = 720, 420, 70, 150, 40, 50
    points = [(float(r["steps"]), float(r["mean_return"])) for _, rows in curves for r in rows
              if r["mean_return"] not in ("nan", "")]
    if not points:
        return
    x_max = max(p[0] for p in points)
    y_min, y_max = min(p[1] for p in points), max(p[1] for p in points)
    pad = 0.05 * (y_max - y_min or 1)
    y_min, y_max = y_min - pad, y_max + pad
    label_digits = 2 if y_max - y_min < 10 else 0
    sx = lambda x: left + (width - left - right) * x / x_max
    sy = lambda y: height - bottom - (height - top - bottom) * (y - y_min) / (y_max - y_min)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           'font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>',
           f'<text x="{(width - right) / 2}" y="22" text-anchor="middle" font-size="15">{title}</text>']
    for k in range(6):
        x, y = x_max * k / 5, y_min + (y_max - y_min) * k / 5
        out.append(f'<line x1="{sx(x):.1f}" y1="{sy(y_min):.1f}" x2="{sx(x):.1f}" y2="{sy(y_max):.1f}" stroke="#ddd"/>'
                   f'<text x="{sx(x):.1f}" y="{height - bottom + 18}" text-anchor="middle">{int(x)}</text>')
        out.append(f'<line x1="{sx(0):.1f}" y1="{sy(y):.1f}" x2="{sx(x_max):.1f}" y2="{sy(y):.1f}" stroke="#ddd"/>'
                   f'<text x="{left - 6}" y="{sy(y) + 4:.1f}" text-anchor="end">{y:.{label_digits}f}</text>')
    out.append(f'<text x="{(left + width - right) / 2}" y="{height - 12}" text-anchor="middle">environment steps</text>')
    out.append(f'<text transform="translate(16,{(top + height - bottom) / 2}) rotate(-90)" text-anchor="middle">'
               'mean return, last 100 episodes</text>')
    for i, (label, rows) in enumerate(curves):
        colour = COLOURS[i % len(COLOURS)]
        line = " ".join(f"{sx(float(r['steps'])):.1f},{sy(float(r['mean_return'])):.1f}" for r in rows
                        if r["mean_return"] not in ("nan", ""))
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.5" points="{line}"/>')
        out.append(f'<line x1="{width - right + 10}" y1="{top + 16 * i}" x2="{width - right + 30}" y2="{top + 16 * i}" '
                   f'stroke="{colour}" stroke-width="2"/><text x="{width - right + 35}" y="{top + 16 * i + 4}">{label}</text>')
    out.append("</svg>")
    pathlib.Path(path).write_text("\n".join(out) + "\n")


def main():
    root, curves_dir = sys.argv[1], pathlib.Path(sys.argv[2])
    curves_dir.mkdir(parents=True, exist_ok=True)
    runs = load_runs(root)
    print("| environment | algorithm | actor-critic | seeds | mean return, last 100 episodes | target | paper | "
          "evaluation (mode action) | wall time (s) | steps/s | trees | steps |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    by_plot = {}
    for (env, algo, layout), seeds in sorted(runs.items()):
        target, paper = TARGETS.get((env, algo), (math.nan, math.nan))
        paper = "-" if paper is None else paper
        returns = [s["mean_return_last_100"] for _, s, _ in seeds]
        evals = [s.get("eval_mean_return", math.nan) for _, s, _ in seeds]
        digits = 3 if env.startswith("MiniGrid") else 1
        met = ("met" if statistics.mean(returns) >= target
               else f"missed by {target - statistics.mean(returns):.{digits}f}")
        partial = sum(1 for _, s, _ in seeds if s.get("partial"))
        seeds_text = f"{len(seeds)}" + (f" ({partial} stopped early)" if partial else "")
        print(f"| {env} | {algo} | {layout} | {seeds_text} | {fmt(returns, digits)} | {target} ({met}) | {paper} | "
              f"{fmt(evals, digits)} | {fmt([s['seconds'] for _, s, _ in seeds], 0)} | "
              f"{fmt([s['steps_per_second'] for _, s, _ in seeds], 0)} | {fmt([s['trees'] for _, s, _ in seeds], 0)} | "
              f"{fmt([s['steps'] for _, s, _ in seeds], 0)} |")
        for seed, _, rows in seeds:
            by_plot.setdefault((env, algo), []).append((f"{layout}, seed {seed}", rows))
    for (env, algo), curves in by_plot.items():
        svg(curves_dir / f"{env}-{algo}.svg", f"{env}, {algo.upper()} (paper settings)", curves)


if __name__ == "__main__":
    main()
