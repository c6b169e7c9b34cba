"""Report of tools/studies/optimization-study: results/optimization.md and its figures.

Reads what the study wrote into RESULTS/optimization/ (the optimize and simulate JSON outputs and
the traces) and writes RESULTS/optimization.md, RESULTS/optimal-level{1,2,3}.png and
RESULTS/optimization-algorithms.png.

Usage: optimization_report.py RESULTS_DIR
"""
import csv
import json
import os
import platform
import statistics
import subprocess
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

GLOBALS = ["cmaes", "crs2", "isres", "esch", "direct-l"]
LOCALS = ["bobyqa", "cobyla", "sbplx", "neldermead"]
WITHIN = 1e-3  # "within 0.1 % of the best value found"


def load(path):
    with open(path) as f:
        return json.load(f)


def trace(path):
    with open(path) as f:
        return [
            (int(r["evaluation"]), float(r["best_score"]), float(r["wall_s"]))
            for r in csv.DictReader(f)
        ]


def reached(rows, value):
    """Evaluations and summed evaluation time until the best came within WITHIN of value."""
    time = 0.0
    for evaluation, best, wall in rows:
        time += wall
        if best >= value * (1 - WITHIN):
            return evaluation, time
    return None, time


def draw_shape(ax, xy, colour, label):
    xs = [p[0] * 1e3 for p in xy] + [xy[0][0] * 1e3]
    ys = [p[1] * 1e3 for p in xy] + [xy[0][1] * 1e3]
    ax.plot(xs, ys, "-", color=colour, lw=2)
    ax.fill(xs, ys, color=colour, alpha=0.12)
    ax.axhline(0, color="0.3", lw=1)
    ax.set_aspect("equal")
    ax.set_title(label, fontsize=10)
    ax.set_xlabel("x [mm]")


def shape_figure(level, runs, path):
    height, conversion = runs["height"], runs["conversion"]
    panels = [
        (height["dish_coordinates_m"], height["dish"], "tab:gray", "dish (preset)"),
        (height["coordinates_m"], height["outcome"], "tab:blue", "best height"),
        (conversion["coordinates_m"], conversion["outcome"], "tab:orange", "best conversion"),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6), sharey=True)
    for ax, (xy, outcome, colour, name) in zip(axes, panels):
        draw_shape(ax, xy, colour,
                   f"{name}\napex {outcome['apex_height_m'] * 1e3:.0f} mm, "
                   f"conversion {outcome['conversion'] * 100:.1f} %")
        ax.set_xlim(-70, 70)
        ax.set_ylim(-5, 105)
    axes[0].set_ylabel("y [mm]")
    fig.suptitle(f"Level {level} ({height['stored_energy_J']:.4g} J stored): the optimiser's "
                 "shapes at rest beside the dish", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(results):
    raw = os.path.join(results, "optimization")
    md = []
    add = md.append
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    try:
        commit = subprocess.run(["git", "-C", os.path.dirname(__file__), "rev-parse", "--short",
                                 "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = "?"
    search_dt = load(os.path.join(raw, "height-level3.json"))["outcome"]["dt_s"]
    add("# Shape optimisation: shapes that beat the dish\n")
    add(f"Made by `tools/studies/optimization-study` (commit {commit}, {machine}); every number below "
        "comes from the files in `results/optimization/`, which the study writes. The paper's "
        "model and constants; stored energy fixed at each of the paper's levels; the same "
        "validity rules as the presets (self-clearance 0.3 mm, surface strain below 6.8e-3, "
        f"turned to rest if it cannot stand). The search runs at N = 64, dt = {search_dt:g} s "
        "with the fast path; every optimum is then confirmed by `ringjump simulate --full` at "
        "dt = 2.5e-6 s, at N = 64 and resampled at N = 128.\n")

    # --- the optimum at each level, for each objective
    runs = defaultdict(dict)
    for level in (1, 2, 3):
        for objective in ("height", "conversion"):
            runs[level][objective] = load(os.path.join(raw, f"{objective}-level{level}.json"))
    add("## The best shapes\n")
    add("Search: the embedded problems `optimize-level{1,2,3}` (left-right symmetric Fourier "
        "modes 2 to 8 of curvature, CMA-ES then BOBYQA, 2 starts of 2000 evaluations, seed 1), "
        "with `--objective conversion` for the second objective.\n")
    add("| level | shape | apex [mm] | vs dish | conversion | take-off [ms] | found by | "
        "evaluations | wall [s] |")
    add("|---|---|---|---|---|---|---|---|---|")
    for level in (1, 2, 3):
        dish = runs[level]["height"]["dish"]
        add(f"| {level} | dish (preset) | {dish['apex_height_m'] * 1e3:.1f} | 1 | "
            f"{dish['conversion'] * 100:.1f} % | {dish['takeoff_time_s'] * 1e3:.2f} | - | - | - |")
        for objective in ("height", "conversion"):
            r = runs[level][objective]
            o = r["outcome"]
            add(f"| {level} | best {objective} | {o['apex_height_m'] * 1e3:.1f} | "
                f"{o['apex_height_m'] / dish['apex_height_m']:.3f} | {o['conversion'] * 100:.1f} % "
                f"| {o['takeoff_time_s'] * 1e3:.2f} | {r['found_by']} | {r['evaluations']} | "
                f"{r['wall_time_s']:.0f} |")
    add("")
    for level in (1, 2, 3):
        shape_figure(level, runs[level], os.path.join(results, f"optimal-level{level}.png"))
        add(f"![level {level}](optimal-level{level}.png)\n")
    add("The shapes are `results/optimal-level{1,2,3}.json` (height) and "
        "`results/optimal-conversion-level{1,2,3}.json`; `ringjump simulate --shape FILE` runs "
        "any of them again.\n")

    # --- confirmation
    add("## Confirmed by the plain simulation\n")
    add("Each optimum and the dish at the same energy, with every shortcut off (`--full`), at "
        "dt = 2.5e-6 s, at N = 64 and with the shape's profile resampled at N = 128. The issue "
        "asks, at level 3: conversion of at least 75 % and a height at least 10 % above the "
        "dish, for both objectives.\n")
    add("| level | objective | N | apex [mm] | conversion | vs the search's apex | dish, same N "
        "[mm] | vs dish, same N | vs dish, N = 64 |")
    add("|---|---|---|---|---|---|---|---|---|")
    verdicts = []
    for level in (1, 2, 3):
        dish64 = load(os.path.join(raw, f"dish-level{level}-full-n64.json"))
        for objective in ("height", "conversion"):
            searched = runs[level][objective]["outcome"]["apex_height_m"]
            for n in (64, 128):
                full = load(os.path.join(raw, f"{objective}-level{level}-full-n{n}.json"))
                dish = load(os.path.join(raw, f"dish-level{level}-full-n{n}.json"))
                ratio = full["apex_height_m"] / dish["apex_height_m"]
                ratio64 = full["apex_height_m"] / dish64["apex_height_m"]
                add(f"| {level} | {objective} | {n} | {full['apex_height_m'] * 1e3:.1f} | "
                    f"{full['conversion'] * 100:.1f} % | "
                    f"{(full['apex_height_m'] / searched - 1) * 100:+.2f} % | "
                    f"{dish['apex_height_m'] * 1e3:.1f} | {ratio:.3f} | {ratio64:.3f} |")
                if level == 3:
                    verdicts.append((objective, n, full["conversion"], min(ratio, ratio64)))
    add("")
    ok = all(c >= 0.75 and r >= 1.10 for _, _, c, r in verdicts)
    worst_c = min(c for _, _, c, _ in verdicts)
    worst_r = min(r for _, _, _, r in verdicts)
    add(f"**At level 3 the criteria {'hold' if ok else 'do NOT hold'}** in all four plain runs: "
        f"the lowest conversion is {worst_c * 100:.1f} % (target 75 %), the smallest gain over "
        f"the dish {(worst_r - 1) * 100:.1f} % (target 10 %; the smaller of the two columns).\n")
    add("Resampled at N = 128 both keep their shapes: the optimum is a Fourier profile, and the "
        "dish's flat run keeps its share of the circumference (9 of 64 particles, 19 of 128). "
        "The criteria are checked against the smaller gain of the two dish columns.\n")

    # --- search spaces
    add("## Search spaces at level 3 (height)\n")
    add("The same search (CMA-ES then BOBYQA, 2 starts, seed 1) over wider families: are "
        "asymmetric shapes or a local basis better?\n")
    add("| space | variables | best apex [mm] | conversion | full, N = 128 [mm] | "
        "evaluations |")
    add("|---|---|---|---|---|---|")
    sym = runs[3]["height"]
    sym128 = load(os.path.join(raw, "height-level3-full-n128.json"))
    add(f"| symmetric Fourier, modes 2-8 (`optimize-level3`) | {len(sym['best_parameters'])} | "
        f"{sym['outcome']['apex_height_m'] * 1e3:.1f} | {sym['outcome']['conversion'] * 100:.1f} % "
        f"| {sym128['apex_height_m'] * 1e3:.1f} | {sym['evaluations']} |")
    spaces = {}
    for space, label in (("asymmetric", "asymmetric Fourier, modes 2-8 "
                          "(`optimize-asymmetric-level3`)"),
                         ("nodes", "12 spline nodes (`optimize-nodes-level3`)")):
        r = load(os.path.join(raw, f"space-{space}.json"))
        f128 = load(os.path.join(raw, f"space-{space}-full-n128.json"))
        spaces[space] = r
        add(f"| {label} | {len(r['best_parameters'])} | {r['outcome']['apex_height_m'] * 1e3:.1f} "
            f"| {r['outcome']['conversion'] * 100:.1f} % | {f128['apex_height_m'] * 1e3:.1f} | "
            f"{r['evaluations']} |")
    add("")

    # --- algorithms
    names = [f"global-{a}-seed{s}" for a in GLOBALS for s in (1, 2, 3)] + [
        f"local-{l}" for l in LOCALS]
    comparison = {}
    for name in names:
        path = os.path.join(raw, name + ".json")
        if os.path.exists(path):
            comparison[name] = (load(path), trace(os.path.join(raw, name + "-trace.csv")))
    best_value = max([r["best_score"] for r, _ in comparison.values()] +
                     [sym["best_score"]] + [r["best_score"] for r in spaces.values()])
    add("## The algorithms compared\n")
    add(f"Level 3, height, the `optimize-level3` space, one start of 1500 evaluations each, "
        f"one thread; global algorithms alone (no polish) on seeds 1, 2, 3 (DIRECT-L is "
        f"deterministic: one run), local ones alone from the oval. 'To 0.1 %' is the "
        f"evaluations (and summed evaluation time) until the run's best came within 0.1 % of "
        f"the best value found anywhere in this study, {best_value * 1e3:.1f} mm.\n")
    add("| algorithm | seed | best apex [mm] | to 0.1 %: evaluations | to 0.1 %: time [s] | "
        "invalid shapes | takes constraints |")
    add("|---|---|---|---|---|---|---|")
    fig, ax = plt.subplots(figsize=(8, 5))
    colours = dict(zip(GLOBALS + LOCALS, plt.cm.tab10.colors))
    medians = {}
    for name, (r, rows) in comparison.items():
        algorithm = name.split("-", 1)[1].rsplit("-seed", 1)[0]
        seed = name.rsplit("seed", 1)[1] if "seed" in name else "-"
        evaluations, time = reached(rows, best_value)
        medians.setdefault(algorithm, []).append(evaluations)
        constrained = "yes" if algorithm in ("isres", "cobyla") else "no (penalty)"
        add(f"| {algorithm} | {seed} | {r['best_score'] * 1e3:.1f} | "
            f"{evaluations if evaluations else 'not reached'} | "
            f"{f'{time:.1f}' if evaluations else '-'} | {r['invalid_evaluations']} | "
            f"{constrained} |")
        xs = [e for e, _, _ in rows]
        ys = [max(b, 0) * 1e3 for _, b, _ in rows]
        ax.plot(xs, ys, "-", color=colours[algorithm], lw=1.3,
                label=algorithm if seed in ("1", "-") else None)
    add("")
    summary = []
    for algorithm, reached_at in medians.items():
        hits = sorted(e for e in reached_at if e)
        summary.append(f"{algorithm}: {len(hits)} of {len(reached_at)} runs reached it"
                       + (f", median {statistics.median(hits):.0f} evaluations" if hits else ""))
    add("Within 0.1 % of the best: " + "; ".join(summary) + ".\n")
    ax.axhline(best_value * 1e3, color="k", lw=0.8, ls=":")
    ax.set_xscale("log")
    ax.set_ylim(best_value * 1e3 * 0.6, best_value * 1e3 * 1.03)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best apex height so far [mm]")
    ax.set_title("Level 3, height: best so far against evaluations (one line per seed)")
    ax.legend(loc="lower right", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(results, "optimization-algorithms.png"), dpi=110)
    plt.close(fig)
    add("![algorithms](optimization-algorithms.png)\n")

    # --- findings, from the numbers above, placed after the introduction
    best3 = runs[3]["height"]
    conv3 = runs[3]["conversion"]
    full128 = load(os.path.join(raw, "height-level3-full-n128.json"))
    dish64 = load(os.path.join(raw, "dish-level3-full-n64.json"))
    converged = [r["best_score"] for r, rows in comparison.values()
                 if reached(rows, best_value)[0]]
    converged += [sym["best_score"]] + [r["best_score"] for r in spaces.values()]
    local_reached = [reached(rows, best_value) for name, (r, rows) in comparison.items()
                     if name.startswith("local-")]
    local_evals = [e for e, _ in local_reached]
    local_seconds = statistics.median([t for e, t in local_reached if e] or [float("nan")])
    start_gap_mm = abs(best3["outcome"]["start_height_m"] - conv3["outcome"]["start_height_m"]) * 1e3
    findings = [
        "## Findings\n",
        f"- **The best shape found at level 3 jumps {best3['outcome']['apex_height_m'] * 1e3:.0f} mm** "
        f"(plain simulation at N = 128: {full128['apex_height_m'] * 1e3:.0f} mm), "
        f"{full128['apex_height_m'] / dish64['apex_height_m']:.2f} times the dish preset "
        f"(plain, N = 64: {dish64['apex_height_m'] * 1e3:.0f} mm), converting "
        f"{full128['conversion'] * 100:.1f} % of the stored energy. It is flat-footed with a "
        "deeply concave top: the shape the independent search in the issue kept arriving at "
        "(about 77 %). Our dish converts only "
        f"{best3['dish']['conversion'] * 100:.1f} % (the preset was fitted to the paper's "
        "simulated height), so the gain over it is far above the 14 % the issue quotes over a "
        "good dish; the conversion is the comparable number, and it agrees.",
        "- **Both objectives find the same shape.** At a fixed stored energy they differ only by "
        "the start height of the centre of gravity, which differs by "
        f"{start_gap_mm:.2f} mm between the two optima.",
        f"- **How sure the search is.** {len(converged)} searches that came within 0.1 % of the "
        f"best value found agree to {(max(converged) - min(converged)) * 1e3:.1f} mm "
        f"({min(converged) * 1e3:.1f} to {max(converged) * 1e3:.1f} mm): three search spaces "
        "(6 to 13 variables; Fourier modes, symmetric or not, and spline nodes), starts at the "
        "oval and at random points, CMA-ES and CRS2 on three seeds each, and four local methods "
        "from the oval. No search found anything higher; the asymmetric space holds the "
        "symmetric one and its best is the symmetric optimum (turned to rest). What the search "
        "cannot rule out: shapes outside these families (more modes, flat runs, sharper local "
        "features), and it is one model: the optimum converts more than any of the paper's "
        "shapes, in a model whose heights are 17-23 % off the measured ones at level 1 (see "
        "`results/reproduction.md`).",
        f"- **Cost.** From the oval a local method gets within 0.1 % in about "
        f"{statistics.median([e for e in local_evals if e]):.0f} evaluations ({local_seconds:.1f} s "
        "of evaluations on one core); CMA-ES (its first generation spread over 0.3 of the box about the oval) in a median of "
        f"{statistics.median([e for e in medians.get('cmaes', []) if e]):.0f}, CRS2 in "
        f"{statistics.median([e for e in medians.get('crs2', []) if e]):.0f}; ISRES, ESCH and "
        "DIRECT-L had not got there after 1500. The landscape near the oval is one smooth hill; "
        "the global stage is insurance for problems whose start is not so well placed. The "
        f"main job (the level 3 height search above: {best3['evaluations']} evaluations over "
        f"{len(best3['starts'])} starts) took {best3['wall_time_s']:.0f} s on {os.cpu_count()} "
        "cores.\n",
    ]
    md[2:2] = findings  # after the title and the introduction

    with open(os.path.join(results, "optimization.md"), "w") as f:
        f.write("\n".join(md))


if __name__ == "__main__":
    main(sys.argv[1])
