#!/usr/bin/python3
"""Plot the coupling scenes of one drillsim run.

usage: /usr/bin/python3 analysis/plot_coupling.py RUN_DIR [--format png|pdf] [--show]

Reads the run's HDF5 file (named by RUN_DIR/summary.json, else the only *.h5 in RUN_DIR) and,
for each coupling group present, writes figures into RUN_DIR/plots/ and prints their paths:

  /torque_curve    bit_torque_curve.*  TOB and dTOB/dOmega vs RPM at constant WOB (and ROP) (named
                   apart from plot_run.py's torque_curve.* of string_stability)
                   es_diagram.*     specific energy vs drilling strength, this law and the
                                    analytical Detournay-Defourny law
  /force_map       force_map.*      Ft, Fn per unit length over speed x depth of cut
  /bit_compare     bit_compare.*    side-by-side bars, stability maps and bit-speed series
  /map_resolution  map_resolution.* errors against the exact law vs map points

Drill-string groups are drawn by analysis/plot_run.py. Exit codes: 0 plots written (or
nothing to plot), 1 a plot failed on unexpected data (the others are still written), 2 no
HDF5 file in RUN_DIR or a bad command line.
"""

import argparse
import math
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter
    sys.stderr.write("plot_coupling.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib
import matplotlib.colors
from runfiles import draw_each, find_h5, write_and_print

DPI = 150
plt = None


def setup(show):
    global plt
    if plt is None:
        if not show:
            matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
        plt = pyplot


def note(msg):
    sys.stderr.write("plot_coupling.py: " + msg + "\n")


def to_str(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.ndarray) and v.size == 1:
        return to_str(v.reshape(-1)[0])
    return str(v)


def strings(ds):
    return [to_str(x) for x in ds[()]]


def suffix(f):
    status = to_str(f.attrs.get("status", "missing"))
    return "" if status == "complete" else " (incomplete run: %s)" % status



# ---------------------------------------------------------------------------------------


def plot_torque_curve(f, out):
    g = f["torque_curve"]
    rpm = g["rpm"][()]
    wob = g["wob_N"][()]
    T = np.atleast_2d(g["tob_N_m"][()])
    S = np.atleast_2d(g["slope_N_m_s_rad"][()])
    Sfd = np.atleast_2d(g["slope_fd_N_m_s_rad"][()]) if "slope_fd_N_m_s_rad" in g else None
    # One standard error from the force map's errors, where the run carried them.
    Tse = np.atleast_2d(g["tob_se_N_m"][()]) if "tob_se_N_m" in g else None
    Sse = np.atleast_2d(g["slope_se_N_m_s_rad"][()]) if "slope_se_N_m_s_rad" in g else None
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    for i, w in enumerate(wob):
        line, = a.plot(rpm, T[i] / 1e3, label="WOB %.0f kN" % (w / 1e3))
        b.plot(rpm, S[i], color=line.get_color(), label="WOB %.0f kN" % (w / 1e3))
        if Tse is not None and Tse.shape == T.shape:
            a.fill_between(rpm, (T[i] - Tse[i]) / 1e3, (T[i] + Tse[i]) / 1e3, color=line.get_color(), alpha=0.15, lw=0)
        if Sse is not None and Sse.shape == S.shape:
            b.fill_between(rpm, S[i] - Sse[i], S[i] + Sse[i], color=line.get_color(), alpha=0.15, lw=0)
        if Sfd is not None:
            b.plot(rpm, Sfd[i], "o", ms=3, mfc="none", color=line.get_color())
    if "rop" in g:
        r = g["rop"]
        for i, v in enumerate(r["rop_m_h"][()]):
            a.plot(rpm, np.atleast_2d(r["tob_N_m"][()])[i] / 1e3, "--", label="ROP %.0f m/h" % v)
            b.plot(rpm, np.atleast_2d(r["slope_N_m_s_rad"][()])[i], "--", label="ROP %.0f m/h" % v)
    if "point" in g and "rpm" in g["point"].attrs:  # the operating point with its error bars
        pt = g["point"]
        r0, w0 = float(pt.attrs["rpm"]), float(pt.attrs.get("wob_N", math.nan))
        val = lambda k: float(pt[k][()]) if k in pt else math.nan
        lab = "operating point %.0f rpm, %.0f kN" % (r0, w0 / 1e3)
        for ax, y, e, scale in ((a, val("tob_N_m"), val("tob_se_N_m"), 1e-3),
                                (b, val("slope_N_m_s"), val("slope_se_N_m_s"), 1.0)):
            if math.isfinite(y):
                h = ax.errorbar([r0], [y * scale], yerr=[e * scale] if math.isfinite(e) else None, fmt="*", ms=13,
                                color="gold", mec="k", ecolor="k", capsize=4, zorder=5, label=lab)
                h[0].set_gid("operating_point")
    # Bands far wider than the curves (a map's errors where its Fn hardly changes with depth) are
    # cut at the axes rather than squashing every curve.
    _band_ylim(a, T / 1e3, None if Tse is None else Tse / 1e3)
    _band_ylim(b, S if Sfd is None else np.concatenate([S, Sfd]), Sse)
    a.set_xlabel("bit speed [rpm]")
    a.set_ylabel("TOB [kN\u00b7m]")
    b.set_xlabel("bit speed [rpm]")
    b.set_ylabel("dTOB/d\u03a9 [N\u00b7m\u00b7s/rad]")
    b.axhline(0, color="k", lw=0.6)
    a.legend(fontsize=8)
    b.legend(fontsize=8, title="lines: implicit derivative, o: finite diff.", title_fontsize=7)
    bands = " (bands: \u00b11 standard error from the force map)" if Tse is not None or Sse is not None else ""
    fig.suptitle("Torque vs RPM: %s%s%s" % (to_str(g.attrs.get("law", "")), bands, suffix(f)))
    out.save(fig, "bit_torque_curve")


def _band_ylim(ax, curves, se):
    """y limits that show the curves and error bands of typical width (median), whatever the widest."""
    c = np.asarray(curves, dtype=float)
    c = c[np.isfinite(c)]
    if c.size == 0 or se is None:
        return
    e = np.asarray(se, dtype=float)
    e = e[np.isfinite(e)]
    lo, hi = float(c.min()), float(c.max())
    pad = max(0.08 * (hi - lo), 2.0 * float(np.median(e)) if e.size else 0.0, 1e-12)
    ax.set_ylim(lo - pad, hi + pad)


def plot_es(f, out):
    e = f["torque_curve/es"]
    rpm = e["rpm"][()]
    E = np.atleast_2d(e["E_Pa"][()])
    S = np.atleast_2d(e["S_Pa"][()])
    Er = np.atleast_2d(e["reference_E_Pa"][()])
    Sr = np.atleast_2d(e["reference_S_Pa"][()])
    fig, a = plt.subplots(figsize=(6, 4.5))
    for i, r in enumerate(rpm):
        line, = a.plot(S[i] / 1e6, E[i] / 1e6, "o-", ms=3, label="this law, %.0f rpm" % r)
        a.plot(Sr[i] / 1e6, Er[i] / 1e6, "x--", ms=4, color=line.get_color(),
               label="Detournay-Defourny, %.0f rpm" % r)
    a.set_xlim(left=0)
    a.set_ylim(bottom=0)
    a.set_xlabel("drilling strength S = WOB/(a d) [MPa]")
    a.set_ylabel("specific energy E = 2 TOB/(a^2 d) [MPa]")
    a.legend(fontsize=7)
    a.set_title("E-S diagram" + suffix(f))
    out.save(fig, "es_diagram")


def plot_force_map(f, out):
    g = f["force_map"]
    v = g["speed_m_s"][()]
    d = g["doc_m"][()] * 1e3
    slices = sorted(k for k in g.keys() if k.startswith("wear_") and isinstance(g[k], h5py.Group))
    if not slices:
        note("/force_map has no wear_* slices")
        return
    wear = g["wear_m"][()] if "wear_m" in g else np.zeros(len(slices))
    n = len(slices)
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n, 7), squeeze=False)
    for k, name in enumerate(slices):
        for row, q in enumerate(["ft_N_m", "fn_N_m"]):
            a = axes[row][k]
            M = g[name][q][()] / 1e3
            im = a.pcolormesh(d, v, M, shading="nearest")
            fig.colorbar(im, ax=a, label=("Ft" if row == 0 else "Fn") + " [kN/m]")
            a.set_xlabel("depth of cut [mm]")
            a.set_ylabel("cutting speed [m/s]")
            a.set_title("%s, wear flat %.2f mm" % ("Ft" if row == 0 else "Fn", wear[k] * 1e3))
    fig.suptitle("Force map (%s runner)%s" % (to_str(g.attrs.get("runner", "?")), suffix(f)))
    out.save(fig, "force_map")


def plot_bit_compare(f, out):
    g = f["bit_compare"]
    labels = strings(g["labels"])
    cols = strings(g["columns"])
    table = np.atleast_2d(g["table"][()])
    col = {c: i for i, c in enumerate(cols)}
    fig = plt.figure(figsize=(13, 8))
    bars = [("slope_at_point_N_m_s", "dT/dOmega at the point [N m s/rad]"),
            ("stable_fraction", "stable fraction of the window"),
            ("hfto_amplitude_rpm", "HFTO amplitude [rpm]")]
    for k, (c, title) in enumerate(bars):
        a = fig.add_subplot(3, 3, 1 + k)
        if c in col:
            a.bar(labels, table[:, col[c]], color=["C%d" % i for i in range(len(labels))])
        a.set_title(title, fontsize=9)
    rpm = g["rpm"][()]
    wob = g["wob_N"][()] / 1e3
    for i, lab in enumerate(labels[:3]):
        b = g["bits"][lab]
        a = fig.add_subplot(3, 3, 4 + i)
        G = b["max_growth_rate_1_s"][()]
        lim = np.nanmax(np.abs(G)) if np.isfinite(G).any() else 1.0
        # Growth rates span decades (a few 1/s near the boundary, 100s at the corner): symlog.
        norm = matplotlib.colors.SymLogNorm(linthresh=1.0, vmin=-lim, vmax=lim)
        im = a.pcolormesh(rpm, wob, G, cmap="RdBu_r", norm=norm, shading="nearest")
        if np.nanmin(G) < 0 < np.nanmax(G) and G.shape[0] > 1 and G.shape[1] > 1:
            a.contour(rpm, wob, G, levels=[0.0], colors="k", linewidths=1)
        fig.colorbar(im, ax=a, label="max growth [1/s]")
        a.set_title("%s: stability map" % lab, fontsize=9)
        a.set_xlabel("rpm")
        a.set_ylabel("WOB [kN]")
    a = fig.add_subplot(3, 1, 3)
    for lab in labels:
        b = g["bits"][lab]
        if "time" in b:
            a.plot(b["time/t_s"][()], b["time/bit_rpm"][()], lw=0.6, label=lab)
    a.set_xlabel("time [s]")
    a.set_ylabel("bit speed [rpm]")
    a.legend(fontsize=8)
    fig.suptitle("Bit comparison at %.0f rpm, %.0f kN%s" % (g.attrs.get("common_rpm", math.nan),
                                                          g.attrs.get("common_wob_N", math.nan) / 1e3, suffix(f)))
    fig.tight_layout()
    out.save(fig, "bit_compare")


def plot_resolution(f, out):
    g = f["map_resolution"]
    cols = strings(g["columns"])
    t = np.atleast_2d(g["table"][()])
    col = {c: i for i, c in enumerate(cols)}
    t = t[np.argsort(t[:, col["points"]], kind="stable")]
    pts = t[:, col["points"]]
    # Square maps (as many speeds as depths) as lines, the others as labelled markers.
    sq = t[:, col["speed_nodes"]] == t[:, col["doc_nodes"]]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    series = [(a, "slope_max_rel_err", "o", "torque slope, max"), (a, "slope_rms_rel_err", "s", "torque slope, RMS"),
              (a, "growth_max_rel_err", "^", "growth rate, max"), (b, "boundary_max_err_rpm", "o", "max"),
              (b, "boundary_mean_err_rpm", "s", "mean")]
    for ax, c, m, lab in series:
        if c not in col:
            continue
        line, = ax.loglog(pts[sq], t[sq, col[c]], m + "-", label=lab + " (n x n)")
        ax.loglog(pts[~sq], t[~sq, col[c]], m, mfc="none", color=line.get_color())
        if c in ("slope_max_rel_err", "boundary_max_err_rpm"):
            for k in np.nonzero(~sq)[0]:
                ax.annotate("%dx%d" % (t[k, col["speed_nodes"]], t[k, col["doc_nodes"]]), (pts[k], t[k, col[c]]),
                            fontsize=6, xytext=(3, 2), textcoords="offset points")
    a.set_xlabel("map points (DEM runs)")
    a.set_ylabel("relative error")
    a.legend(fontsize=8, title="open: speeds x depths differ", title_fontsize=7)
    b.set_xlabel("map points (DEM runs)")
    b.set_ylabel("stability-boundary shift [rpm]")
    b.legend(fontsize=8)
    fig.suptitle("Force-map resolution against the exact law" + suffix(f))
    out.save(fig, "map_resolution")


PLOTS = [("bit_torque_curve", "torque_curve/rpm", plot_torque_curve),
         ("es_diagram", "torque_curve/es", plot_es),
         ("force_map", "force_map/speed_m_s", plot_force_map),
         ("bit_compare", "bit_compare/table", plot_bit_compare),
         ("map_resolution", "map_resolution/table", plot_resolution)]


def write_figures(h5, out, run_dir=None):
    """Draw the coupling figures of an open file into out (a runfiles.FigureDir); returns True when
    a figure failed.
    (run_dir: where the file is; not needed here.)"""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    return draw_each([(name, lambda fn=fn: fn(h5, out)) for name, needs, fn in PLOTS if needs in h5], note)


def main(argv):
    p = argparse.ArgumentParser(description="Plot the coupling scenes of a drillsim run.")
    p.add_argument("run_dir")
    p.add_argument("--format", choices=["png", "pdf"], default="png")
    p.add_argument("--show", action="store_true", help="also open the figures")
    try:
        args = p.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    h5 = find_h5(args.run_dir)
    if h5 is None:
        note("no HDF5 file in %s" % args.run_dir)
        return 2
    try:
        f = h5py.File(h5, "r")
    except OSError as e:
        note("%s is not an HDF5 file: %s" % (h5, e))
        return 2
    setup(args.show)
    with f:
        return write_and_print(write_figures, f, args.run_dir, args.format, args.show, note, DPI)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
