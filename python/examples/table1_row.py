"""Example: one line of the paper's Table I (the dish at its three levels) from Python, and a
plot of the dish's jump at level 3 with matplotlib.

Run from the repository root after tools/test (or tools/run):
    PYTHONPATH=build/python /usr/bin/python3 python/examples/table1_row.py [OUT.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import ringjump  # noqa: E402

PAPER = {1: (570, 495), 2: (920, 876), 3: (1180, 1171)}  # Table I: experiment, simulation [mm]

outcomes = ringjump.simulate_many([{"shape": "dish", "level": level} for level in (1, 2, 3)])
print("dish    level  experiment [mm]  paper sim. [mm]  ringjump [mm]")
for level, outcome in zip((1, 2, 3), outcomes):
    experiment, paper = PAPER[level]
    print(f"dish    {level:5d}  {experiment:15d}  {paper:15d}  {outcome['apex_height_m'] * 1e3:13.1f}")

jump = ringjump.simulate("dish", level=3, record=True)
series = jump["series"]
fig, (shape_ax, height_ax) = plt.subplots(1, 2, figsize=(10, 3.8))
for i in range(0, len(jump["frames_m"]), max(1, len(jump["frames_m"]) // 12)):
    frame = jump["frames_m"][i]
    shape_ax.plot(frame[:, 0] * 1e3, frame[:, 1] * 1e3, lw=1)
shape_ax.set_aspect("equal")
shape_ax.set_xlabel("x [mm]")
shape_ax.set_ylabel("y [mm]")
shape_ax.set_title("the dish in flight, every twelfth of the recording")
height_ax.plot(series["time_s"] * 1e3, series["cog_height_m"] * 1e3)
height_ax.axvline(jump["takeoff_time_s"] * 1e3, ls="--", color="0.5", label="take-off")
height_ax.set_xlabel("time [ms]")
height_ax.set_ylabel("centre of gravity [mm]")
height_ax.set_title(f"apex {jump['apex_height_m'] * 1e3:.0f} mm")
height_ax.legend()
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "dish-jump.png"
fig.savefig(out, dpi=100)
print("wrote", out)
