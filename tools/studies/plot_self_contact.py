"""Self-contact before and after: two recordings of one scene (ringjump render --out DIR, with
and without --no-self-contact), drawn at the moment the strip is nearest to itself: the whole
ring, and a close-up of where it meets itself.

Usage: plot_self_contact.py BEFORE_DIR AFTER_DIR OUT.png [--title TITLE]
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MM = 1e3


def load(directory):
    table = np.loadtxt(os.path.join(directory, "frames.csv"), delimiter=",", skiprows=1, ndmin=2)
    n = int(table[:, 2].max()) + 1
    frames = table.shape[0] // n
    x = table[:, 3].reshape(frames, n)
    y = table[:, 4].reshape(frames, n)
    times = table[::n, 1]
    with open(os.path.join(directory, "outcome.json")) as f:
        outcome = json.load(f)
    return times, x, y, outcome


def nearest_pair(x, y):
    """The smallest distance of a particle to a segment not next to it (k not in p-2..p+1),
    and the particle and its closest point there."""
    n = len(x)
    p = np.arange(n)[:, None]
    k = np.arange(n)[None, :]
    ax, ay, bx, by = x[k], y[k], x[(k + 1) % n], y[(k + 1) % n]
    dx, dy = bx - ax, by - ay
    s = np.clip(((x[p] - ax) * dx + (y[p] - ay) * dy) / (dx * dx + dy * dy), 0, 1)
    qx, qy = ax + s * dx, ay + s * dy
    d = np.hypot(x[p] - qx, y[p] - qy)
    near = (k - p) % n
    d = np.where((near == 0) | (near == 1) | (near == n - 1) | (near == n - 2), np.inf, d)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    return d[i, j], (x[i], y[i]), (qx[i, j], qy[i, j])


def crossing(x, y):
    """Where two edges that are not neighbours cross (the first such point), or None."""
    n = len(x)
    for i in range(n):
        a, b = np.array([x[i], y[i]]), np.array([x[(i + 1) % n], y[(i + 1) % n]])
        for j in range(i + 3, n):
            if (j + 3) % n == i or (j + 2) % n == i or (j + 1) % n == i:
                continue
            c, d = np.array([x[j], y[j]]), np.array([x[(j + 1) % n], y[(j + 1) % n]])
            r, q = b - a, d - c
            den = r[0] * q[1] - r[1] * q[0]
            if den == 0:
                continue
            u = ((c - a)[0] * q[1] - (c - a)[1] * q[0]) / den
            v = ((c - a)[0] * r[1] - (c - a)[1] * r[0]) / den
            if 0 < u < 1 and 0 < v < 1:
                return a + u * r
    return None


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("out")
    parser.add_argument("--title", default="")
    args = parser.parse_args(argv)
    before, after = load(args.before), load(args.after)
    # The moment: where the run with self-contact comes nearest to itself.
    distances = [nearest_pair(after[1][f], after[2][f])[0] for f in range(len(after[0]))]
    moment = after[0][int(np.argmin(distances))]
    fig, axes = plt.subplots(2, 2, figsize=(9, 8.4), layout="constrained")
    for column, (label, (times, x, y, outcome)) in enumerate(
            (("without self-contact", before), ("with self-contact", after))):
        f = int(np.argmin(np.abs(times - moment)))
        d, particle, point = nearest_pair(x[f], y[f])
        clearance = outcome["min_self_clearance_m"]
        for row, ax in enumerate(axes[:, column]):
            ax.plot(np.append(x[f], x[f][0]) * MM, np.append(y[f], y[f][0]) * MM, "-",
                    color="#1f77b4", lw=1.6 if row == 0 else 1.0)
            ax.plot(x[f] * MM, y[f] * MM, ".", color="#1f77b4", ms=2 if row == 0 else 5)
            ax.axhline(0, color="0.4", lw=0.8)
            ax.set_aspect("equal")
            ax.grid(True, lw=0.3)
        centre = 0.5 * (np.array(particle) + np.array(point)) * MM
        crossed = crossing(x[f], y[f])
        zoom = axes[1, column]
        if crossed is not None:  # centre on where the strip passes through itself
            centre = crossed * MM
            zoom.plot(*centre, "o", mfc="none", color="#d62728", ms=14)
        zoom.set_xlim(centre[0] - 4, centre[0] + 4)
        zoom.set_ylim(centre[1] - 3, centre[1] + 3)
        if crossed is None:
            zoom.plot(*(np.array([particle, point]).T * MM), color="#d62728", lw=1.2)
        axes[0, column].add_patch(plt.Rectangle((centre[0] - 4, centre[1] - 3), 8, 6, fill=False,
                                                color="#d62728", lw=0.8))
        axes[0, column].set_title(
            f"{label}, t = {times[f] * MM:.2f} ms\nmin_self_clearance_m {clearance * MM:+.4f} mm, "
            f"apex {outcome['apex_height_m'] * MM:.0f} mm", fontsize=9)
        zoom.set_title("close-up: the strip passes through itself (circle)" if crossed is not None
                       else f"close-up: {d * MM:.3f} mm between the strands (thickness 0.15 mm)",
                       fontsize=9)
        zoom.set_xlabel("x [mm]")
    axes[0, 0].set_ylabel("y [mm]")
    axes[1, 0].set_ylabel("y [mm]")
    if args.title:
        fig.suptitle(args.title, fontsize=11)
    fig.savefig(args.out, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
