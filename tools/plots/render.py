"""Pictures of one ringjump recording, or a gallery of several.

Reads a folder written by `ringjump simulate --record DIR` (series.csv, frames.csv,
initial_shape.csv, outcome.json; record with --full so that the frames reach the apex) and
writes into DIR, or OUTDIR:

    strip.png     the ring from release to the apex, frames side by side at true scale
    jump.gif      an animation of the jump: the whole flight and a close-up that follows the ring
    force.png     the ground reaction force and the ground impulse during the push-off
    energies.png  where the stored energy goes, and how well the ledger closes
    shape.png     the shape at release and its curvature along the ring

The gallery mode draws one compact strip per recording, one row each, on a common height scale.

Usage:
    render.py DIR [--out OUTDIR] [--title TEXT]
    render.py --gallery OUT.png DIR1 DIR2 ... [--labels "a,b,..."] [--title TEXT]

A missing or malformed file (or one that cannot be written) is reported on stderr with exit
code 2.
Run with Debian's /usr/bin/python3 (matplotlib, numpy, Pillow).
"""
import argparse
import json
import os
import sys
import warnings
from types import SimpleNamespace

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402
from PIL import Image  # noqa: E402

SERIES_COLUMNS = (
    "time_s,cog_height_m,cog_velocity_m_per_s,normal_force_N,impulse_Ns,contacts,kinetic_J,"
    "bending_J,gravitational_J,ground_spring_J,bending_damper_J,ground_damper_J,friction_J,"
    "energy_residual,self_contact_spring_J,self_contact_damper_J"
).split(",")
FRAME_COLUMNS = ["frame", "time_s", "particle", "x_m", "y_m"]
SHAPE_COLUMNS = ["x", "y"]
OUTCOME_KEYS = ("apex_height_m", "apex_time_s", "start_height_m", "took_off", "takeoff_time_s",
                "stored_energy_J", "particles")
# A particle is drawn as on the ground below this height (the ground is a stiff spring: loaded
# particles sink a few micrometres), or when it is among the as many lowest particles as the
# step's contact count (an impact loads a particle that would sink within the step).
CONTACT_HEIGHT_M = 1e-6
MM = 1e3
DPI = 120
GROUND_COLOUR = "#d9d9d9"
RING_COLOUR = "black"
CONTACT_COLOUR = "#d62728"
TRACK_COLOUR = "#1f77b4"


class RecordingError(Exception):
    """A recording folder that lacks a file or holds a malformed one."""


# ---------------------------------------------------------------- reading


def read_csv(path, columns):
    """The numeric table of a CSV file with exactly these header columns, one row per line."""
    if not os.path.isfile(path):
        raise RecordingError(f"missing file {path}")
    with open(path, errors="replace") as f:
        header = f.readline().strip().split(",")
    if header != columns:
        raise RecordingError(f"{path}: header {','.join(header)[:60]!r} is not "
                             f"{','.join(columns)!r}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty file is reported below
            table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as e:  # also text that is not UTF-8
        reason = str(e).split(";")[0]
        raise RecordingError(f"{path}: not a table of {len(columns)} numbers a row ({reason})")
    if table.shape[0] == 0:
        raise RecordingError(f"{path}: no data rows")
    if not np.isfinite(table).all():
        raise RecordingError(f"{path}: holds a non-finite number")
    return table


def read_outcome(path):
    if not os.path.isfile(path):
        raise RecordingError(f"missing file {path}")
    try:
        with open(path) as f:
            outcome = json.load(f)
    except ValueError as e:  # not JSON, or not UTF-8
        raise RecordingError(f"{path}: not valid JSON ({e})")
    missing = [k for k in OUTCOME_KEYS if not isinstance(outcome, dict) or k not in outcome]
    if missing:
        raise RecordingError(f"{path}: lacks {', '.join(missing)}")
    numbers = [k for k in OUTCOME_KEYS if k not in ("took_off", "takeoff_time_s")]
    if not all(isinstance(outcome[k], (int, float)) for k in numbers):
        raise RecordingError(f"{path}: {', '.join(numbers)} must be numbers")
    if not isinstance(outcome["took_off"], bool) or \
            not isinstance(outcome["takeoff_time_s"], (int, float, type(None))):
        raise RecordingError(f"{path}: took_off must be true or false, takeoff_time_s a number "
                             "or null")
    return outcome


def frame_positions(table, path):
    """Particle positions as two (frames, particles) arrays in metres, and the frame times."""
    particles = int(table[:, 2].max()) + 1
    frames = table.shape[0] // max(particles, 1)
    expected = np.tile(np.arange(particles), frames)
    if particles < 3 or frames < 2 or frames * particles != table.shape[0] \
            or not np.array_equal(table[:, 2], expected) \
            or not np.array_equal(table[::particles, 0], np.arange(frames)):
        raise RecordingError(f"{path}: rows are not frames 0, 1, ... (at least two) each of "
                             "particles 0..N-1 (at least three)")
    times = table[::particles, 1]
    if np.any(np.diff(times) <= 0):
        raise RecordingError(f"{path}: frame times do not increase")
    return times, table[:, 3].reshape(frames, particles), table[:, 4].reshape(frames, particles)


def on_ground(y, contacts):
    """Which particles of each frame touch the ground (see CONTACT_HEIGHT_M)."""
    rank = np.argsort(np.argsort(y, axis=1, kind="stable"), axis=1)
    return (y < CONTACT_HEIGHT_M) | (rank < contacts[:, None])


def load_recording(directory):
    if not os.path.isdir(directory):
        raise RecordingError(f"{directory} is not a folder (ringjump simulate --record DIR)")
    series_table = read_csv(os.path.join(directory, "series.csv"), SERIES_COLUMNS)
    frames_path = os.path.join(directory, "frames.csv")
    times, x, y = frame_positions(read_csv(frames_path, FRAME_COLUMNS), frames_path)
    shape_path = os.path.join(directory, "initial_shape.csv")
    shape = read_csv(shape_path, SHAPE_COLUMNS)
    outcome = read_outcome(os.path.join(directory, "outcome.json"))
    if not (x.shape[1] == shape.shape[0] == outcome["particles"]):
        raise RecordingError(f"{directory}: frames.csv, initial_shape.csv and outcome.json "
                             "disagree on the number of particles")
    series = {c: series_table[:, i] for i, c in enumerate(SERIES_COLUMNS)}
    if not np.array_equal(series["time_s"], times):
        raise RecordingError(f"{directory}: series.csv and frames.csv are not at the same times")
    took_off = outcome["took_off"] and outcome["takeoff_time_s"] is not None
    reaches_apex = times[-1] >= outcome["apex_time_s"] - 1.5 * np.median(np.diff(times))
    if not reaches_apex:
        print(f"render.py: {directory}: the frames end at {times[-1] * MM:.1f} ms, before the apex "
              f"at {outcome['apex_time_s'] * MM:.1f} ms (record with --full to reach it)",
              file=sys.stderr)
    rec = SimpleNamespace(
        name=os.path.basename(os.path.normpath(directory)),
        series=series, times=times, x=x, y=y, shape=shape, outcome=outcome,
        touching=on_ground(y, series["contacts"]),
        takeoff=outcome["takeoff_time_s"] if took_off else None,
        reaches_apex=reaches_apex)
    rec.parts = ring_parts(outcome, x.shape[1])
    return rec


def ring_parts(outcome, n):
    """A non-uniform ring's masses, its segments' particles and its payloads' places (render.cpp
    writes them into outcome.json), or None for a uniform ring."""
    masses = outcome.get("particle_masses_kg")
    if masses is None:
        return None
    ring = outcome.get("ring", {})
    segments = []
    for seg in ring.get("segments", []):
        # Its particles, in order along it (it may run past particle 0): j / n in [from, to].
        length = (seg["to"] - seg["from"]) % 1.0
        first, last = int(np.ceil(seg["from"] * n)), int(np.floor((seg["from"] + length) * n))
        segments.append((np.arange(first, last + 1) % n, seg))
    payloads = [(int(np.floor(p["at"] * n)) % n, p["at"] * n - np.floor(p["at"] * n), p["mass_kg"])
                for p in ring.get("payloads", [])]
    return SimpleNamespace(masses=np.asarray(masses), segments=segments, payloads=payloads)


# ---------------------------------------------------------------- choosing frames


def frame_at(rec, t):
    """The last frame at or before time t."""
    return max(int(np.searchsorted(rec.times, t, side="right")) - 1, 0)


def strip_frames(rec, push_off, flight):
    """Frames evenly in time up to take-off, then evenly in flight, the last one the last frame."""
    end = rec.times[-1]
    if rec.takeoff is None:
        targets = np.linspace(0, end, push_off + flight)[:-1]
    else:
        flying = rec.takeoff + (end - rec.takeoff) * np.arange(1, flight) / flight
        targets = np.concatenate([np.linspace(0, rec.takeoff, push_off), flying])
    return sorted({frame_at(rec, t) for t in targets} | {len(rec.times) - 1})


def animation_frames(rec, push_off=60, flight=90):
    """All frames of the push-off (at most push_off of them), then flight frames evenly in time."""
    split = rec.takeoff if rec.takeoff is not None else rec.times[-1]
    ground = np.flatnonzero(rec.times <= split)
    chosen = set(ground[np.linspace(0, len(ground) - 1, min(push_off, len(ground))).astype(int)])
    if rec.takeoff is not None:
        chosen |= {frame_at(rec, t) for t in np.linspace(split, rec.times[-1], flight + 1)[1:]}
    return sorted(chosen)


# ---------------------------------------------------------------- drawing pieces


def centre(x, y, parts):
    if parts is None:
        return x.mean(), y.mean()
    return np.average(x, weights=parts.masses), np.average(y, weights=parts.masses)


def cog(rec, i):
    return centre(rec.x[i], rec.y[i], rec.parts)


PART_COLOUR = "tab:purple"


def draw_parts(ax, x, y, parts, scale=1.0):
    """A non-uniform ring's segments (thick, each run of its particles) and payloads (dots) on
    the outline x, y in mm."""
    if parts is None:
        return
    n = len(x)
    for index, _ in parts.segments:
        ax.plot(x[index], y[index], color=PART_COLOUR, lw=3.2 * scale, alpha=0.55,
                solid_capstyle="round", zorder=2)
    for j, fraction, _ in parts.payloads:
        k = (j + 1) % n
        ax.plot(x[j] + fraction * (x[k] - x[j]), y[j] + fraction * (y[k] - y[j]), "o",
                color=PART_COLOUR, ms=5.5 * scale, mec="black", mew=0.5, zorder=5)


def draw_ground(ax, left, right, depth=12):
    ax.fill_between([left, right], -depth, 0, color=GROUND_COLOUR, lw=0, zorder=0)
    ax.plot([left, right], [0, 0], color="grey", lw=1, zorder=1)


def ring_patch(x, y, lw):
    """The ring as one closed outline (a closed line would show a dot where its ends meet)."""
    return Polygon(np.column_stack([x, y]), closed=True, fill=False, edgecolor=RING_COLOUR, lw=lw,
                   zorder=3)


def draw_ring(ax, x, y, touching, parts=None):
    """A closed polygon in mm, its contact particles marked, its centre of gravity a cross (a
    non-uniform ring's segments and payloads in purple)."""
    ax.add_patch(ring_patch(x * MM, y * MM, lw=1.2))
    draw_parts(ax, x * MM, y * MM, parts, scale=0.6)
    ax.plot(x[touching] * MM, y[touching] * MM, "o", color=CONTACT_COLOUR, ms=2.5, zorder=4)
    cx, cy = centre(x, y, parts)
    ax.plot(cx * MM, cy * MM, "+", color=TRACK_COLOUR, ms=6, mew=1.2, zorder=4)


THREAD_COLOUR = "tab:green"


def draw_threads(ax, hold, dx=0.0, dy=0.0, lw=0.9, labels=False):
    """A thread-held shape's threads (tie to knot) and the knot at release, in mm, shifted by
    (dx, dy) metres; with labels, each thread's tension."""
    if not hold:
        return
    kx, ky = hold["knot_m"]
    for t in hold["threads"]:
        tx, ty = t["tie_m"]
        ax.plot([(tx + dx) * MM, (kx + dx) * MM], [(ty + dy) * MM, (ky + dy) * MM],
                color=THREAD_COLOUR, lw=lw, ls=":" if t.get("slack") else "-", zorder=2)
        if labels:
            ax.annotate(f"{t['tension_N']:.2f} N", (((tx + kx) / 2 + dx) * MM,
                        ((ty + ky) / 2 + dy) * MM), fontsize=7, color=THREAD_COLOUR,
                        ha="center", va="center",
                        bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))
    ax.plot((kx + dx) * MM, (ky + dy) * MM, "s", color=THREAD_COLOUR, ms=3.5, zorder=4)


def ring_label(rec, i, squash):
    """The apex over the last frame; in a squashed strip, every flight frame's height too."""
    height = cog(rec, i)[1] * MM
    if i == len(rec.times) - 1:
        if rec.reaches_apex:
            return f"apex\n{rec.outcome['apex_height_m'] * MM:.0f} mm"
        return f"last frame\n{height:.0f} mm"
    in_flight = rec.takeoff is not None and rec.times[i] > rec.takeoff
    return f"{height:.0f} mm" if squash < 1 and in_flight else ""


def strip_slot(recs, indices):
    """The width [mm] given to each ring of a strip: the widest ring and a gap."""
    return (max(np.ptp(rec.x[i]) for rec, ix in zip(recs, indices) for i in ix) + 0.03) * MM


def draw_strip(ax, rec, indices, slot, squash=1.0, top=None, fontsize=9):
    """Rings side by side, each centred on its centre of gravity, at true scale. With squash < 1
    the height of each ring's lowest point is scaled by squash (the ring itself is not)."""
    tops = []
    for k, i in enumerate(indices):
        lift = (squash - 1) * max(rec.y[i].min(), 0)
        draw_ring(ax, rec.x[i] - cog(rec, i)[0] + k * slot / MM, rec.y[i] + lift, rec.touching[i],
                  rec.parts)
        if i == 0:  # at release: the threads that held it, just cut
            draw_threads(ax, rec.outcome.get("hold"), k * slot / MM - cog(rec, i)[0], lift)
        tops.append((rec.y[i].max() + lift) * MM)
        ax.text(k * slot, tops[-1] + 6, ring_label(rec, i, squash), ha="center", va="bottom",
                fontsize=fontsize - (0 if i == indices[-1] else 1))
    pushing = [k for k, i in enumerate(indices)
               if rec.takeoff is not None and rec.times[i] <= rec.takeoff]
    if pushing and pushing[-1] < len(indices) - 1:
        ax.axvline((pushing[-1] + 0.5) * slot, color="grey", lw=0.8, ls="--", zorder=0)
        ax.text((pushing[-1] + 0.5) * slot, max(tops[:pushing[-1] + 1]) + 10,
                f"take-off\n{rec.takeoff * MM:.1f} ms ", ha="right", va="bottom",
                fontsize=fontsize - 1, color="dimgrey")
    right = (len(indices) - 0.5) * slot
    draw_ground(ax, -slot / 2, right)
    ax.set_xlim(-slot / 2, right)
    ax.set_ylim(-12, top if top is not None else tops[-1] + 45)
    ax.set_aspect("equal")
    ax.set_xticks([k * slot for k in range(len(indices))],
                  [f"{rec.times[i] * MM:.1f}" for i in indices], fontsize=fontsize - 1)
    ax.tick_params(axis="y", labelsize=fontsize - 1)
    ax.set_xlabel("time [ms]", fontsize=fontsize)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def mark_takeoff(ax, rec):
    if rec.takeoff is not None:
        ax.axvline(rec.takeoff * MM, color="grey", ls="--", lw=1)


def takeoff_note(rec):
    if rec.takeoff is None:
        return "no take-off"
    return f"dashed: take-off at {rec.takeoff * MM:.2f} ms"


def save(fig, path):
    fig.savefig(path, dpi=DPI, bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)


# ---------------------------------------------------------------- the outputs


def render_strip(rec, path, title):
    indices = strip_frames(rec, push_off=7, flight=3)
    slot = strip_slot([rec], [indices])
    aspect = (rec.y[indices[-1]].max() * MM + 60) / (len(indices) * slot)
    fig, ax = plt.subplots(figsize=(8, 0.6 + 7.4 * aspect), layout="constrained")
    draw_strip(ax, rec, indices, slot)
    ax.set_ylabel("height [mm]")
    ax.set_title(f"{title}: release to apex (red: particles on the ground, +: centre of gravity)",
                 fontsize=10)
    save(fig, path)


def render_force(rec, path, title):
    s = rec.series
    t = s["time_s"] * MM
    average = np.diff(s["impulse_Ns"]) / np.diff(s["time_s"])
    end = (rec.takeoff * 1.25 if rec.takeoff is not None else s["time_s"][-1]) * MM
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.6), layout="constrained")
    top.stairs(average, t, color=TRACK_COLOUR, lw=1.3,
               label="average over each recorded interval (from the impulse)")
    top.plot(t[1:], s["normal_force_N"][1:], ".", color="grey", ms=3,
             label="the last step of each interval (impulsive)")
    peak = rec.outcome.get("peak_ground_force_N")
    if isinstance(peak, (int, float)):
        top.plot([], [], " ", label=f"largest one-step force of the run: {peak:.0f} N")
    top.set_ylabel("ground reaction force [N]")
    top.legend(fontsize=8, loc="best")
    bottom.plot(t, s["impulse_Ns"] * MM, color=TRACK_COLOUR, lw=1.5)
    bottom.set_ylabel("ground impulse [mN s]")
    bottom.set_xlabel("time [ms]")
    bottom.set_xlim(0, end)
    for ax in (top, bottom):
        mark_takeoff(ax, rec)
        ax.grid(True, lw=0.3)
    if rec.takeoff is not None:
        total = np.interp(rec.takeoff * MM, t, s["impulse_Ns"]) * MM
        bottom.annotate(f"{total:.1f} mN s\nat take-off", (rec.takeoff * MM, total),
                        xytext=(8, -12), textcoords="offset points", ha="left", va="top",
                        fontsize=8)
    top.set_title(f"{title}: ground reaction, first {end:.1f} ms ({takeoff_note(rec)})",
                  fontsize=10)
    save(fig, path)


def energy_budget(rec):
    """The energy columns in mJ: bending above the circle, gravitational above the start."""
    s = rec.series
    stored = rec.outcome["stored_energy_J"]
    # stored_energy_J is the bending energy above the circle at release, so the difference is
    # whatever bending_J counts for the circle itself (nothing, in ringjump's recordings)
    bending = s["bending_J"] - (s["bending_J"][0] - stored)
    dissipated = (s["bending_damper_J"] + s["ground_damper_J"] + s["friction_J"] +
                  s["self_contact_damper_J"])
    gravitational = s["gravitational_J"] - s["gravitational_J"][0]
    parts = {
        "kinetic": s["kinetic_J"],
        "bending (above the circle)": bending,
        "gravitational (above the start)": gravitational,
        "dissipated": dissipated,
        "  in the bending damper": s["bending_damper_J"],
        "  in the ground damper": s["ground_damper_J"],
        "  by friction": s["friction_J"],
    }
    if s["self_contact_damper_J"].any():  # the strip met itself
        parts["  in self-contact"] = s["self_contact_damper_J"]
    total = (s["kinetic_J"] + bending + gravitational + s["ground_spring_J"] +
             s["self_contact_spring_J"] + dissipated)
    return {k: v * MM for k, v in parts.items()}, total * MM, stored * MM


ENERGY_STYLES = {
    "kinetic": dict(color="#1f77b4", lw=1.6),
    "bending (above the circle)": dict(color="#ff7f0e", lw=1.6),
    "gravitational (above the start)": dict(color="#2ca02c", lw=1.6),
    "dissipated": dict(color="#9467bd", lw=1.6),
    "  in the bending damper": dict(color="#9467bd", lw=0.9, ls="--"),
    "  in the ground damper": dict(color="#9467bd", lw=0.9, ls=":"),
    "  by friction": dict(color="#9467bd", lw=0.9, ls="-."),
    "  in self-contact": dict(color="#8c564b", lw=0.9, ls="--"),
}


def render_energies(rec, path, title):
    parts, total, stored = energy_budget(rec)
    t = rec.series["time_s"] * MM
    near_end = 2.5 * rec.takeoff * MM if rec.takeoff is not None else t[-1]
    fig, axes = plt.subplots(2, 2, figsize=(9.4, 6.2), layout="constrained", sharex="col",
                             gridspec_kw={"height_ratios": [3, 1.2]})
    for (energy, closure), end in zip(axes.T, (near_end, t[-1])):
        for name, values in parts.items():
            energy.plot(t, values, label=name, **ENERGY_STYLES[name])
        energy.plot(t, total, color="black", lw=1.2, label="total (with the contact springs)")
        closure.plot(t, (total - stored) * MM, color="black", lw=1,
                     label="total minus the stored energy")
        closure.plot(t, rec.series["energy_residual"] * stored * MM, color="#e377c2", lw=0.8,
                     label="energy_residual column x stored energy")
        for ax in (energy, closure):
            mark_takeoff(ax, rec)
            ax.grid(True, lw=0.3)
        closure.set_xlim(0, end)
        closure.set_xlabel("time [ms]")
    axes[0, 0].set_ylabel("energy [mJ]")
    axes[1, 0].set_ylabel("imbalance [µJ]")
    axes[0, 0].set_title(f"push-off ({takeoff_note(rec)})", fontsize=10)
    axes[0, 1].set_title("release to the end of the recording", fontsize=10)
    axes[0, 1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1))
    axes[1, 1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1))
    fig.suptitle(f"{title}: energy, {stored:.1f} mJ stored above the circle", fontsize=11)
    save(fig, path)


def curvature(shape):
    """Curvature [1/m] at each particle (turning angle over the mean adjacent edge length) and
    the arc length of each particle from particle 0 as a fraction of the circumference."""
    edges = np.roll(shape, -1, axis=0) - shape  # edge j: particle j to j + 1
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    heading = np.arctan2(edges[:, 1], edges[:, 0])
    turning = np.angle(np.exp(1j * (heading - np.roll(heading, 1))))
    kappa = turning / (0.5 * (lengths + np.roll(lengths, 1)))
    s = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    return s / lengths.sum(), kappa, lengths.sum()


def label_arc_length(ax, shape, u):
    """Write s/L = 0, 1/4, 1/2, 3/4 beside the particles there, outside the ring."""
    for quarter in range(4):
        j = int(np.argmin(np.abs(u - quarter / 4)))
        tangent = shape[(j + 1) % len(shape)] - shape[j - 1]
        away = 11 * np.array([tangent[1], -tangent[0]]) / np.hypot(*tangent)  # counterclockwise
        ax.annotate(f"{quarter / 4:g}", shape[j] * MM, xytext=away, textcoords="offset points",
                    fontsize=8, color="dimgrey", ha="center", va="center")


def render_shape(rec, path, title):
    u, kappa, circumference = curvature(rec.shape)
    x, y = rec.shape[:, 0], rec.shape[:, 1]
    fig, (left, right) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained",
                                      gridspec_kw={"width_ratios": [1.15, 1]})
    left.add_patch(ring_patch(x * MM, y * MM, lw=1.2))
    left.plot(x * MM, y * MM, ".", color=RING_COLOUR, ms=3, zorder=3)
    touching = y < CONTACT_HEIGHT_M
    left.plot(x[touching] * MM, y[touching] * MM, "o", color=CONTACT_COLOUR, ms=3, zorder=4)
    label_arc_length(left, rec.shape, u)
    draw_threads(left, rec.outcome.get("hold"), labels=True)
    draw_parts(left, x * MM, y * MM, rec.parts)
    margin = 0.12 * np.ptp(x) * MM
    draw_ground(left, x.min() * MM - margin, x.max() * MM + margin)
    left.set_xlim(x.min() * MM - margin, x.max() * MM + margin)
    left.set_ylim(-12, y.max() * MM + 12)
    left.set_aspect("equal")
    left.set_xlabel("x [mm]")
    left.set_ylabel("y [mm]")
    left.set_title("at release (grey: s/L; red: on the ground)", fontsize=10)
    right.plot(np.append(u, 1), np.append(kappa, kappa[0]), "o-", color=RING_COLOUR, ms=3, lw=1)
    right.axhline(2 * np.pi / circumference, color=TRACK_COLOUR, ls="--", lw=1,
                  label=f"circle, 1/R = {2 * np.pi / circumference:.1f} 1/m")
    right.axhline(0, color="grey", lw=0.8)
    right.set_xlim(0, 1)
    right.set_xlabel("arc length s/L, counterclockwise from particle 0")
    right.set_ylabel("curvature [1/m]")
    right.set_title("curvature", fontsize=10)
    right.grid(True, lw=0.3)
    right.legend(fontsize=8)
    fig.suptitle(f"{title}: initial shape, {rec.outcome['stored_energy_J'] * MM:.1f} mJ "
                 "above the circle", fontsize=11)
    save(fig, path)


def animation_figure(rec, title):
    """The figure of the animation and a function that draws frame i into it."""
    fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
    grid = fig.add_gridspec(1, 2, width_ratios=[1, 2.4], left=0.1, right=0.97, bottom=0.03,
                            top=0.86, wspace=0.25)
    whole, close = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    half = 0.6 * max(np.ptp(rec.x[0]), np.ptp(rec.y[0])) * MM + 25
    reach = np.abs(rec.x).max() * MM + 20
    for ax, (left, right) in ((whole, (-reach, reach)), (close, (-1e4, 1e4))):
        draw_ground(ax, left, right, depth=60)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=8)
    whole.set_xlim(-reach, reach)
    whole.set_ylim(-20, rec.y.max() * MM + 40)
    whole.set_xticks([])
    whole.set_ylabel("height [mm]", fontsize=9)
    close.set_xticks([])
    close.set_yticks([])  # it moves with the ring: a scale bar instead of ticks
    bar = 50 / (2 * half)
    close.plot([0.04, 0.04 + bar], [0.95, 0.95], color=RING_COLOUR, lw=2, transform=close.transAxes)
    close.text(0.04 + bar / 2, 0.935, "50 mm", ha="center", va="top", fontsize=8,
               transform=close.transAxes)
    close.set_title("close-up, following the centre of gravity", fontsize=9)
    apex = rec.outcome["apex_height_m"] * MM
    whole.axhline(apex, color="grey", lw=0.6, ls=":")
    whole.text(reach, apex, " apex", fontsize=8, va="center", color="dimgrey")
    track = [ax.plot([], [], color=TRACK_COLOUR, lw=1)[0] for ax in (whole, close)]
    rings = [ax.add_patch(ring_patch(rec.x[0] * MM, rec.y[0] * MM, lw))
             for ax, lw in ((whole, 0.8), (close, 1.5))]
    contacts = close.plot([], [], "o", color=CONTACT_COLOUR, ms=4, zorder=4)[0]
    centre = close.plot([], [], "+", color=TRACK_COLOUR, ms=9, mew=1.5, zorder=4)[0]
    caption = fig.text(0.5, 0.93, "", ha="center", fontsize=10, family="monospace")
    fig.suptitle(f"{title}: jump (red: on the ground)", fontsize=10, y=0.995)
    weights = None if rec.parts is None else rec.parts.masses
    cog_x = np.average(rec.x, axis=1, weights=weights) * MM
    cog_y = np.average(rec.y, axis=1, weights=weights) * MM

    def draw(i, slowed):
        x, y = rec.x[i] * MM, rec.y[i] * MM
        for ring in rings:
            ring.set_xy(np.column_stack([x, y]))
        for line in track:
            line.set_data(cog_x[:i + 1], cog_y[:i + 1])
        contacts.set_data(x[rec.touching[i]], y[rec.touching[i]])
        centre.set_data([cog_x[i]], [cog_y[i]])
        bottom = max(-15, cog_y[i] - half)
        close.set_xlim(cog_x[i] - half, cog_x[i] + half)
        close.set_ylim(bottom, bottom + 2 * half)
        caption.set_text(f"t = {rec.times[i] * MM:6.1f} ms   CoG {cog_y[i]:6.1f} mm   "
                         f"slowed x{slowed:.0f}")
        fig.canvas.draw()
        return Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("RGB")

    return fig, draw


def gif_palette():
    """A fixed palette (K x 3 bytes): every drawing colour blended towards white and the ground."""
    bases = [np.array(to_rgb(c)) for c in
             (RING_COLOUR, CONTACT_COLOUR, TRACK_COLOUR, "grey", "dimgrey", GROUND_COLOUR)]
    colours = [c + (back - c) * w for c in bases for back in (np.ones(3), bases[-1])
               for w in np.linspace(0, 1, 16)]
    return np.unique(np.round(np.array(colours) * 255).astype(np.int64), axis=0)


def to_palette(image, palette):
    """The image with each colour replaced by the nearest colour of the palette, exactly."""
    rgb = np.asarray(image).astype(np.int64)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    colours, inverse = np.unique(keys.ravel(), return_inverse=True)
    colours = np.stack([colours >> 16, (colours >> 8) & 255, colours & 255], axis=1)
    nearest = ((colours[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2).argmin(axis=1)
    indexed = Image.fromarray(nearest[inverse].reshape(keys.shape).astype(np.uint8), "P")
    indexed.putpalette(bytes(palette.astype(np.uint8).ravel()))
    return indexed


def render_gif(rec, path, title, frame_ms=40):
    fig, draw = animation_figure(rec, title)
    indices = animation_frames(rec)
    # how much slower than real time: each frame shows until the next frame's time
    steps = np.diff(rec.times[indices])
    slowed = frame_ms / 1e3 / np.append(steps, steps[-1])
    palette = gif_palette()
    frames = [to_palette(draw(i, s), palette) for i, s in zip(indices, slowed)]
    plt.close(fig)
    durations = [frame_ms] * (len(frames) - 1) + [1500]
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=durations, loop=0)


def render_gallery(recs, labels, path, title):
    indices = [strip_frames(rec, push_off=5, flight=3) for rec in recs]
    slot = strip_slot(recs, indices)
    ring = max(np.ptp(rec.y[i]) for rec, ix in zip(recs, indices) for i in ix) * MM
    lowest = max(rec.y[ix[-1]].min() for rec, ix in zip(recs, indices)) * MM
    squash = min(1.0, 1.6 * ring / max(lowest, 1e-9))
    top = squash * lowest + ring + 60
    slots = max(len(ix) for ix in indices)
    fig, axes = plt.subplots(len(recs), 1, squeeze=False, layout="constrained",
                             figsize=(8, 0.7 + len(recs) * (0.45 + 7.4 * top / (slots * slot))))
    for row, (ax, rec, ix, label) in enumerate(zip(axes[:, 0], recs, indices, labels)):
        draw_strip(ax, rec, ix, slot, squash=squash, top=top, fontsize=8)
        if row < len(recs) - 1:
            ax.set_xlabel("")
        ax.set_xlim(-slot / 2, (slots - 0.5) * slot)
        ax.set_yticks([0, 50, 100])
        ax.spines["left"].set_bounds(0, 100)
        ax.set_ylabel("ring [mm]", fontsize=8, loc="bottom")
        ax.set_title(f"{label}: apex {rec.outcome['apex_height_m'] * MM:.0f} mm", loc="left",
                     fontsize=9, fontweight="bold")
    note = (f"rings at true scale (left axis); heights above the ground drawn {1 / squash:.1f} "
            "times smaller, the same in every row" if squash < 1 else "true scale")
    fig.suptitle(f"{title}\n{note}" if title else note, fontsize=9)
    save(fig, path)


# ---------------------------------------------------------------- command line


def render_recording(directory, out, title):
    rec = load_recording(directory)
    title = title or rec.name
    os.makedirs(out, exist_ok=True)
    render_strip(rec, os.path.join(out, "strip.png"), title)
    render_force(rec, os.path.join(out, "force.png"), title)
    render_energies(rec, os.path.join(out, "energies.png"), title)
    render_shape(rec, os.path.join(out, "shape.png"), title)
    render_gif(rec, os.path.join(out, "jump.gif"), title)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dirs", nargs="+", metavar="DIR",
                        help="a folder written by ringjump simulate --record")
    parser.add_argument("--out", help="where to write the pictures (default: DIR)")
    parser.add_argument("--title", default="", help="what the pictures are titled with")
    parser.add_argument("--gallery", metavar="OUT.png", help="one strip per DIR, one row each")
    parser.add_argument("--labels", help="comma-separated row labels for the gallery")
    args = parser.parse_args(argv)
    if args.gallery is None and (len(args.dirs) != 1 or args.labels):
        parser.error("one DIR, unless --gallery (which --labels belongs to)")
    if args.gallery is not None and args.out:
        parser.error("--out belongs to one DIR; the gallery is written to OUT.png")
    labels = args.labels.split(",") if args.labels else None
    if labels is not None and len(labels) != len(args.dirs):
        parser.error(f"{len(labels)} labels for {len(args.dirs)} folders")
    try:
        if args.gallery is None:
            render_recording(args.dirs[0], args.out or args.dirs[0], args.title)
        else:
            recs = [load_recording(d) for d in args.dirs]
            render_gallery(recs, labels or [r.name for r in recs], args.gallery, args.title)
    except (RecordingError, OSError) as e:  # OSError: a file that cannot be read or written
        print(f"render.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
