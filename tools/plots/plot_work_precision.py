"""Figure of ringjump bench: apex error against run time, one line per integrator and N.

Usage: plot_work_precision.py work-precision.csv work-precision.png
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    with open(csv_path) as f:
        header = f.readline().lstrip("# ").strip()
        rows = list(csv.DictReader(f))
    series = defaultdict(lambda: defaultdict(list))
    baseline = []
    for r in rows:
        if r["full_flight"] == "1":
            baseline.append(r)
            continue
        key = (r["integrator"], int(r["particles"]))
        series[key][float(r["dt_s"])].append(r)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    styles = {"implicit": "o-", "explicit": "s--"}
    for (integrator, n), by_dt in sorted(series.items()):
        points = []
        for dt, rs in sorted(by_dt.items()):
            if any(r.get("unstable") == "1" for r in rs):
                continue  # a step at which some scene went unstable has no error to plot
            worst = max(float(r["relative_error"]) for r in rs)
            mean_time = sum(float(r["wall_time_s"]) for r in rs) / len(rs)
            points.append((mean_time * 1e3, max(worst, 1e-7), dt))
        if not points:
            continue
        xs, ys, dts = zip(*points)
        ax.loglog(xs, ys, styles.get(integrator, "o-"), label=f"{integrator}, N = {n}")
        for x, y, dt in points:
            ax.annotate(f"{dt:.2g} s", (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    for r in baseline:
        ax.loglog(float(r["wall_time_s"]) * 1e3, max(float(r["relative_error"]), 1e-7), "k*", ms=12,
                  label=f"explicit full flight ({r['scene']})")
    ax.axhline(1e-3, color="grey", lw=0.8, ls=":")
    ax.text(ax.get_xlim()[0] * 1.1, 1.1e-3, "1e-3", color="grey", fontsize=8)
    ax.set_xlabel("wall time of one evaluation [ms] (mean over the scenes, one core)")
    ax.set_ylabel("largest relative apex error over the scenes")
    ax.set_title("ringjump: work against precision", fontsize=11)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.text(0.01, 0.005, header[:150], fontsize=6, color="grey")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(png_path, dpi=120)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
