#!/usr/bin/env python3
"""Turns gbrl_bench result files into docs: SVG plots of time against N and against K, and a
markdown table of every case.

    bench/benchmark_report.py bench_results/benchmarks_t1.json [more.json ...]

writes docs/plots/*.svg and docs/benchmark-cases.md under the repository root. Later files override
earlier ones for a case of the same name. Only the standard library is used.
"""
import json
import math
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"]


def load(paths):
    cases, meta = {}, []
    for path in paths:
        data = json.loads(pathlib.Path(path).read_text())
        meta.append((path, data.get("machine"), data.get("date_utc"), data.get("source")))
        for case in data["cases"]:
            cases[case["name"]] = case
    return cases, meta


def median(case):
    timing = case.get("timing")
    return timing["median_s"] if timing else None


def log_ticks(lo, hi):
    ticks = []
    e = math.floor(math.log10(lo))
    while 10 ** e <= hi * 1.0001:
        for m in (1, 2, 5):
            v = m * 10 ** e
            if lo / 1.0001 <= v <= hi * 1.0001:
                ticks.append(v)
        e += 1
    return ticks


def seconds_label(v):
    if v >= 1:
        return f"{v:g} s"
    if v >= 1e-3:
        return f"{v * 1e3:g} ms"
    return f"{v * 1e6:g} us"


def count_label(v):
    return f"{int(v):,}"


def svg_loglog(path, title, x_title, series):
    """series: list of (label, [(x, seconds)]) drawn on log-log axes."""
    series = [(label, sorted(points)) for label, points in series if points]
    if not series:
        return False
    width, height, left, right, top, bottom = 760, 440, 80, 260, 40, 50
    xs = [x for _, pts in series for x, _ in pts]
    ys = [y for _, pts in series for _, y in pts]
    x_lo, x_hi = min(xs) / 1.3, max(xs) * 1.3
    y_lo, y_hi = min(ys) / 1.5, max(ys) * 1.5
    sx = lambda x: left + (width - left - right) * (math.log(x) - math.log(x_lo)) / (math.log(x_hi) - math.log(x_lo))
    sy = lambda y: height - bottom - (height - top - bottom) * (math.log(y) - math.log(y_lo)) / (
        math.log(y_hi) - math.log(y_lo))
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" '
           'font-size="12"><rect width="100%" height="100%" fill="white"/>',
           f'<text x="{(width - right) / 2}" y="22" text-anchor="middle" font-size="15">{title}</text>']
    for x in sorted(set(xs)):
        out.append(f'<line x1="{sx(x):.1f}" y1="{top}" x2="{sx(x):.1f}" y2="{height - bottom}" stroke="#ddd"/>'
                   f'<text x="{sx(x):.1f}" y="{height - bottom + 18}" text-anchor="middle">{count_label(x)}</text>')
    for y in log_ticks(y_lo, y_hi):
        out.append(f'<line x1="{left}" y1="{sy(y):.1f}" x2="{width - right}" y2="{sy(y):.1f}" stroke="#eee"/>'
                   f'<text x="{left - 6}" y="{sy(y) + 4:.1f}" text-anchor="end">{seconds_label(y)}</text>')
    out.append(f'<text x="{(left + width - right) / 2}" y="{height - 12}" text-anchor="middle">{x_title} '
               '(log scale)</text>')
    out.append(f'<text transform="translate(16,{(top + height - bottom) / 2}) rotate(-90)" text-anchor="middle">'
               'median time (log scale)</text>')
    for i, (label, pts) in enumerate(series):
        colour = COLOURS[i % len(COLOURS)]
        line = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in pts)
        out.append(f'<polyline fill="none" stroke="{colour}" stroke-width="1.8" points="{line}"/>')
        for x, y in pts:
            out.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="3" fill="{colour}"/>')
        out.append(f'<line x1="{width - right + 10}" y1="{top + 18 * i}" x2="{width - right + 30}" '
                   f'y2="{top + 18 * i}" stroke="{colour}" stroke-width="2"/><text x="{width - right + 35}" '
                   f'y="{top + 18 * i + 4}">{label}</text>')
    out.append("</svg>")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(out) + "\n")
    return True


def fit_series(cases, threads, features=64, depth=4):
    wanted = [
        ("gbrl greedy l2 D3, fresh batch", "fit/greedy/l2/N{n}/F{f}/D3/depth{d}/t{t}"),
        ("gbrl greedy l2 D3, prebinned", "fit_prebinned/greedy/l2/N{n}/F{f}/D3/depth{d}/t{t}"),
        ("gbrl oblivious cosine D3, fresh", "fit/oblivious/cosine/N{n}/F{f}/D3/depth{d}/t{t}"),
        ("gbrl greedy l2 D1, fresh batch", "fit/greedy/l2/N{n}/F{f}/D1/depth{d}/t{t}"),
        ("gbrl greedy l2 D1, prebinned", "fit_prebinned/greedy/l2/N{n}/F{f}/D1/depth{d}/t{t}"),
        ("XGBoost D1, first round", "fit/xgboost/first_round/N{n}/F{f}/D1/depth{d}/t{t}"),
        ("XGBoost D1, later round", "fit/xgboost/later_round/N{n}/F{f}/D1/depth{d}/t{t}"),
    ]
    series = []
    for label, pattern in wanted:
        pts = []
        for n in (512, 2048, 16384, 131072):
            case = cases.get(pattern.format(n=n, f=features, d=depth, t=threads))
            if case and median(case):
                pts.append((n, median(case)))
        series.append((label, pts))
    return series


def predict_series(cases, threads, by):
    series = []
    for label, prefix in [("gbrl oblivious D3", "predict/oblivious/D3"), ("gbrl greedy D3", "predict/greedy/D3"),
                          ("gbrl oblivious D1", "predict/oblivious/D1"), ("gbrl greedy D1", "predict/greedy/D1"),
                          ("XGBoost D1", "predict/xgboost/D1")]:
        pts = []
        for k in (1000, 10000, 100000):
            for n in (16, 2048, 65536):
                if (by == "K" and n != 2048) or (by == "N" and k != 10000):
                    continue
                case = cases.get(f"{prefix}/K{k}/N{n}/t{threads}")
                if case and median(case):
                    pts.append((k if by == "K" else n, median(case)))
        series.append((label, pts))
    return series


def fmt_seconds(s):
    if s is None:
        return ""
    return seconds_label(float(f"{s:.4g}"))


def table(cases, meta):
    lines = ["# Every benchmark case", "",
             "Generated by `bench/benchmark_report.py` from " + ", ".join(f"`{p}`" for p, *_ in meta) + ".",
             "Medians over the timed rounds; the ratio is against XGBoost's comparable figure from the same",
             "run (fit: its later round for `fit_prebinned`, its first round for a fresh batch; predict: its",
             "1-output forest of the same K and N). See benchmarks.md for the machine, load and commands.", "",
             "| case | median | min | max | rounds | vs XGBoost |", "|---|---|---|---|---|---|"]
    for name in sorted(cases):
        case = cases[name]
        timing = case.get("timing")
        if not timing:
            extra = ", ".join(f"{k} {case[k]:.6g}" if isinstance(case.get(k), float) else f"{k} {case.get(k)}"
                              for k in ("wall_s", "steps_per_s", "steps_per_s_last_tenth", "peak_rss_mib",
                                        "mean_return_last_100", "trees") if k in case)
            lines.append(f"| {name} | {extra} | | | | |")
            continue
        ratio = ""
        if case.get("case") == "fit" and case.get("library") == "gbrl":
            key = "xgboost_ratio_later_round" if case.get("prebinned") else "xgboost_ratio_first_round"
            if key in case:
                ratio = f"{case[key]:.2f}"
        elif "xgboost_ratio" in case:
            ratio = f"{case['xgboost_ratio']:.2f}"
        lines.append(f"| {name} | {fmt_seconds(timing['median_s'])} | {fmt_seconds(timing['min_s'])} | "
                     f"{fmt_seconds(timing['max_s'])} | {timing['samples']} | {ratio} |")
    return "\n".join(lines) + "\n"


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    cases, meta = load(sys.argv[1:])
    plots = ROOT / "docs" / "plots"
    for threads in (1, 2):
        svg_loglog(plots / f"fit-vs-N-t{threads}.svg",
                   f"Fit one depth-4 tree, F 64, 256 bins, {threads} thread(s)", "N samples",
                   fit_series(cases, threads))
        svg_loglog(plots / f"predict-vs-K-t{threads}.svg",
                   f"Predict K depth-4 trees over N 2048, {threads} thread(s)", "K trees",
                   predict_series(cases, threads, "K"))
        svg_loglog(plots / f"predict-vs-N-t{threads}.svg",
                   f"Predict 10,000 depth-4 trees over N samples, {threads} thread(s)", "N samples",
                   predict_series(cases, threads, "N"))
    (ROOT / "docs" / "benchmark-cases.md").write_text(table(cases, meta))


if __name__ == "__main__":
    main()
