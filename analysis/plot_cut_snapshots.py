#!/usr/bin/python3
"""Grain displacement maps and the animation of dem_cut runs from their ParaView snapshots.

usage: /usr/bin/python3 analysis/plot_cut_snapshots.py OUT.png RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...]
       [--clip-mm 0.3]

Each RUN_DIR is a dem_cut run with snapshots (dem.snapshot_every_steps > 0). One panel per run:
every grain at the last snapshot, coloured by its displacement since the first snapshot (the
start of the cut), clipped at --clip-mm; grains with a broken bond outlined in red; the cutter drawn. It
shows how the rock failed: chips, a slab sliding off along a wall, a block split through or
thrown off. Exit codes: 0 ok, 2 a run without snapshots / bad usage.

As a module (analysis/plot.py): write_figures(h5, out, run_dir) draws a run's cut_displacement figure
and its animation, plots/cut.mp4 (matplotlib + ffmpeg; a GIF through pillow, said on stderr, when
ffmpeg is absent): every snapshot's grains coloured by their displacement, the cutter drawn.
"""

import glob
import json
import os
import sys

import h5py
import numpy as np

MAX_FRAMES = 300  # longer runs: every k-th snapshot
FPS = 12


def note(msg):
    sys.stderr.write("plot_cut_snapshots.py: " + msg + "\n")


def snapshot_file(run_dir):
    """The run's dem_cut snapshot file (summary.json dem_cut.snapshots_h5, else the only
    *_dem_cut_snapshots.h5 / *_snapshots.h5 in RUN_DIR), or None."""
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            name = (json.load(f).get("dem_cut") or {}).get("snapshots_h5")
        if name and os.path.isfile(os.path.join(run_dir, name)):
            return os.path.join(run_dir, name)
    except (OSError, ValueError, AttributeError):
        pass
    for pattern in ("*_dem_cut_snapshots.h5", "*_snapshots.h5"):
        files = sorted(glob.glob(os.path.join(run_dir, pattern)))
        if files:
            return files[0]
    return None


class Snapshots:
    """The snapshots of one test of a snapshot file: steps in order, each with its grains (radius,
    position, broken bonds, persistent ids) and the cutter polygon when the file has it."""

    def __init__(self, f):
        self.g = f[list(f.keys())[0]]
        self.steps = sorted(k for k in self.g if k.startswith("step_"))

    def frame(self, k):
        s = self.g[self.steps[k]]
        r = s["radius"][()] if "radius" in s else self.g["radius"][()]
        p = s["position"][()][:, :2]
        broken = s["broken_bonds"][()] if "broken_bonds" in s else np.zeros(len(r))
        ids = s["particle_id"][()] if "particle_id" in s else None
        cutter = s["cutter_position"][()][:, :2] if "cutter_position" in s else None
        return {"t": float(s.attrs.get("time_s", np.nan)), "r": r, "p": p, "broken": broken, "ids": ids,
                "cutter": cutter}


def displacement(first, fr):
    """Displacement of each grain of frame fr since frame first [m]; NaN for grains that were not
    there at the start (the steady-state domain adds grains; they are matched by their ids)."""
    p0, p1 = first["p"], fr["p"]
    if fr["ids"] is None and len(p0) == len(p1):
        return np.hypot(*(p1 - p0).T)
    id0 = first["ids"] if first["ids"] is not None else np.arange(len(p0))
    id1 = fr["ids"] if fr["ids"] is not None else np.arange(len(p1))
    where = {int(k): n for n, k in enumerate(id0)}
    q0 = np.full_like(p1, np.nan)
    for n, k in enumerate(id1):
        if int(k) in where:
            q0[n] = p0[where[int(k)]]
    return np.hypot(*(p1 - q0).T)


def last_and_first(run_dir):
    """(radius, first positions matched to the last grains, last positions, broken bonds, cutter
    polygon or None) of a run's snapshots, or None without two snapshots."""
    path = snapshot_file(run_dir)
    if path is None:
        return None
    with h5py.File(path, "r") as f:
        snaps = Snapshots(f)
        if len(snaps.steps) < 2:
            return None
        first, last = snaps.frame(0), snaps.frame(len(snaps.steps) - 1)
    d = displacement(first, last)
    return last["r"], d, last["p"], last["broken"], last["cutter"]


def grains(ax, p, r, colour, cmap, clim, broken):
    """The grains as disks in data units (one collection), broken-bond grains outlined."""
    from matplotlib.collections import EllipseCollection
    ec = EllipseCollection(2e3 * r, 2e3 * r, np.zeros(len(r)), units="xy", offsets=p * 1e3,
                           offset_transform=ax.transData, cmap=cmap, clim=clim,
                           edgecolors=[(0.9, 0.1, 0.1, 1.0) if b > 0 else (0, 0, 0, 0) for b in broken], linewidths=1.0)
    ec.set_array(np.ma.masked_invalid(colour))
    ax.add_collection(ec)
    return ec


def draw_cutter(ax, cutter):
    if cutter is None:
        return None
    (h,) = ax.fill(cutter[:, 0] * 1e3, cutter[:, 1] * 1e3, facecolor="0.45", edgecolor="k", lw=0.9, zorder=4,
                   label="cutter")
    h.set_gid("cutter")
    return h


def displacement_cmap():
    import matplotlib.pyplot as plt
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("0.8")  # grains that came in during the cut (steady-state domain)
    return cmap


def plot_runs(data, clip):
    """The displacement map figure of [(label, last_and_first(...))]."""
    import matplotlib.pyplot as plt
    cmap = displacement_cmap()
    fig, axes = plt.subplots(len(data), 1, figsize=(8, 2.6 * len(data) + 0.8), squeeze=False, layout="constrained")
    pc = None
    for ax, (lab, (r, disp, p1, broken, cutter)) in zip(axes[:, 0], data):
        disp_mm = disp * 1e3
        pc = grains(ax, p1, r, np.minimum(disp_mm, clip), cmap, (0, clip), broken)
        x0, x1 = np.nanmin(p1[:, 0]) * 1e3 - 2, np.nanmax(p1[:, 0]) * 1e3 + 1
        y0, y1 = np.nanmin(p1[:, 1]) * 1e3 - 0.5, np.nanmax(p1[:, 1]) * 1e3 + 2.5
        draw_cutter(ax, cutter)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_title("%s (largest displacement %.1f mm)" % (lab, np.nanmax(disp_mm)), fontsize=9)
        ax.set_ylabel("y [mm]")
    axes[-1, 0].set_xlabel("x [mm]")
    fig.colorbar(pc, ax=axes[:, 0].tolist(), label="displacement since the start of the cut [mm]")
    return fig


def cutter_from_series(h5, t0):
    """For snapshot files without the cutter: the cutter profile (/dem_cut/fields/cutter_*_m, tip
    at the origin) placed at the series' tip at time t - t0 since the cut start; None without them."""
    if h5 is None or "dem_cut/fields/cutter_x_m" not in h5 or "dem_cut/series" not in h5:
        return None
    from runfiles import columns
    prof = np.column_stack([h5["dem_cut/fields/cutter_x_m"][()], h5["dem_cut/fields/cutter_y_m"][()]])
    s = columns(h5["dem_cut/series"])
    if "tip_x_m" not in s or "time_s" not in s:
        return None
    return lambda t: prof + [np.interp(t - t0, s["time_s"], s["tip_x_m"]), np.interp(t - t0, s["time_s"], s["tip_y_m"])]


def depth_mm(h5):
    """The requested depth of cut [mm] of a dem_cut file (the colour scale's end), or None."""
    if h5 is None or "dem_cut/setup/depth_of_cut_m" not in h5:
        return None
    return float(h5["dem_cut/setup/depth_of_cut_m"][()]) * 1e3


def animate(path, out_base, h5=None, case=None, clip_mm=None):
    """The cut as a movie: out_base + ".mp4" through ffmpeg, else out_base + ".gif" (said on stderr).
    Returns the path written, or None without two snapshots."""
    import matplotlib.animation as animation
    import matplotlib.pyplot as plt
    with h5py.File(path, "r") as f:
        snaps = Snapshots(f)
        if len(snaps.steps) < 2:
            note("%s has fewer than two snapshots: no animation" % path)
            return None
        stride = int(np.ceil(len(snaps.steps) / MAX_FRAMES))
        frames = [snaps.frame(k) for k in range(0, len(snaps.steps), stride)]
    first = frames[0]
    fallback = None if frames[-1]["cutter"] is not None else cutter_from_series(h5, first["t"])
    if frames[-1]["cutter"] is None:
        note("the snapshots carry no cutter (older run): %s" % (
            "placed from the series' tip" if fallback else "not drawn"))
    for fr in frames:
        fr["d"] = displacement(first, fr) * 1e3
        if fr["cutter"] is None and fallback is not None:
            fr["cutter"] = fallback(fr["t"])
    dmax = max(float(np.nanmax(fr["d"])) for fr in frames) if frames else 0.0
    depth = depth_mm(h5)
    clip = clip_mm or min(dmax, depth if depth else dmax) or 1.0
    pts = np.concatenate([fr["p"] for fr in frames]) * 1e3
    x0, x1 = float(np.nanmin(pts[:, 0])) - 1.0, float(np.nanmax(pts[:, 0])) + 1.0
    y0, y1 = float(np.nanmin(pts[:, 1])) - 0.5, float(np.nanmax(pts[:, 1]))
    y1 += max(0.5 * (y1 - y0), 1.0)
    tips = [fr["cutter"][0] * 1e3 for fr in frames if fr["cutter"] is not None]
    if tips:
        x0 = min(x0, min(t[0] for t in tips) - 1.0)
    fig, ax = plt.subplots(figsize=(10, 8.2 * (y1 - y0) / (x1 - x0) + 1.6))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm] (cutting direction)")
    ax.set_ylabel("y [mm]")
    cmap = displacement_cmap()
    ec = grains(ax, first["p"], first["r"], np.minimum(first["d"], clip), cmap, (0, clip), first["broken"])
    fig.colorbar(ec, ax=ax, shrink=0.9, label="displacement since the cut start [mm]\n(red rim: a broken bond)")
    state = {"ec": ec, "cutter": draw_cutter(ax, first["cutter"])}
    title = ax.set_title("")
    if case:
        fig.suptitle(case, fontsize=10)
    fig.tight_layout()

    def draw(k):
        fr = frames[k]
        state["ec"].remove()
        state["ec"] = grains(ax, fr["p"], fr["r"], np.minimum(fr["d"], clip), cmap, (0, clip), fr["broken"])
        if state["cutter"] is not None:
            state["cutter"].remove()
        state["cutter"] = draw_cutter(ax, fr["cutter"])
        travel = (fr["cutter"][0, 0] - frames[0]["cutter"][0, 0]) * 1e3 if fr["cutter"] is not None else np.nan
        title.set_text("t = %.3f ms since the cut start, cutter travel %.2f mm" % ((fr["t"] - first["t"]) * 1e3, travel))
        return [state["ec"], title]

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    os.makedirs(os.path.dirname(os.path.abspath(out_base)), exist_ok=True)
    if animation.writers.is_available("ffmpeg"):
        out = out_base + ".mp4"
        writer = animation.FFMpegWriter(fps=FPS, bitrate=2400)
    else:
        out = out_base + ".gif"
        note("ffmpeg not found: the animation is a GIF (%s); install ffmpeg for an MP4" % out)
        writer = animation.PillowWriter(fps=FPS)
    try:
        anim.save(out, writer=writer, dpi=110)
    finally:
        plt.close(fig)
    return out


def write_figures(h5, out, run_dir=None):
    """The snapshot figures of a dem_cut run into out (a runfiles.FigureDir): cut_displacement and
    the animation cut.mp4 (or cut.gif). Returns True when one failed; nothing without snapshots."""
    run_dir = run_dir or os.path.dirname(os.path.abspath(h5.filename))
    path = snapshot_file(run_dir)
    if path is None:
        note("no snapshots in %s (dem.snapshot_every_steps = 0): no animation" % run_dir)
        return False
    failed = False
    try:
        snap = last_and_first(run_dir)
        if snap is not None:
            out.save(plot_runs([(os.path.basename(os.path.normpath(run_dir)), snap)], depth_mm(h5) or 0.3),
                     "cut_displacement")
    except Exception as e:  # noqa: BLE001 - the animation is still tried
        note("cut_displacement failed: %s: %s" % (type(e).__name__, e))
        failed = True
    try:
        written = animate(path, os.path.join(out.out_dir, "cut"), h5, out.case)
        if written:
            out.paths.append(written)
    except Exception as e:  # noqa: BLE001 - reported; the other figures are written
        note("animation failed: %s: %s" % (type(e).__name__, e))
        failed = True
    return failed


def main(argv):
    args = [a for a in argv[1:]]
    clip = 0.3
    if "--clip-mm" in args:
        k = args.index("--clip-mm")
        clip = float(args[k + 1])
        del args[k:k + 2]
    if len(args) < 2:
        sys.stderr.write(__doc__)
        return 2
    out, runs = args[0], args[1:]
    data = []
    for spec in runs:
        d, _, lab = spec.partition("=")
        snap = last_and_first(d)
        if snap is None:
            sys.stderr.write("plot_cut_snapshots.py: no snapshots (two or more) in %s\n" % d)
            return 2
        data.append((lab or os.path.basename(os.path.normpath(d)), snap))
    import matplotlib
    matplotlib.use("Agg")
    fig = plot_runs(data, clip)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
