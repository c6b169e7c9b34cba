"""Figure of ringjump sensitivity / merge: sweeps as lines, elasticities and indices as bars,
Sobol second-order indices as a matrix.

Usage: plot_sensitivity.py STUDY.json STUDY.png
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


UNITS = {"k_bend": "N m/rad", "b_bend": "N m s/rad", "k_ground": "N/m", "b_ground": "N s/m",
         "dt_s": "s", "stored_energy_J": "J"}


def label(name):
    return f"{name} [{UNITS[name]}]" if name in UNITS else name


def sweeps(a):
    n = len(a["sweeps"])
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, s in zip(axes.flat, a["sweeps"]):
        pairs = [(v, h * 1e3, f) for v, h, f in zip(s["values"], s["apex_height_m"],
                                                     s["peak_ground_force_N"]) if h is not None]
        if not pairs:
            continue
        xs, hs, fs = zip(*pairs)
        ax.plot(xs, hs, "o-", color="tab:blue")
        ax.set_xlabel(label(s["parameter"]))
        ax.set_ylabel("apex [mm]", color="tab:blue")
        if max(xs) / max(min(xs), 1e-300) > 20:
            ax.set_xscale("log")
        twin = ax.twinx()
        twin.plot(xs, fs, "s--", color="tab:red", ms=4)
        twin.set_ylabel("peak ground force [N]", color="tab:red")
        ax.set_title(f"corr(force, apex) {s['peak_force_height_correlation']:+.2f}", fontsize=9)
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle(f"{a['study']}: one at a time ({a['shape']})")
    return fig


def draw_bars(ax, a, title, series, ylabel):
    names = a["parameters"]
    width = 0.8 / len(series)
    for k, (label, values, low, high) in enumerate(series):
        xs = [i + (k - (len(series) - 1) / 2) * width for i in range(len(names))]
        errors = None
        if low is not None:
            errors = [[v - lo for v, lo in zip(values, low)], [hi - v for v, hi in zip(values, high)]]
        ax.bar(xs, values, width, yerr=errors, capsize=3, label=label)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=20, ha="right")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)


def bars(a, title, series, ylabel):
    fig, ax = plt.subplots(figsize=(max(6, 1.1 * len(a["parameters"]) + 2), 4))
    draw_bars(ax, a, title, series, ylabel)
    return fig


def draw_s2(ax, a):
    """The second-order indices S2[i][j] (i < j; SALib leaves the rest empty), each with its
    half-width S2_conf, as a matrix: noise shows as values within their half-width of 0."""
    names, s2, conf = a["parameters"], a["S2"], a["S2_conf"]
    k = len(names)
    values = [[float("nan") if s2[i][j] is None else s2[i][j] for j in range(k)] for i in range(k)]
    # At least +-0.1 on the colour scale: an S2 of 0.01 is noise and should look pale.
    limit = max([abs(v) for row in values for v in row if v == v] + [0.1])
    image = ax.imshow(values, cmap="RdBu_r", vmin=-limit, vmax=limit)
    for i in range(k):
        for j in range(k):
            if s2[i][j] is not None:
                half = conf[i][j]
                text = f"{s2[i][j]:.2f}" + ("" if half is None else f"\n+-{half:.2f}")
                ax.text(j, i, text, ha="center", va="center", fontsize=7)
    ax.set_xticks(range(k))
    ax.set_xticklabels(names, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(k))
    ax.set_yticklabels(names, fontsize=8)
    ax.set_title("second order S2 (row with column), +- SALib's half-width", fontsize=9)
    plt.colorbar(image, ax=ax, shrink=0.8)


def main(json_path, png_path):
    with open(json_path) as f:
        a = json.load(f)
    method = a["method"]
    if method == "sweep":
        fig = sweeps(a)
    elif method == "local":
        series = [(f"relative step {e['relative_step']}", [e["elasticity"][n] for n in a["parameters"]],
                   None, None) for e in a["elasticities"]]
        fig = bars(a, f"{a['study']}: local elasticities of the apex ({a['shape']})", series,
                   "d ln(apex) / d ln(p)")
    elif method == "morris":
        # mu* with SALib's half-width mu_star_conf (null with fewer than 2 resamples).
        mu_star = [v * 1e3 for v in a["mu_star"]]
        conf = [0.0 if c is None else c * 1e3 for c in a["mu_star_conf"]]
        series = [("mu*", mu_star, [m - c for m, c in zip(mu_star, conf)],
                   [m + c for m, c in zip(mu_star, conf)]),
                  ("sigma", [v * 1e3 for v in a["sigma"]], None, None)]
        fig = bars(a, f"{a['study']}: Morris elementary effects ({a['shape']})", series,
                   "effect on the apex over the range [mm]")
    else:
        series = [("first order S1", a["S1"], a["S1_low"], a["S1_high"]),
                  ("total ST", a["ST"], a["ST_low"], a["ST_high"])]
        title = f"{a['study']}: Sobol indices of the apex, 95 % intervals ({a['shape']})"
        if a.get("S2") is None:
            fig = bars(a, title, series, "share of the apex's variance")
        else:
            k = len(a["parameters"])
            fig, (left, right) = plt.subplots(1, 2, figsize=(max(10, 1.5 * k + 4), 4.8),
                                              gridspec_kw={"width_ratios": [1.3, 1]})
            draw_bars(left, a, title, series, "share of the apex's variance")
            draw_s2(right, a)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
