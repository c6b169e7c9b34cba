"""Example: a shape of your own from a traced outline. The outline here is an ellipse traced as
a person might (200 points in millimetres, clockwise, at even angles, so unevenly spaced along
the ring), written as a CSV file; ringjump resamples it into the model's ring (counterclockwise,
metres, 64 particles evenly spaced along the outline: resample=True, units='mm', as
`ringjump simulate --shape FILE --resample --units mm`) and jumps it.

Run from the repository root after tools/test (or after the pip install, with env/bin/python):
    PYTHONPATH=build/python /usr/bin/python3 python/examples/traced_shape.py
"""
import os
import tempfile

import numpy as np

import ringjump

CIRCUMFERENCE_MM = np.pi * 100.0  # the paper's ring: 100 mm across
PARTICLES = 64


def ellipse_perimeter(a, b):
    """Ramanujan's second approximation (within 1e-9 relative for these proportions)."""
    h = ((a - b) / (a + b)) ** 2
    return np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h)))


# The trace: semi-axes in the ratio 1.35 : 1, scaled so the outline is as long as the ring.
ratio = 1.35
b = CIRCUMFERENCE_MM / ellipse_perimeter(ratio, 1.0)
angles = -np.linspace(0, 2 * np.pi, 200, endpoint=False)  # clockwise, as traced
trace_mm = np.column_stack([ratio * b * np.cos(angles), b * np.sin(angles)])

# The trace as a file (header x,y), the way a tracing tool would write it.
folder = tempfile.mkdtemp()
path = os.path.join(folder, "traced-ellipse.csv")
np.savetxt(path, trace_mm, delimiter=",", header="x,y", comments="")

outcome = ringjump.simulate(path, resample=True, units="mm", particles=PARTICLES)
r = outcome["resample"]
print(f"traced ellipse {ratio}:1, {r['points_in']} points ({r['direction']}) -> {r['particles']} particles")
print(f"perimeter {r['perimeter_m'] * 1e3:.2f} mm scaled by {r['scale']:.5f}; particles at most "
      f"{r['max_distance_m'] * 1e3:.3f} mm from the outline")
print(f"stored energy {outcome['stored_energy_J'] * 1e3:.1f} mJ; centre of gravity at "
      f"{outcome['start_height_m'] * 1e3:.1f} mm at rest, apex {outcome['apex_height_m'] * 1e3:.1f} mm")
os.remove(path)
os.rmdir(folder)
