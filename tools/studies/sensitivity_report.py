"""Report of tools/studies/sensitivity-study: results/sensitivity.md from the studies' JSON files.

Usage: sensitivity_report.py RESULTS_DIR
"""
import json
import os
import sys


def load(results, name):
    with open(os.path.join(results, "sensitivity", name + ".json")) as f:
        return json.load(f)


def local_table(add, study, label):
    steps = study["elasticities"]
    add(f"**{label}** (apex {study['base_apex_height_m'] * 1e3:.0f} mm): d ln(apex) / d ln(p) "
        "by central differences at three relative steps.\n")
    add("| parameter | " + " | ".join(f"h = {s['relative_step']}" for s in steps) + " |")
    add("|---|" + "---|" * len(steps))
    for name in study["parameters"]:
        add(f"| {name} | " + " | ".join(f"{s['elasticity'][name]:+.3f}" for s in steps) + " |")
    add("")


def step_disagreement(study):
    """Largest difference between the elasticities at the smallest and the middle step."""
    steps = sorted(study["elasticities"], key=lambda s: s["relative_step"])
    small, middle = steps[0], steps[len(steps) // 2]
    return (small["relative_step"], middle["relative_step"],
            max(abs(small["elasticity"][n] - middle["elasticity"][n]) for n in study["parameters"]))


def sobol_table(add, study, label):
    add(f"**{label}**: mean apex {study['mean_apex_height_m'] * 1e3:.0f} mm, standard deviation "
        f"{study['std_apex_height_m'] * 1e3:.0f} mm over the ranges; {study['runs']} runs.\n")
    add("| parameter | S1 | 95 % | ST | 95 % |")
    add("|---|---|---|---|---|")
    order = sorted(range(len(study["parameters"])), key=lambda i: -study["ST"][i])
    for i in order:
        add(f"| {study['parameters'][i]} | {study['S1'][i]:.3f} | [{study['S1_low'][i]:.3f}, "
            f"{study['S1_high'][i]:.3f}] | {study['ST'][i]:.3f} | [{study['ST_low'][i]:.3f}, "
            f"{study['ST_high'][i]:.3f}] |")
    add("")
    # Second order (SALib's S2, S2_conf; absent in studies run with "second_order": false).
    if "S2" in study:
        names = study["parameters"]
        pairs = [(study["S2"][i][l], study["S2_conf"][i][l], names[i], names[l])
                 for i in range(len(names)) for l in range(i + 1, len(names))]
        if pairs:
            s2, conf, a, b = max(pairs, key=lambda p: abs(p[0]))
            conf_text = "" if conf is None else f" +- {conf:.3f}"
            add(f"Largest second-order index: {a} with {b}, S2 = {s2:.3f}{conf_text}.\n")


def sweep_lines(add, study, label):
    add(f"**{label}**:\n")
    add("| swept | range | apex [mm], low to high | peak force [N], low to high | "
        "corr(peak force, apex) |")
    add("|---|---|---|---|---|")
    for s in study["sweeps"]:
        h = [x * 1e3 for x in s["apex_height_m"] if x is not None]
        f = [x for x in s["peak_ground_force_N"] if x is not None]
        add(f"| {s['parameter']} | {s['values'][0]:.3g} to {s['values'][-1]:.3g} | "
            f"{' '.join(f'{x:.0f}' for x in h)} | {' '.join(f'{x:.0f}' for x in f)} | "
            f"{s['peak_force_height_correlation']:+.2f} |")
    add("")


def main(results):
    md = []
    add = md.append
    dl, ol = load(results, "study-dish-local"), load(results, "study-optimum-local")
    dt = dl["dt_s"]
    add("# Sensitivity of the jump\n")
    made_by = dl.get("made_by", "ringjump sensitivity (an unrecorded version)")
    program = made_by[made_by.find("(") + 1:].rstrip(")")  # "ringjump 0.1.0, commit 29ee7ca"
    add("Made by `tools/studies/sensitivity-study` with " + program + " (the studies "
        "`problems/study-*.json`, run by "
        "`ringjump sensitivity`; rows, analyses and figures in `results/sensitivity/`). The "
        "dish at level 3 and the optimiser's best shape (`results/optimal-level3.json`), "
        + (f"N = 64, dt = {dt:g} s, the fast path.\n" if dt is not None else
           "N = 64, each point at its own default step (`default_time_step`: 1.5e-05 s at the paper's constants), the fast path.\n"))
    ds, os_ = load(results, "study-dish-sobol"), load(results, "study-optimum-sobol")
    dw, ow = load(results, "study-dish-sweep"), load(results, "study-optimum-sweep")
    add("## Which constants matter for the height\n")
    add("### Local elasticities\n")
    local_table(add, dl, "Dish")
    local_table(add, ol, "Best shape")
    h_small, h_middle, dish_gap = step_disagreement(dl)
    _, _, best_gap = step_disagreement(ol)
    smooth = max(dish_gap, best_gap) < 0.05
    add(f"The elasticities at h = {h_small:g} and h = {h_middle:g} differ by at most "
        f"{dish_gap:.3f} (dish) and {best_gap:.3f} (best shape). "
        + ("The apex is smooth enough in the parameters for a 1 % step at this dt: the "
           "contact, the dampers and the constraints are solved together, so an impact does not "
           "settle over a varying number of steps. (Applied one after another, as before, they "
           "made the apex move in small jumps of a few 1e-4 as contact events crossed step "
           "boundaries, and a 1 % step gave elasticities of order 0.5.)\n" if smooth else
           "At the smaller step the differences are dominated by the simulator's own noise (the "
           "apex moves in small jumps as contact events cross step boundaries): read the larger "
           "steps.\n"))
    add("![dish, local](sensitivity/study-dish-local.png)\n")
    add("### Sobol indices over plausible ranges\n")
    add("k_bend 0.13-0.155 N m/rad, b_bend 1e-5-8e-5 N m s/rad (log), k_ground 3e5-3e6 N/m (log), "
        "b_ground 1e2-1e4 N s/m (log), mu_static 0.45-0.8, mu_kinetic 0.1-0.45, and for the dish "
        "its dent width 0.05-0.06; Saltelli design of 256 base samples, Jansen totals, bootstrap "
        "intervals.\n")
    sobol_table(add, ds, "Dish")
    sobol_table(add, os_, "Best shape")
    add("![dish, Sobol](sensitivity/study-dish-sobol.png)\n")
    add("![best shape, Sobol](sensitivity/study-optimum-sobol.png)\n")
    def sweep(study, name):
        for sw in study["sweeps"]:
            if sw["parameter"] == name:
                return ([x for x in sw["apex_height_m"] if x is not None],
                        [x for x in sw["peak_ground_force_N"] if x is not None])
        return [], []

    def spread(values):
        return (max(values) - min(values)) / min(values) * 100

    add("## Does the largest ground force govern the height?\n")
    add("The paper remarks that it does not. One at a time:\n")
    sweep_lines(add, dw, "Dish")
    sweep_lines(add, ow, "Best shape")
    kh, kf = sweep(dw, "k_ground")
    th, tf = sweep(dw, "dt_s")
    oh, of = sweep(ow, "dt_s")
    add(f"- Across 100 times in ground stiffness the dish's apex stays within {spread(kh):.2f} % "
        f"and its peak force within {spread(kf):.1f} %: the ground's stiffness hardly matters to "
        "either.")
    add(f"- The time step alone moves the dish's peak force by a factor of "
        f"{max(tf) / min(tf):.1f} ({min(tf):.0f} to {max(tf):.0f} N) while its apex moves by "
        f"{spread(th):.1f} %: the peak is a one-step, impulsive value that does not converge in "
        "dt, so it cannot be what sets the height.")
    add(f"- Across shapes the relation fails outright: the best shape's peak force is "
        f"{min(of):.0f}-{max(of):.0f} N against the dish's {min(tf):.0f}-{max(tf):.0f} N, and it "
        "jumps 1.7 times as high. It pushes gently for 11 ms instead of striking.")
    def correlation_words(r):
        return "a correlation" if abs(r) >= 0.3 else "hardly a correlation"
    dr, orr = ds["peak_force_height_correlation"], os_["peak_force_height_correlation"]
    add(f"- Within one shape, across the Sobol runs, there is {correlation_words(dr)} for the "
        f"dish ({dr:+.2f}) and {correlation_words(orr)} for the best shape ({orr:+.2f}); the "
        "bending damper, which dominates the height of both, moves both force and height. So the "
        "paper's remark holds: the largest ground reaction force does not govern the height.\n")
    add("![dish, sweeps](sensitivity/study-dish-sweep.png)\n")
    add("![best shape, sweeps](sensitivity/study-optimum-sweep.png)\n")
    ph, _ = sweep(ow, "particles")
    add("## How much is numerics\n")
    add(f"- The time step from 2.5e-6 to 2e-5 s moves the dish's apex by {spread(th):.1f} % and "
        f"the best shape's by {spread(oh):.2f} %; the particle count from 32 to 128 moves the "
        f"best shape's by {spread(ph):.2f} % (its Fourier profile resamples cleanly; the dish's "
        "flat run is counted in particles, so its N is not swept here).")
    add(f"- The physical constants over their plausible ranges move the apex by a standard "
        f"deviation of {ds['std_apex_height_m'] / ds['mean_apex_height_m'] * 100:.0f} % (dish) "
        f"and {os_['std_apex_height_m'] / os_['mean_apex_height_m'] * 100:.0f} % (best shape), "
        "almost all of it the bending damper (and, for the dish, its dent width); the ground's "
        "constants and friction contribute nothing measurable.")
    add("- So at the default step the numerics are an order of magnitude below the physics for "
        "these questions" + (", and the local elasticities hold down to a 1 % step (above).\n"
                             if smooth else ", but not for every derivative: local elasticities "
                             "at a 1 % step are numerical noise (above).\n"))
    with open(os.path.join(results, "sensitivity.md"), "w") as f:
        f.write("\n".join(md))


if __name__ == "__main__":
    main(sys.argv[1])
