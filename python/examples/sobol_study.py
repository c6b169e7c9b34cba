"""Example: a small Sobol study of your own, analysed with numpy. The dish at level 1 over a
range of the bending damper and of the kinetic friction; the Saltelli design (rows A, B and A
with column i from B) is made with numpy, run with simulate_many (in parallel), and the first-
order (Saltelli 2010, with f(B) centred: a height's mean is large next to its spread, and the
uncentred estimator's noise grows with the mean squared) and total (Jansen 1999) indices
computed from the heights.

Run from the repository root after tools/test (or after the pip install, with env/bin/python):
    PYTHONPATH=build/python /usr/bin/python3 python/examples/sobol_study.py [BASE_SAMPLES]
"""
import sys

import numpy as np

import ringjump

names = ["b_bend", "mu_kinetic"]
bounds = np.array([[1e-5, 8e-5], [0.1, 0.45]])
n = int(sys.argv[1]) if len(sys.argv) > 1 else 24
k = len(names)

rng = np.random.default_rng(1)
a = bounds[:, 0] + rng.random((n, k)) * (bounds[:, 1] - bounds[:, 0])
b = bounds[:, 0] + rng.random((n, k)) * (bounds[:, 1] - bounds[:, 0])
ab = [np.where(np.arange(k) == i, b, a) for i in range(k)]  # A with column i from B
design = np.vstack([a, b, *ab])


def heights(rows):
    scenes = [{"shape": "dish", "level": 1, **dict(zip(names, row))} for row in rows]
    return np.array([o["apex_height_m"] for o in ringjump.simulate_many(scenes)])


y = heights(design)
f_a, f_b, f_ab = y[:n], y[n:2 * n], y[2 * n:].reshape(k, n)
pooled = np.concatenate([f_a, f_b])
variance = np.var(pooled, ddof=1)
s1 = np.mean((f_b - pooled.mean()) * (f_ab - f_a), axis=1) / variance
st = 0.5 * np.mean((f_a - f_ab) ** 2, axis=1) / variance
print(f"{len(design)} runs; apex {y.mean() * 1e3:.1f} +- {y.std() * 1e3:.1f} mm")
for name, first, total in zip(names, s1, st):
    print(f"{name:11s} S1 = {first:+.2f}  ST = {total:.2f}")
