#!/usr/bin/python3
"""Grain displacement maps of dem_cut runs from their ParaView snapshots.

usage: /usr/bin/python3 analysis/plot_cut_snapshots.py OUT.png RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...]
       [--clip-mm 0.3]

Each RUN_DIR is a dem_cut run with snapshots (dem.snapshot_every_steps > 0). One panel per run:
every grain at the last snapshot, coloured by its displacement since the first snapshot (the
start of the cut), clipped at --clip-mm; grains with a broken bond outlined. It shows how the
rock failed: chips, a slab sliding off along a wall, a block split through or thrown off.
Exit codes: 0 ok, 2 a run without snapshots / bad usage.
"""

import glob
import os
import sys

import h5py
import numpy as np


def last_and_first(run_dir):
    files = sorted(glob.glob(os.path.join(run_dir, "*_snapshots.h5")))
    if not files:
        return None
    with h5py.File(files[0], "r") as f:
        g = f[list(f.keys())[0]]
        steps = sorted(k for k in g if k.startswith("step_"))
        if len(steps) < 2:
            return None
        s0, s1 = g[steps[0]], g[steps[-1]]
        r = s1["radius"][()] if "radius" in s1 else g["radius"][()]
        p0 = s0["position"][()]
        p1 = s1["position"][()]
        broken = s1["broken_bonds"][()] if "broken_bonds" in s1 else np.zeros(len(r))
        if "particle_id" in s1:
            # The grains came and went (steady-state domain): match them by their engine ids;
            # grains that were not there at the start have no displacement (NaN).
            id0 = s0["particle_id"][()] if "particle_id" in s0 else np.arange(len(p0))
            id1 = s1["particle_id"][()]
            where = {int(k): n for n, k in enumerate(id0)}
            q0 = np.full_like(p1, np.nan)
            for n, k in enumerate(id1):
                if int(k) in where:
                    q0[n] = p0[where[int(k)]]
            p0 = q0
    return r, p0, p1, broken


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
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("0.8")  # grains that came in during the cut (steady-state domain)
    fig, axes = plt.subplots(len(data), 1, figsize=(8, 2.6 * len(data) + 0.6), squeeze=False)
    pc = None
    for ax, (lab, (r, p0, p1, broken)) in zip(axes[:, 0], data):
        disp_mm = np.hypot(p1[:, 0] - p0[:, 0], p1[:, 1] - p0[:, 1]) * 1e3  # NaN: not there at the start
        pc = PatchCollection([Circle((x * 1e3, y * 1e3), rr * 1e3) for (x, y), rr in zip(p1[:, :2], r)],
                             array=np.ma.masked_invalid(np.minimum(disp_mm, clip)), cmap=cmap, clim=(0, clip),
                             edgecolors=[(1, 1, 1, 0.9) if b > 0 else (0, 0, 0, 0) for b in broken], linewidths=0.4)
        ax.add_collection(pc)
        ref = p1 if np.isnan(p0).any() else p0  # a moving domain: where it is at the end
        x0, x1 = np.nanmin(ref[:, 0]) * 1e3 - 2, np.nanmax(ref[:, 0]) * 1e3 + 1
        y0, y1 = np.nanmin(ref[:, 1]) * 1e3 - 0.5, np.nanmax(ref[:, 1]) * 1e3 + 2.5
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_title("%s (largest displacement %.1f mm)" % (lab, np.nanmax(disp_mm)), fontsize=9)
        ax.set_ylabel("y [mm]")
    axes[-1, 0].set_xlabel("x [mm]")
    fig.colorbar(pc, ax=axes[:, 0].tolist(), label="displacement since the start of the cut [mm]")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
