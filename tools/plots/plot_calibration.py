"""Figure of ringjump calibrate: measured heights against the model's, before and after the fit
and cross-validated; and the cost against iterations.

Usage: plot_calibration.py calibration.json calibration.png
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(json_path, png_path):
    with open(json_path) as f:
        fit = json.load(f)
    rows = fit["rows"]
    measured = [r["measured_m"] * 1e3 for r in rows]
    fig, (ax, cost) = plt.subplots(1, 2, figsize=(10, 4.3), gridspec_kw={"width_ratios": [1.4, 1]})
    marks = [("start_m", "paper's constants", "o", "0.55"),
             ("fitted_m", "fitted", "s", "tab:blue"),
             ("leave_one_out_m", "left out of the fit", "^", "tab:orange")]
    for key, name, marker, colour in marks:
        pairs = [(m, r[key] * 1e3) for m, r in zip(measured, rows) if r.get(key) is not None]
        if pairs:
            ax.plot(*zip(*pairs), marker, color=colour, label=name, ms=6, mfc="none" if marker == "^" else colour)
    top = max(measured) * 1.15
    ax.plot([0, top], [0, top], "k-", lw=0.8)
    ax.fill_between([0, top], [0, top * 0.9], [0, top * 1.1], color="0.9", label="within 10 %")
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_aspect("equal")
    ax.set_xlabel("measured apex [mm]")
    ax.set_ylabel("simulated apex [mm]")
    ax.set_title(f"Heights: RMS error {fit['rms_relative_error'] * 100:.1f} % fitted")
    ax.legend(fontsize=8, loc="upper left")
    history = fit["solver"]["cost_history"]
    cost.semilogy(range(len(history)), history, "o-")
    cost.set_xlabel("successful Ceres step")
    cost.set_ylabel("cost (1/2 sum of squared residuals)")
    title = "Cost against iterations"
    if fit["solver"].get("termination_type"):  # older calibration.json files have none
        title += f": {fit['solver']['termination_type']}"
    if fit.get("chi2_per_dof") is not None:
        title += f", chi2/dof {fit['chi2_per_dof']:.2f}"
    cost.set_title(title)
    cost.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
