#!/usr/bin/python3
"""Plot a dem_cut run (single PDC cutter cutting DEM rock, seed 3.1).

usage: /usr/bin/python3 analysis/plot_dem_cut.py RUN_DIR [--format png|pdf] [--show]

Reads the run's HDF5 file (named by RUN_DIR/summary.json "h5_file", as plot_run.py) and writes
into RUN_DIR/plots/:
  dem_cut_forces.FMT  Ft and Fn per unit length vs cutter travel, the steady window shaded and
                      the window means +- one standard error;
  dem_cut_fields.FMT  cutter-frame heat maps (seed Fig. 8, 13): normal contact force, relative
                      velocity, volumetric stress, with the cutter profile.
Prints the path of every file written. Exit codes: 0 ok, 1 a plot failed, 2 no h5 / bad usage.
"""

import sys

import numpy as np

try:
    import h5py  # noqa: F401 - checked here for the message below; runfiles opens the file
except ImportError:  # pragma: no cover
    sys.stderr.write("plot_dem_cut.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

from runfiles import columns, draw_each, scene_group, scene_module_main, text

plt = None


def note(msg):
    sys.stderr.write("plot_dem_cut.py: " + msg + "\n")


def series(g):
    return columns(g["series"])


def scalar(g, path):
    return float(g[path][()]) if path in g else float("nan")


def plot_forces(g, out):
    """Ft and Fn per unit length against travel, the steady window and its means +- SE."""
    s = series(g)
    x = s["travel_m"] * 1e3
    st = g["steady"]
    w0, w1 = scalar(st, "window_start_m") * 1e3, scalar(st, "window_end_m") * 1e3
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a, key, name in ((ax[0], "ft_N_m", "F_t"), (ax[1], "fn_N_m", "F_n")):
        a.plot(x, s[key] / 1e3, lw=0.8, color="C0", label=name)
        m, se = scalar(st, key), scalar(st, key + "_se")
        a.axvspan(w0, w1, color="0.9", zorder=0, label="steady window")
        a.hlines(m / 1e3, w0, w1, color="C3", label="mean %.4g +- %.2g kN/m" % (m / 1e3, se / 1e3))
        a.fill_between([w0, w1], (m - se) / 1e3, (m + se) / 1e3, color="C3", alpha=0.3, lw=0)
        a.set_ylabel(name + " [kN/m]")
        a.legend(loc="best", fontsize=8)
    ax[1].set_xlabel("cutter travel [mm]")
    se_v, ds_v = scalar(st, "specific_energy_Pa"), scalar(st, "drilling_strength_Pa")
    title = "dem_cut: SE %.4g MPa, DS %.4g MPa, Ft/Fn %.3g" % (se_v / 1e6, ds_v / 1e6, scalar(st, "aggressiveness"))
    settled = scalar(st, "settled")
    if settled == settled:  # the window's verdict: its halves agree within 2 standard errors
        title += "\nsteady window settled" if settled else "\nsteady window NOT settled (its halves differ)"
    ax[0].set_title(title)
    return out.save(fig, "dem_cut_forces")


def unit_of(d, scale):
    """The display unit of dataset d shown times scale (its "unit" attribute; Pa x 1e-6 -> MPa)."""
    u = text(d.attrs.get("unit", "")) or "-"
    return {("Pa", 1e-6): "MPa", ("N", 1e-3): "kN"}.get((u, scale), u)


def plot_fields(g, out):
    """Cutter-frame heat maps (seed Fig. 8, 13) with the cutter profile."""
    f = g["fields"]
    xc, yc = f["x_m"][()] * 1e3, f["y_m"][()] * 1e3
    dx = xc[1] - xc[0] if len(xc) > 1 else 1.0
    dy = yc[1] - yc[0] if len(yc) > 1 else 1.0
    ext = [xc[0] - dx / 2, xc[-1] + dx / 2, yc[0] - dy / 2, yc[-1] + dy / 2]
    px, py = f["cutter_x_m"][()] * 1e3, f["cutter_y_m"][()] * 1e3
    maps = (("normal_force_N", "mean normal force per contact", 1e-3, "viridis"),
            ("relative_velocity_m_s", "relative velocity", 1.0, "magma"),
            ("volumetric_stress_Pa", "volumetric stress (compression < 0)", 1e-6, "coolwarm"))
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for a, (k, name, scale, cmap) in zip(ax, maps):
        title = "%s [%s]" % (name, unit_of(f[k], scale))
        v = np.ma.masked_invalid(f[k][()] * scale)
        kw = {}
        if k == "volumetric_stress_Pa" and v.count():  # symmetric, a few hot cells cut (arrows)
            lim = float(np.percentile(np.abs(v.compressed()), 98)) or 1.0
            kw = {"vmin": -lim, "vmax": lim}
        im = a.imshow(v, origin="lower", extent=ext, cmap=cmap, aspect="equal", **kw)
        a.fill(px, py, facecolor="0.6", edgecolor="k", lw=0.8)
        a.set_xlim(ext[0], ext[1])
        a.set_ylim(ext[2], ext[3])
        a.set_title(title, fontsize=9)
        a.set_xlabel("x [mm] (cutting direction)")
        fig.colorbar(im, ax=a, shrink=0.8, extend="both" if k == "volumetric_stress_Pa" else "neither")
    ax[0].set_ylabel("y [mm]")
    return out.save(fig, "dem_cut_fields")


def write_figures(h5, out, run_dir=None):
    """Draw the dem_cut figures of an open file into out (a runfiles.FigureDir); returns True when
    a figure failed.
    (run_dir: where the file is; not needed here.)"""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    g = scene_group(h5, "dem_cut", note)
    if g is None:
        return False
    steps = []
    for name, fn, need in (("dem_cut_forces", plot_forces, "series"), ("dem_cut_fields", plot_fields, "fields")):
        if need not in g:
            note("no /dem_cut/%s: %s skipped" % (need, name))
        else:
            steps.append((name, lambda fn=fn: fn(g, out)))
    return draw_each(steps, note)


def main(argv=None):
    return scene_module_main(argv, "plot a dem_cut run", "dem_cut", write_figures, note)


if __name__ == "__main__":
    sys.exit(main())
