"""Example: fit the model to heights of your own. The measurements are given as columns (a dict
of lists, as a pandas DataFrame would hold them); calibrate() reads them exactly as it reads a
CSV data file, fits the bending damper b_bend, and reports it with its standard deviation.

Run from the repository root after tools/test (or after the pip install, with env/bin/python):
    PYTHONPATH=build/python /usr/bin/python3 python/examples/fit_my_heights.py
"""
import ringjump

# Your jumps: the shape, the paper's energy level (or a stored_energy_J column), the measured
# apex of the centre of gravity and its uncertainty.
my_jumps = {
    "shape": ["dish", "dish", "cap", "cap"],
    "level": [1, 3, 1, 3],
    "height_mm": [560, 1150, 280, 470],
    "sigma_mm": [20, 30, 15, 20],
}

fit = ringjump.calibrate(data=my_jumps, params=["b_bend"], max_iterations=10)
b_bend, sd = fit["fitted"]["b_bend"], fit["std_dev"]["b_bend"]
print(f"b_bend = {b_bend:.3g} +- {sd:.2g} N m s/rad (at N = 64, as the paper gives it: 2e-5)")
for shape, level, measured, simulated in zip(my_jumps["shape"], my_jumps["level"],
                                             my_jumps["height_mm"], fit["simulated_m"]):
    print(f"{shape:5s} level {level}: measured {measured:5.0f} mm, fitted model {simulated * 1e3:6.1f} mm")
print(f"rms relative error {fit['rms_relative_error'] * 100:.1f} %")
