#!/usr/bin/env python3
"""Writes results/threads.md (to stdout) from what tools/studies/threads-study left in RESULTS/threads."""
import json
import os
import subprocess
import sys

out = sys.argv[1]
raw = os.path.join(out, "threads")
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load(name):
    path = os.path.join(raw, name)
    return json.load(open(path)) if os.path.exists(path) else None


commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"], capture_output=True,
                        text=True).stdout.strip()
mm = lambda m: f"{m * 1e3:.0f}"

# Which binary made each phase's files: tools/studies/threads-study stamps each phase it runs with
# `ringjump --version` (the commit, "-dirty" when built from uncommitted code).
PHASES = ("fit", "optimize", "fit-optimum", "confirm", "gallery")
stamps = {}
for phase in PHASES:
    path = os.path.join(raw, f"phase-{phase}.version")
    stamps[phase] = open(path).read().strip() if os.path.exists(path) else "not stamped"
by_stamp = {}
for phase in PHASES:
    by_stamp.setdefault(stamps[phase], []).append(phase)
made_by = "; ".join(f"{', '.join(p)}: {s}" for s, p in by_stamp.items())

# Where 3 threads make the preset: its nearest layout within 0.5 mm RMS, half a percent of the
# ring's 100 mm, the same shape by eye (the presets differ from the circle and from one another
# by ten mm and more); further off, the table says 3 threads cannot make it.
MADE_RMS_MM = 0.5

print("# Thread-held shapes\n")
print(f"Made by `tools/studies/threads-study`; the report written at commit {commit}; the phases' files by "
      f"({made_by}). A thread-held shape is the static "
      "equilibrium of the ring with K threads tied to it and crossing at one free knot, resting on "
      "the ground (sim/shapes/threads.hpp); the threads are shortened together until it stores the level's "
      "energy; release cuts them all at once. Heights are apexes of the centre of gravity at the "
      "default step (1.5e-5 s) unless said.\n")

print("## The paper's shapes made with threads (3 threads)\n")
def no_fit_reason(name):
    """Why fit-threads gave no layout, from the study's NAME.err: its starts' reasons, once each."""
    path = os.path.join(raw, name + ".err")
    if not os.path.exists(path):
        return "not run"
    reasons = []
    for line in open(path):
        line = line.strip()
        if line.startswith("start ") and ": " in line:
            reason = line.split(": ", 1)[1]
            reason = reason.split(" (surface strain")[0]  # the numbers differ start to start
            if reason not in reasons:
                reasons.append(reason)
    return "; ".join(reasons) or open(path).read().strip()


fits = {(shape, level): load(f"fit-{shape}-level{level}.json")
        for shape in ("cap", "cup", "peanut", "dish") for level in (1, 2, 3)}
done = [f for f in fits.values() if f]
if done:
    starts = max(len(f.get("starts", [])) for f in done)
    iterations = max(f.get("iterations", 0) for f in done)
    print("The 3-thread layout whose held shape is nearest the preset (least squares on the particle "
          "positions, `ringjump fit-threads`), and both shapes' heights. Levenberg-Marquardt from "
          f"up to {starts} starts each (the hand-given one that pulls the preset's dents; at levels 2 "
          "and 1 the level above's layout first; then symmetric spreads and random ones, seed 1), "
          "the best valid one kept; a trial layout that cannot be held is a rejected step, a slack "
          "thread costs its slack, a strain past 0.99 of the yield its excess. The most iterations "
          f"a best fit took: {iterations}. \"starts\": valid / tried. Where the RMS distance is "
          f"above {MADE_RMS_MM} mm the preset is not made with 3 threads: \"no\" where the fit "
          "converged there or no start gave a valid layout, \"not found\" where it stopped at its "
          "iteration cap still descending; the row gives the nearest layout found.\n")
print("| preset | level | RMS distance [mm] | made with 3 threads | preset [mm] | thread-made [mm] | ratio | starts | iterations | threads (at: tension) |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
cannot, stopped = [], []
for (shape, level), f in fits.items():
    if not f:
        why = no_fit_reason(f"fit-{shape}-level{level}")
        print(f"| {shape} | {level} | (no layout held: {why}) | no | | | | | | |")
        cannot.append(f"{shape} at level {level} (no start gave a valid layout: {why})")
        continue
    rms = f["rms_distance_m"] * 1e3
    made = rms <= MADE_RMS_MM
    capped = f.get("termination", "").startswith("Maximum number of iterations")
    verdict = "yes" if made else "not found (fit stopped at its iteration cap)" if capped else "no"
    if not made:
        (stopped if capped else cannot).append(f"{shape} at level {level} ({rms:.2f} mm)")
    held = sum(1 for s in f.get("starts", []) if s.get("ok"))
    ties = ", ".join(f"{t['at']:.3f}: {t['tension_N']:.2f} N" for t in f["hold"]["threads"])
    print(f"| {shape} | {level} | {rms:.2f} | {verdict} | {mm(f['shape_apex_m'])} | "
          f"{mm(f['threads_apex_m'])} | {f['threads_apex_m'] / f['shape_apex_m']:.2f} | "
          f"{held} / {len(f.get('starts', []))} | {f.get('iterations', '')} | {ties} |")
if cannot:
    print(f"\n3 threads cannot make (the fit converged, or no start gave a valid layout): "
          f"{'; '.join(cannot)}.")
if stopped:
    print(f"\nNot within {MADE_RMS_MM} mm when the fit stopped at its iteration cap, still descending "
          f"(a longer fit may come nearer): {'; '.join(stopped)}.")
if not cannot and not stopped:
    print(f"\n3 threads make every preset at every level to within {MADE_RMS_MM} mm RMS.")

free = json.load(open(os.path.join(out, "optimal-level3.json")))
free_apex = free.get("optimum", {}).get("outcome", {}).get("apex_height_m")
print("\n## The best thread layouts\n")
print("`ringjump optimize` on `problems/optimize-threads*-level*.json` (CMA-ES then BOBYQA, two "
      "starts, the global stage at 1e-4 s, the polish at 1.5e-5 s).\n")
print("| problem | threads | level | best [mm] | dish [mm] | over the dish | gain kept | evaluations | knot [mm] | threads: at, length [mm], tension [N] |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for problem, k, level in (("optimize-threads2-level3", 2, 3), ("optimize-threads-level3", 3, 3),
                          ("optimize-threads4-level3", 4, 3), ("optimize-threads-level1", 3, 1),
                          ("optimize-threads-level2", 3, 2)):
    r = load(problem + ".json")
    if not r:
        print(f"| {problem} | {k} | {level} | (not run: the machine's time went to level 3) | | | | | | |")
        continue
    best = r["outcome"]["apex_height_m"]
    dish = r["dish"]["apex_height_m"]
    kept = ""
    if level == 3 and free_apex:
        kept = f"{(best - dish) / (free_apex - dish) * 100:.0f} %"
    desc = knot = ""
    sim = load(problem + ".sim.json")  # the saved shape run again: its threads and knot
    h = sim.get("hold") if sim else None
    if h:
        knot = f"({h['knot_m'][0] * 1e3:.1f}, {h['knot_m'][1] * 1e3:.1f})"
        desc = "; ".join(f"{t['at']:.3f}, {t['length_m'] * 1e3:.1f}, {t['tension_N']:.2f}"
                         for t in h["threads"])
    print(f"| {problem} | {k} | {level} | {mm(best)} | {mm(dish)} | {best / dish:.2f} | {kept} | "
          f"{r['evaluations']} | {knot} | {desc} |")
if free_apex:
    print(f"\nThe free optimum (`results/optimal-level3.json`, a curvature profile): {mm(free_apex)} mm "
          "at the same step. \"Gain kept\" is (best - dish) / (free optimum - dish).\n")

print("## The layout nearest the free optimum\n")
print("`fit-threads` as above, the best layout of as many threads (the optimisation's) tried first, "
      "then the symmetric and random starts.\n")
print("| threads | RMS distance [mm] | free optimum [mm] | thread-made [mm] | starts | iterations | threads (at: tension) |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for k in (3, 4):
    f = load(f"fit-optimum-k{k}.json")
    if f:
        held = sum(1 for s in f.get("starts", []) if s.get("ok"))
        ties = ", ".join(f"{t['at']:.3f}: {t['tension_N']:.2f} N" for t in f["hold"]["threads"])
        print(f"| {k} | {f['rms_distance_m'] * 1e3:.2f} | {mm(f['shape_apex_m'])} | "
              f"{mm(f['threads_apex_m'])} | {held} / {len(f.get('starts', []))} | "
              f"{f.get('iterations', '')} | {ties} |")
    else:
        print(f"| {k} | (no layout held) | | | | | |")

best_full, dish_full = load("best-full.json"), load("dish-full.json")
if best_full and dish_full:
    print("\n## The best at level 3, confirmed\n")
    print("`ringjump simulate --shape results/threads-level3.json --full --dt 2.5e-6` beside the dish "
          "preset the same way:\n")
    print(f"- thread-held: {best_full['apex_height_m'] * 1e3:.1f} mm; dish: "
          f"{dish_full['apex_height_m'] * 1e3:.1f} mm; ratio "
          f"{best_full['apex_height_m'] / dish_full['apex_height_m']:.3f}.")
    h = best_full.get("hold")
    if h:
        print(f"- knot at ({h['knot_m'][0] * 1e3:.1f}, {h['knot_m'][1] * 1e3:.1f}) mm (x from the "
              "centre of gravity, y above the ground); threads:\n")
        print("| at (s/L from particle 0, ccw) | particle | length [mm] | tension [N] |")
        print("| --- | --- | --- | --- |")
        for t in h["threads"]:
            print(f"| {t['at']:.4f} | {t['particle']} | {t['length_m'] * 1e3:.2f} | {t['tension_N']:.3f} |")
print("\n![the best thread-held shapes](gallery-threads.png)\n")
print("![the best thread-held shape at release](threads-level3-shape.png)")
