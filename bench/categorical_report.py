#!/usr/bin/env python3
"""The table of gbrl_bench's categorical/ cases over several runs, as docs/benchmark-cases.md shows it.

    bench/categorical_report.py bench_results/categorical_t1_run1.json [more runs...]

Each run's median of a case is one figure; the table gives the median of those figures over the runs,
every run's median, the least time of any round, and the in-process ratios (median over runs) that the
cases record (categorical against the numeric counterpart, a part against the categorical step).
"""

import json
import statistics
import sys

RATIOS = [
    ("ratio_to_numeric", "/ numeric"),
    ("ratio_to_categorical_step", "/ step"),
    ("ratio_to_step_cache_rows", "/ cache-rows step"),
    ("ratio_to_binning", "/ library binning"),
]


def seconds(value):
    if value < 1e-3:
        return f"{value * 1e6:.1f} us"
    if value < 1:
        return f"{value * 1e3:.3f} ms"
    return f"{value:.3f} s"


def main(paths):
    runs = [json.load(open(path)) for path in paths]
    print("| case | median of run medians | run medians | min | ratios (median over runs) |")
    print("|---|---|---|---|---|")
    for first in runs[0]["cases"]:
        name = first["name"]
        same = [next(c for c in run["cases"] if c["name"] == name) for run in runs]
        if "timing" not in first:
            if "phases" in first:
                total = statistics.median(c["total_median_s"] for c in same)
                parts = ", ".join(
                    f"{phase} {seconds(statistics.median(c['phases'][phase]['median_s'] for c in same))}"
                    for phase in first["phases"]
                )
                print(f"| {name} | {seconds(total)} | {parts} | | |")
            continue
        medians = [c["timing"]["median_s"] for c in same]
        least = min(c["timing"]["min_s"] for c in same)
        ratios = []
        for key, label in RATIOS:
            if key in first:
                ratios.append(f"{statistics.median(c[key] for c in same):.3f} {label}")
        if "ns_per_sample_tree" in first:
            ratios.append(f"{statistics.median(c['ns_per_sample_tree'] for c in same):.3f} ns/sample-tree")
        if "gb_per_s" in first:
            ratios.append(f"{statistics.median(c['gb_per_s'] for c in same):.1f} GB/s")
        print(
            f"| {name} | {seconds(statistics.median(medians))} | {', '.join(seconds(m) for m in medians)} | "
            f"{seconds(least)} | {'; '.join(ratios)} |"
        )
    for path, run in zip(paths, runs):
        print(
            f"\n{path}: {run['date_utc']} to {run.get('date_utc_end')}, load {run['machine']['load_averages_1_5_15min']}"
            f" before, {run.get('load_averages_after')} after",
            end="",
        )
    print()


if __name__ == "__main__":
    main(sys.argv[1:])
