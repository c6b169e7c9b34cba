#!/usr/bin/env python3
"""Writes results/threads.md (to stdout) from what tools/threads-study left in RESULTS/threads."""
import json
import os
import subprocess
import sys

out = sys.argv[1]
raw = os.path.join(out, "threads")
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load(name):
    path = os.path.join(raw, name)
    return json.load(open(path)) if os.path.exists(path) else None


commit = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"], capture_output=True,
                        text=True).stdout.strip()
mm = lambda m: f"{m * 1e3:.0f}"
print("# Thread-held shapes\n")
print(f"Made by `tools/threads-study` at commit {commit}. A thread-held shape is the static "
      "equilibrium of the ring with K threads tied to it and crossing at one free knot, resting on "
      "the ground (sim/threads.hpp); the threads are shortened together until it stores the level's "
      "energy; release cuts them all at once. Heights are apexes of the centre of gravity at the "
      "default step (1.5e-5 s) unless said.\n")

print("## The paper's shapes made with threads (3 threads)\n")
print("The 3-thread layout whose held shape is nearest the preset (least squares on the particle "
      "positions, `ringjump fit-threads`), and both shapes' heights. The fits are short (4 "
      "Levenberg-Marquardt iterations at level 3 from one start that pulls the preset's dents, 3 at "
      "levels 1 and 2 from the level-3 layout) and Ceres stops where a perturbed layout cannot be "
      "held, so several stop at or near their start: an RMS distance of several mm is a visibly "
      "different shape, and the heights are those of the thread-made shapes as found, not of the "
      "nearest possible ones. \"no layout held\": no start gave a layout that can be built.\n")
print("| preset | level | RMS distance [mm] | preset [mm] | thread-made [mm] | ratio | threads (at: tension) |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for shape in ("cap", "cup", "peanut", "dish"):
    for level in (1, 2, 3):
        f = load(f"fit-{shape}-level{level}.json")
        if not f:
            print(f"| {shape} | {level} | (no layout held) | | | | |")
            continue
        ties = ", ".join(f"{t['at']:.3f}: {t['tension_N']:.2f} N" for t in f["hold"]["threads"])
        print(f"| {shape} | {level} | {f['rms_distance_m'] * 1e3:.2f} | {mm(f['shape_apex_m'])} | "
              f"{mm(f['threads_apex_m'])} | {f['threads_apex_m'] / f['shape_apex_m']:.2f} | {ties} |")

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
print("From the best layout of as many threads, 3 iterations (`fit-threads`); where the table's "
      "height equals the best layout's, the fit did not move from it.\n")
print("| threads | RMS distance [mm] | free optimum [mm] | thread-made [mm] | threads (at: tension) |")
print("| --- | --- | --- | --- | --- |")
for k in (3, 4):
    f = load(f"fit-optimum-k{k}.json")
    if f:
        ties = ", ".join(f"{t['at']:.3f}: {t['tension_N']:.2f} N" for t in f["hold"]["threads"])
        print(f"| {k} | {f['rms_distance_m'] * 1e3:.2f} | {mm(f['shape_apex_m'])} | "
              f"{mm(f['threads_apex_m'])} | {ties} |")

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
