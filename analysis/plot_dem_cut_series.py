#!/usr/bin/python3
"""Plot a dem_cut_series run (the seed's figure set: Fig. 8, 9, 12-17).

usage: /usr/bin/python3 analysis/plot_dem_cut_series.py RUN_DIR [--format png|pdf] [--show]

Reads the run's HDF5 file (named by RUN_DIR/summary.json "h5_file") and writes into RUN_DIR/plots/:
  dem_cut_series_trends.FMT  Fn, Ft and the aggressiveness Ft/Fn against rpm, window means with
                             +- one standard error, one line per group (rate model / variant /
                             force level), each fitted slope and its z in the legend (seed Fig. 9,
                             12, 14-17);
  dem_cut_series_forces.FMT  Ft and Fn against travel for every cut, steady windows marked;
  dem_cut_series_fields.FMT  cutter-frame fields per cut of the first group: normal contact force,
                             relative velocity (seed Fig. 8) and volumetric stress (Fig. 13).
Prints the path of every file written. Exit codes: 0 ok, 1 a plot failed, 2 no h5 / bad usage.
"""

import argparse
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.stderr.write("plot_dem_cut_series.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib
from runfiles import columns as table
from runfiles import draw_each, find_h5, scene_group, write_and_print
from runfiles import text

plt = None


def note(msg):
    sys.stderr.write("plot_dem_cut_series.py: " + msg + "\n")


def strings(g, name):
    if name not in g:
        return []
    return [text(x) for x in g[name][()]]


def group_label(tg):
    rm = text(tg.attrs.get("rate_model", b"?"))
    var = text(tg.attrs.get("variant", b"?"))
    f = float(tg.attrs.get("target_force_N_m", 0.0))
    model = "rate-independent" if rm == "none" else "model " + rm
    lab = "%s, %s" % (model, var)
    if f > 0:
        lab += ", Fn %.3g kN/m" % (f / 1e3)
    else:
        lab += ", constant DOC"
    return lab


def plot_trends(g, out, title):
    p = table(g["means"]) if "means" in g else table(g["points"])
    if "n" in p:
        p["done"] = p["n"]
    groups = sorted(g["trends"].keys()) if "trends" in g else []
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.4))
    quantities = (("fn_N_m", "F_n [kN/m]", 1e-3), ("ft_N_m", "F_t [kN/m]", 1e-3), ("aggressiveness", "F_t / F_n [-]", 1.0))
    for gi, gname in enumerate(groups):
        tg = g["trends"][gname]
        sel = (p["group"] == gi) & (p["done"] > 0)
        if not np.any(sel):
            continue
        order = np.argsort(p["rpm"][sel])
        for a, (key, ylabel, scale) in zip(ax, quantities):
            x = p["rpm"][sel][order]
            y = p[key][sel][order] * scale
            e = p[key.replace("_N_m", "_se_N_m") if key != "aggressiveness" else "aggressiveness_se"][sel][order] * scale
            # (means table: mean over the replicates, error from their spread and the windows)
            z = float(tg[key]["z"][()]) if key in tg else float("nan")
            verdict = text(tg[key]["verdict"][()]) if key in tg else ""
            a.errorbar(x, y, yerr=e, marker="o", capsize=3, color="C%d" % gi,
                       label="%s: %s (z = %.1f)" % (group_label(tg), verdict, z))
            a.set_xlabel("rotary speed [rpm]")
            a.set_ylabel(ylabel)
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle(title)
    out.save(fig, "dem_cut_series_trends")


def plot_forces(g, out, title):
    p = table(g["points"])
    n = len(p["rpm"])
    fig, ax = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    for k in range(n):
        name = "point_%02d" % k
        if name not in g:
            continue
        s = table(g[name]["series"])
        x = s["travel_m"] * 1e3
        lab = "#%d: %.0f rpm, group %d" % (k, p["rpm"][k], int(p["group"][k]))
        if "replicate" in p and np.max(p["replicate"]) > 0:
            lab += ", rep %d" % int(p["replicate"][k])
        w0 = float(g[name]["window_start_m"][()]) * 1e3
        w1 = float(g[name]["window_end_m"][()]) * 1e3
        for a, key in ((ax[0], "ft_N_m"), (ax[1], "fn_N_m")):
            line, = a.plot(x, s[key] / 1e3, lw=0.7, label=lab)
            inw = (x >= w0) & (x <= w1)
            if np.any(inw):
                a.plot(x[inw], s[key][inw] / 1e3, lw=1.6, color=line.get_color())
    ax[0].set_ylabel("F_t [kN/m]")
    ax[1].set_ylabel("F_n [kN/m]")
    ax[1].set_xlabel("cutter travel [mm] (thick: steady window)")
    ax[0].legend(fontsize=6, ncol=2)
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    out.save(fig, "dem_cut_series_forces")


def plot_fields(g, out, title):
    p = table(g["points"])
    rep = p["replicate"] if "replicate" in p else np.zeros(len(p["rpm"]))
    ks = [k for k in range(len(p["rpm"])) if int(p["group"][k]) == 0 and rep[k] == 0 and "point_%02d/fields" % k in g]
    if not ks:
        return False
    names = (("normal_force_N", "normal contact force [kN]", 1e-3, "viridis"),
             ("relative_velocity_m_s", "relative velocity [m/s]", 1.0, "magma"),
             ("volumetric_stress_Pa", "volumetric stress [MPa]", 1e-6, "RdBu"))
    fig, ax = plt.subplots(len(ks), 3, figsize=(13, 2.9 * len(ks)), squeeze=False)
    for r, k in enumerate(ks):
        f = g["point_%02d/fields" % k]
        x = f["x_m"][()] * 1e3
        y = f["y_m"][()] * 1e3
        for c, (key, lab, scale, cmap) in enumerate(names):
            a = ax[r][c]
            v = f[key][()] * scale
            finite = v[np.isfinite(v)]
            if finite.size:
                if key == "volumetric_stress_Pa":
                    lim = np.percentile(np.abs(finite), 98) or 1.0
                    im = a.pcolormesh(x, y, v, shading="nearest", cmap=cmap, vmin=-lim, vmax=lim)
                else:
                    im = a.pcolormesh(x, y, v, shading="nearest", cmap=cmap, vmin=0,
                                      vmax=np.percentile(finite, 98) or 1.0)
                fig.colorbar(im, ax=a, label=lab)
            if "cutter_x_m" in f:
                a.plot(f["cutter_x_m"][()] * 1e3, f["cutter_y_m"][()] * 1e3, color="k", lw=1)
            a.set_xlim(x[0], x[-1])
            a.set_ylim(y[0], y[-1])
            a.set_aspect("equal")
            a.set_title("%.0f rpm: %s" % (p["rpm"][k], lab.split(" [")[0]), fontsize=9)
            a.set_xlabel("x [mm] (cutter frame)")
            a.set_ylabel("y [mm]")
    fig.suptitle(title + " (first group)")
    out.save(fig, "dem_cut_series_fields")


def write_figures(h5, out, run_dir=None):
    """Draw the dem_cut_series figures of an open file into out (a runfiles.FigureDir); returns True
    when a figure failed.
    (run_dir: where the file is; not needed here.)"""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    g = scene_group(h5, "dem_cut_series", note)
    if g is None:
        return False
    fig = text(g.attrs.get("figure", b""))
    title = "dem_cut_series" + (": " + fig if fig else "")
    return draw_each([(name, lambda fn=fn: fn(g, out, title))
                      for name, fn in (("trends", plot_trends), ("forces", plot_forces), ("fields", plot_fields))],
                     note, "%s plot")


def main(argv):
    ap = argparse.ArgumentParser(description="Plot a dem_cut_series run.")
    ap.add_argument("run_dir")
    ap.add_argument("--format", default="png", choices=["png", "pdf"])
    ap.add_argument("--show", action="store_true")
    a = ap.parse_args(argv)
    h5 = find_h5(a.run_dir)
    if not h5:
        note("no HDF5 file in %s" % a.run_dir)
        return 2
    if not a.show:
        matplotlib.use("Agg")
    with h5py.File(h5, "r") as f:
        if "dem_cut_series" not in f:
            note("%s has no /dem_cut_series group" % h5)
            return 2
        return write_and_print(write_figures, f, a.run_dir, a.format, a.show, note)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
