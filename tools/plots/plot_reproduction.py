"""Figure of ringjump reproduce: our apex heights beside the paper's simulation and experiment.

Usage: plot_reproduction.py reproduction.csv reproduction.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(csv_path, png_path):
    with open(csv_path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    labels = [f"{r['shape']}\nlevel {r['level']}" for r in rows]
    series = [
        ("experiment (Table I)", "experiment_m", "0.35"),
        ("paper's simulation", "paper_simulation_m", "tab:orange"),
        ("ringjump", "apex_height_m", "tab:blue"),
    ]
    width = 0.27
    fig, ax = plt.subplots(figsize=(10, 4.2))
    for k, (name, key, colour) in enumerate(series):
        xs = [i + (k - 1) * width for i in range(len(rows))]
        ax.bar(xs, [float(r[key]) * 1e3 for r in rows], width, label=name, color=colour)
    ax.set_xticks(range(len(rows)))
    ax.set_xticklabels(labels, fontsize=8)
    ax.set_ylabel("apex of the centre of gravity [mm]")
    ax.set_title("The paper's 12 scenes: measured, simulated by the paper, simulated by ringjump")
    ax.legend(fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
