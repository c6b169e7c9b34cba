"""Example: a shape of your own from a traced outline. The outline here is an ellipse traced as
a person might (200 points in millimetres, clockwise, at even angles, so unevenly spaced along
the ring); it is turned into the model's ring (counterclockwise, metres, 64 particles evenly
spaced along the outline) with numpy and jumped.

Run from the repository root after tools/test (or after the pip install, with env/bin/python):
    PYTHONPATH=build/python /usr/bin/python3 python/examples/traced_shape.py
"""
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

# To the model's ring: metres, counterclockwise (positive signed area), resampled to particles
# evenly spaced by arc length along the closed outline.
points = trace_mm * 1e-3
x, y = points[:, 0], points[:, 1]
if 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
    points = points[::-1]
closed = np.vstack([points, points[:1]])
arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))])
wanted = np.linspace(0, arc[-1], PARTICLES, endpoint=False)
ring = np.column_stack([np.interp(wanted, arc, closed[:, 0]), np.interp(wanted, arc, closed[:, 1])])
ring[:, 1] -= ring[:, 1].min()  # on the ground

outcome = ringjump.simulate(ring)
print(f"traced ellipse {ratio}:1, {len(trace_mm)} points -> {PARTICLES} particles")
print(f"stored energy {outcome['stored_energy_J'] * 1e3:.1f} mJ; centre of gravity at "
      f"{outcome['start_height_m'] * 1e3:.1f} mm at rest, apex {outcome['apex_height_m'] * 1e3:.1f} mm")
