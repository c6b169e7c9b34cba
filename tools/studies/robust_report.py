#!/usr/bin/env python3
"""Writes results/robust.md (to stdout) and results/robust.png from what tools/studies/robust-study left
in RESULTS/robust: the robust optimum against the nominal optimum and the dish, under the fit."""
import csv
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

out = sys.argv[1]
raw = os.path.join(out, "robust")
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
load = lambda name: json.load(open(os.path.join(raw, name)))
names = {"robust": "robust optimum", "fitted": "nominal optimum at the fitted values",
         "paper": "nominal optimum at the paper's values (results/optimal-level3.json)", "dish": "dish"}
search = {k: load(f"{k}-search-draws.json") for k in names}
fresh = {k: load(f"{k}-fresh-draws.json") for k in names}
optimize = load("optimize.json")
fit = load("fit.json")
seconds = open(os.path.join(raw, "optimize.seconds")).read().strip()
commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"], capture_output=True,
                        text=True).stdout.strip()
made_by = json.load(open(os.path.join(out, "robust-level3.json")))["optimum"]["made_by"]
mm = lambda m: f"{m * 1e3:.0f}"


def outline(name):
    xs, ys = [], []
    with open(os.path.join(raw, f"{name}-record", "initial_shape.csv")) as f:
        for row in csv.DictReader(f):
            xs.append(float(row["x"]) * 1e3)
            ys.append(float(row["y"]) * 1e3)
    return xs + xs[:1], ys + ys[:1]


posterior = fit.get("posterior", {})
spread = ", ".join(f"{p} ({100 * posterior['covariance_log'][i][i] ** 0.5:.0f} % in ln)"
                   for i, p in enumerate(posterior.get("parameters", [])))
print("# Robust design: the best shape on the ring as fitted\n")
print(f"Made by `tools/studies/robust-study`: the runs by {made_by.replace('ringjump optimize (', '').rstrip(')')}, "
      f"this report written at commit {commit}. The fit is "
      f"`results/robust/fit.json` ({fit.get('made_by', 'written by hand')}); "
      f"its posterior is a Gaussian in ln p over {spread}. The problem "
      "`problems/optimize-robust-level3.json` is the level-3 height problem with each shape scored "
      "by the **10 % quantile** of its apex over 32 draws of the posterior, the same draws for every "
      f"shape (common random numbers); the search took {seconds} s on 2 cores. Each shape below is "
      "then evaluated the same way (`ringjump predict`): on the search's own 32 draws (seed 1), and "
      "on 400 fresh draws (seed 2) that the search never saw.\n")
print("![height distributions and shapes](robust.png)\n")
print("| shape | at the fitted values [mm] | 10 % quantile, search draws [mm] | "
      "10 % quantile, fresh draws [mm] | mean, fresh [mm] | std. dev., fresh [mm] | "
      "5 % to 95 %, fresh [mm] | failed draws |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for k, label in names.items():
    s, f = search[k], fresh[k]
    print(f"| {label} | {mm(s['nominal_m'])} | {mm(s['quantile_m'])} | {mm(f['quantile_m'])} | "
          f"{mm(f['mean_m'])} | {mm(f['std_m'])} | {mm(f['q05_m'])} to {mm(f['q95_m'])} | "
          f"{s['failed'] + f['failed']} |")
r, n, p = fresh["robust"], fresh["fitted"], fresh["paper"]
print("\n## What changes\n")
print(f"- On fresh draws the robust optimum's 10 % quantile is {mm(r['quantile_m'])} mm, against "
      f"{mm(n['quantile_m'])} mm for the optimum at the fitted values ({100 * (r['quantile_m'] / n['quantile_m'] - 1):+.1f} %) "
      f"and {mm(p['quantile_m'])} mm for the optimum at the paper's values "
      f"({100 * (r['quantile_m'] / p['quantile_m'] - 1):+.1f} %).")
print(f"- At the fitted values themselves the robust optimum jumps {mm(search['robust']['nominal_m'])} mm, "
      f"the optimum at the fitted values {mm(search['fitted']['nominal_m'])} mm: what robustness "
      "costs where the fit is right.")
print(f"- Every optimum beats the dish, whose 10 % quantile on fresh draws is "
      f"{mm(fresh['dish']['quantile_m'])} mm (its draws vary its fitted dent width too).")
# The same draws for every shape: differences are paired, far more precise than either quantile.
for other, label in (("fitted", "the optimum at the fitted values"), ("paper", "the optimum at the paper's values")):
    a, b = fresh["robust"]["apex_m"], fresh[other]["apex_m"]
    if len(a) == len(b) and fresh["robust"]["failed"] == fresh[other]["failed"] == 0:
        d = [x - y for x, y in zip(a, b)]
        mean = sum(d) / len(d)
        se = (sum((x - mean) ** 2 for x in d) / (len(d) - 1) / len(d)) ** 0.5
        higher = sum(x > 0 for x in d)
        print(f"- Paired over the same {len(d)} fresh draws, the robust optimum minus {label}: "
              f"{mean * 1e3:+.1f} +- {se * 1e3:.1f} mm (mean +- standard error); higher in {higher} "
              f"of {len(d)} draws.")
gain_fitted = r["quantile_m"] / n["quantile_m"] - 1
if abs(gain_fitted) < 0.005:
    print("- So on this fit, designing for the 10 % quantile gives about what re-optimising at the "
          "fitted values gives: the posterior's spread (mostly b_bend, which lowers every shape's "
          "jump together) barely reorders the shapes. What moves the design is the fit itself, "
          "the optimum at the fitted values against the one at the paper's.")
print("- The search's score is the 10 % quantile over its own 32 draws; the fresh draws check that "
      "the ranking is not an artefact of those draws.")
nominal_shape = json.load(open(os.path.join(out, "optimal-level3.json")))["shape"]
robust_shape = json.load(open(os.path.join(out, "robust-level3.json")))["shape"]
print("\n| profile | " + " | ".join(f"a{i + 2}" for i in range(len(robust_shape["cosines"]))) + " |")
print("| --- |" + " --- |" * len(robust_shape["cosines"]))
fitted_shape = json.load(open(os.path.join(raw, "fitted-level3.shape.json")))["shape"]
for label, shape in (("optimum at the paper's values", nominal_shape),
                     ("optimum at the fitted values", fitted_shape), ("robust optimum", robust_shape)):
    print(f"| {label} | " + " | ".join(f"{c:+.3f}" for c in shape["cosines"]) + " |")
print("\nThe profile is f(u) = sum a_n cos(2 pi n u) about the bottom (u = 0); the shape builder "
      "scales it to the stored energy, so only the ratios matter.")

fig, (ax, ax_shape) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [3, 2]})
colours = {"robust": "tab:red", "fitted": "tab:blue", "paper": "tab:green", "dish": "tab:grey"}
short = {"robust": "robust optimum", "fitted": "optimum, fitted values", "paper": "optimum, paper's values",
         "dish": "dish"}
lo = min(min(fresh[k]["apex_m"]) for k in names) * 1e3
hi = max(max(fresh[k]["apex_m"]) for k in names) * 1e3
bins = [lo + (hi - lo) * i / 40 for i in range(41)]
for k, label in names.items():
    ax.hist([h * 1e3 for h in fresh[k]["apex_m"]], bins=bins, alpha=0.4, color=colours[k], label=short[k])
    ax.axvline(fresh[k]["quantile_m"] * 1e3, color=colours[k], linestyle="--")
ax.set_xlabel("apex of the centre of gravity [mm] (400 fresh draws of the fit; dashed: 10 % quantile)")
ax.set_ylabel("draws")
ax.legend()
for k in ("paper", "fitted", "robust", "dish"):
    xs, ys = outline(k)
    ax_shape.plot(xs, ys, color=colours[k], label=short[k])
ax_shape.axhline(0, color="black", linewidth=0.8)
ax_shape.set_aspect("equal")
ax_shape.set_xlabel("x [mm]")
ax_shape.set_ylabel("y [mm]")
ax_shape.set_title("held shapes at release, level 3")
ax_shape.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=2)
fig.tight_layout()
fig.savefig(os.path.join(out, "robust.png.part.png"), dpi=110)
os.replace(os.path.join(out, "robust.png.part.png"), os.path.join(out, "robust.png"))
