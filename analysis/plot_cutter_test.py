#!/usr/bin/python3
"""Plot the results of a drillsim cutter_test run (single-cutter lab tests).

usage: /usr/bin/python3 analysis/plot_cutter_test.py RUN_DIR [--format png|pdf] [--show]

Reads the run's HDF5 file (named by RUN_DIR/summary.json, key h5_file) and writes into
RUN_DIR/plots/, printing the path of every file written on stdout:

  cutter_forces      smoothed Fn and Ft against revolutions, one line per test (paper Fig. 3)
  cutter_rate        DS, SE and aggressiveness against RPM with their confidence intervals and
                     the fitted rate sensitivity, linear and in ln RPM (paper Fig. 4)
  cutter_regression  block-mean forces against the area of cut with the fitted lines
  cutter_noise       noise histograms against the normal density, and the noise spectra
                     relative to their floor with the tone threshold

Exit codes: 0 plots written (or nothing to plot), 1 a plot failed on unexpected data (the
others are still written), 2 no HDF5 file, not an HDF5 file, or a bad command line.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter used
    sys.stderr.write("plot_cutter_test.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib
from runfiles import write_and_print

DPI = 150
GROUP = "/cutter_test"
plt = None  # matplotlib.pyplot, imported once the backend is chosen


def setup_matplotlib(show=False):
    global plt
    if plt is None:
        if not show:
            matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
        plt = pyplot
    return plt


def note(msg):
    sys.stderr.write("plot_cutter_test.py: " + msg + "\n")


def find_h5(run_dir):
    """summary.json's h5_file; else the only *.h5 in RUN_DIR; else RUN_DIR/drillsim.h5."""
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            name = json.load(f).get("h5_file")
        if name:
            return os.path.join(run_dir, name)
    except (OSError, ValueError):
        pass
    if os.path.isdir(run_dir):
        h5s = sorted(x for x in os.listdir(run_dir) if x.endswith(".h5"))
        if len(h5s) == 1:
            return os.path.join(run_dir, h5s[0])
    return os.path.join(run_dir, "drillsim.h5")


def to_str(v):
    if isinstance(v, np.ndarray):
        return to_str(v.reshape(-1)[0]) if v.size else ""
    if isinstance(v, (bytes, bytearray, np.bytes_)):
        return bytes(v).rstrip(b"\x00").decode("utf-8", errors="replace")
    return str(v)


def attr(obj, name, default=None):
    return to_str(obj.attrs[name]) if name in obj.attrs else default


def arr(g, name):
    """Dataset g/name as a float array, or None (noted) when absent or not numeric."""
    d = g.get(name)
    if d is None or not isinstance(d, h5py.Dataset):
        note("%s/%s absent" % (g.name, name))
        return None
    try:
        return np.asarray(d[()], dtype=float)
    except (TypeError, ValueError):
        note("%s/%s is not numeric" % (g.name, name))
        return None


def scalar(g, name):
    a = arr(g, name)
    if a is None or a.size == 0:
        return None
    v = float(a.reshape(-1)[0])
    return v if math.isfinite(v) else None


class Test:
    """One /cutter_test/test_NN group."""

    def __init__(self, g):
        self.g = g
        self.label = attr(g, "label", g.name.rsplit("/", 1)[-1])
        self.rpm = scalar(g, "rpm_measured") or scalar(g, "rpm_nominal") or float("nan")


def read_tests(h5):
    g = h5.get(GROUP)
    if g is None:
        return []
    tests = [Test(g[k]) for k in sorted(g) if k.startswith("test_") and isinstance(g[k], h5py.Group)]
    return sorted(tests, key=lambda t: t.rpm)


def colours(n):
    cmap = matplotlib.colormaps["viridis"] if hasattr(matplotlib, "colormaps") else plt.get_cmap("viridis")
    return [cmap(x) for x in np.linspace(0.0, 0.85, max(n, 1))]


def new_figure(title, status, nrows=1, ncols=1, figsize=(10, 4.5)):
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False)
    if status != "complete":
        title += " (incomplete run: %s)" % status
    fig.suptitle(title)
    for ax in axes.flat:
        ax.grid(True, alpha=0.4)
    return fig, axes


def drop_revolutions(h5):
    g = h5.get(GROUP + "/options")
    v = scalar(g, "drop_revolutions") if g is not None else None
    return 1.0 if v is None else v


# ---------------------------------------------------------------------------------------
# Figures


def plot_forces(h5, tests, status):
    """Fig. 3 of the paper: smoothed forces against revolutions for each RPM."""
    fig, axes = new_figure("Smoothed cutting forces (single-cutter tests)", status, 1, 2)
    drop = drop_revolutions(h5)
    drawn = 0
    for t, c in zip(tests, colours(len(tests))):
        s = t.g.get("series")
        if s is None:
            note("%s/series absent: %s not in cutter_forces" % (t.g.name, t.label))
            continue
        rev = arr(s, "revolution")
        for ax, name in zip(axes[0], ("fn_N", "ft_N")):
            f = arr(s, name)
            if rev is None or f is None or f.shape != rev.shape:
                continue
            keep = rev >= 0
            ax.plot(rev[keep], f[keep] * 1e-3, color=c, lw=1.4, label=t.label)
            drawn += 1
    if not drawn:
        plt.close(fig)
        note("no force series: skipping cutter_forces")
        return None
    for ax, q in zip(axes[0], ("axial force $F_n$", "tangential force $F_t$")):
        ax.axvspan(0, drop, color="0.85", zorder=0, label="dropped" if ax is axes[0][0] else None)
        ax.set_xlabel("revolutions [-]")
        ax.set_ylabel(q + " [kN]")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
    axes[0][0].legend(loc="upper left", fontsize=8)
    return fig


def plot_rate(h5, tests, status):
    """Fig. 4 of the paper: DS, SE and aggressiveness against RPM with fitted rate sensitivity."""
    g = h5.get(GROUP + "/rate")
    if g is None:
        note("%s/rate absent: skipping cutter_rate" % GROUP)
        return None
    rpm = arr(g, "rpm")
    if rpm is None or rpm.size == 0:
        return None
    fig, axes = new_figure("Rate dependence over RPM", status, 1, 3, figsize=(14, 4.5))
    panels = (("drilling_strength", "drilling strength DS [MPa]", 1e-6, "MPa"),
              ("specific_energy", "specific energy SE [MPa]", 1e-6, "MPa"),
              ("aggressiveness", "aggressiveness $F_t/F_n$ [-]", 1.0, ""))
    x = np.linspace(rpm.min() * 0.9, rpm.max() * 1.1, 100) if rpm.size else None
    conf = scalar(h5.get(GROUP + "/options"), "confidence") if GROUP + "/options" in h5 else None
    for ax, (q, ylabel, k, unit) in zip(axes[0], panels):
        key = q + ("_Pa" if unit else "")
        y = arr(g, key)
        ci = arr(g, q + ("_ci_Pa" if unit else "_ci"))
        if y is None or y.shape != rpm.shape:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", color="0.4")
            continue
        err = np.nan_to_num(ci * k) if ci is not None and ci.shape == y.shape else None
        ax.errorbar(rpm, y * k, yerr=err, fmt="o", color="k", capsize=4,
                    label="tests (%s CI)" % ("%.0f %%" % (100 * conf) if conf else "CI"))
        fg = h5.get(GROUP + "/rate/fit/" + q)
        if fg is not None:
            b, a = scalar(fg, "linear_slope"), scalar(fg, "linear_intercept")
            bci = scalar(fg, "linear_slope_ci")
            if a is not None and b is not None:
                txt = "linear: %.3g %s/rpm" % (b * k, unit or "1")
                if bci is not None:
                    txt += " \u00b1 %.2g" % (bci * k)
                ax.plot(x, (a + b * x) * k, "-", color="tab:blue", label=txt)
            bl, al = scalar(fg, "log_slope"), scalar(fg, "log_intercept")
            blci = scalar(fg, "log_slope_ci")
            if al is not None and bl is not None:
                txt = "log: %.3g %sper ln rpm" % (bl * k, unit + " " if unit else "")
                if blci is not None:
                    txt += " \u00b1 %.2g" % (blci * k)
                ax.plot(x, (al + bl * np.log(x)) * k, "--", color="tab:orange", label=txt)
        ax.set_xlabel("rotational speed [rpm]")
        ax.set_ylabel(ylabel)
        ax.legend(loc="best", fontsize=7)
    return fig


def plot_regression(h5, tests, status):
    fig, axes = new_figure("Forces against the area of cut (block means, fitted lines)", status, 1, 2)
    drawn = 0
    for t, c in zip(tests, colours(len(tests))):
        b, f = t.g.get("blocks"), t.g.get("fit")
        if b is None:
            continue
        A = arr(b, "aoc_m2")
        for ax, (name, slope, icpt) in zip(axes[0], (("fn_N", "drilling_strength_Pa", "fn_intercept_N"),
                                                       ("ft_N", "specific_energy_Pa", "ft_intercept_N"))):
            F = arr(b, name)
            if A is None or F is None or A.shape != F.shape or A.size == 0:
                continue
            ax.plot(A * 1e6, F * 1e-3, "o", color=c, ms=4, label=t.label)
            k = scalar(f, slope) if f is not None else None
            if k is not None:
                F0 = (scalar(f, icpt) or 0.0) if f is not None else 0.0
                xa = np.linspace(0, A.max() * 1.05, 20)
                ax.plot(xa * 1e6, (F0 + k * xa) * 1e-3, "-", color=c, lw=1)
            drawn += 1
    if not drawn:
        plt.close(fig)
        note("no block data: skipping cutter_regression")
        return None
    for ax, q in zip(axes[0], ("$F_n$ [kN] (slope: DS)", "$F_t$ [kN] (slope: SE)")):
        ax.set_xlabel("area of cut [mm$^2$]")
        ax.set_ylabel(q)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
    axes[0][0].legend(loc="upper left", fontsize=8)
    return fig


def plot_noise(h5, tests, status):
    fig, axes = new_figure("Noise of the axial force (raw - smoothed)", status, 1, 2)
    drawn = 0
    z = np.linspace(-4.5, 4.5, 200)
    axes[0][0].plot(z, np.exp(-0.5 * z * z) / math.sqrt(2 * math.pi), "k-", lw=1.5, label="N(0, 1)")
    for t, c in zip(tests, colours(len(tests))):
        s, n = t.g.get("series"), t.g.get("noise/fn")
        if s is None or n is None:
            note("%s: series or noise/fn absent: %s not in cutter_noise" % (t.g.name, t.label))
            continue
        raw, smooth, rev = arr(s, "fn_raw_N"), arr(s, "fn_N"), arr(s, "revolution")
        p = scalar(n, "p_value")
        if raw is not None and smooth is not None and rev is not None and raw.shape == smooth.shape == rev.shape:
            e = (raw - smooth)[rev >= drop_revolutions(h5)]
            if e.size > 2 and e.std() > 0:
                lab = t.label + ("  (JB p = %.2g)" % p if p is not None else "")
                axes[0][0].hist((e - e.mean()) / e.std(), bins=40, range=(-4.5, 4.5), density=True,
                                histtype="step", color=c, label=lab)
        fr, psd, floor = arr(n, "frequency_Hz"), arr(n, "psd_N2_Hz"), arr(n, "floor_N2_Hz")
        if fr is not None and psd is not None and floor is not None and fr.shape == psd.shape == floor.shape:
            ok = np.isfinite(floor) & (floor > 0)
            if ok.any():
                ratio = 10 * np.log10(psd[ok] / floor[ok])
                axes[0][1].plot(fr[ok], ratio, color=c, lw=1, label=t.label)
                thr = scalar(n, "threshold_dB")
                if thr is not None:
                    axes[0][1].hlines(thr, fr[ok][0], fr[ok][-1], colors=[c], linestyles="dotted")
                if scalar(n, "tone"):
                    f0, d0 = scalar(n, "peak_frequency_Hz"), scalar(n, "peak_to_floor_dB")
                    if f0 is not None and d0 is not None:
                        axes[0][1].annotate("tone %.4g Hz" % f0, (f0, d0), textcoords="offset points",
                                            xytext=(5, 5), color=c, fontsize=8)
                        axes[0][1].plot([f0], [d0], "v", color=c)
        drawn += 1
    if not drawn:
        plt.close(fig)
        note("no noise data: skipping cutter_noise")
        return None
    axes[0][0].set_xlabel("standardised noise [-]")
    axes[0][0].set_ylabel("density [-]")
    axes[0][0].legend(loc="upper left", fontsize=7)
    axes[0][1].set_xlabel("frequency [Hz] (f \u2265 2 cutoff)")
    axes[0][1].set_ylabel("PSD / local floor [dB] (dotted: tone threshold)")
    axes[0][1].legend(loc="upper right", fontsize=7)
    return fig


FIGURES = (("cutter_forces", plot_forces), ("cutter_rate", plot_rate),
           ("cutter_regression", plot_regression), ("cutter_noise", plot_noise))


def build_figures(h5):
    """All figures for an open file: list of (basename, figure), and a failure flag."""
    status = attr(h5, "status", "unknown")
    if GROUP not in h5:
        note("%s absent: nothing to plot" % GROUP)
        return [], False
    tests = read_tests(h5)
    if not tests:
        note("no %s/test_NN groups" % GROUP)
    figs, failed = [], False
    for name, func in FIGURES:
        try:
            fig = func(h5, tests, status)
        except Exception as exc:  # unexpected data must not take the other figures down
            failed = True
            note("plotting %s failed: %s: %s" % (name, type(exc).__name__, exc))
            continue
        if fig is not None:
            figs.append((name, fig))
    return figs, failed


def write_figures(h5, out, run_dir=None):
    """Draw the cutter_test figures of an open file into out (a runfiles.FigureDir); returns True
    when a figure failed.
    (run_dir: where the file is; not needed here.)"""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    figs, failed = build_figures(h5)
    return out.save_all(figs, note) or failed


def main(argv=None):
    p = argparse.ArgumentParser(prog="plot_cutter_test.py",
                                description="Plot a drillsim cutter_test run into RUN_DIR/plots/.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="drillsim output directory")
    p.add_argument("--format", choices=("png", "pdf"), default="png", help="file format (png)")
    p.add_argument("--show", action="store_true", help="also open the figures in a window")
    args = p.parse_args(sys.argv[1:] if argv is None else argv)
    path = find_h5(args.run_dir)
    if not os.path.isfile(path):
        note("error: %s not found" % path)
        return 2
    try:
        is_h5 = h5py.is_hdf5(path)
    except OSError:
        is_h5 = False
    if not is_h5:
        note("error: %s is not an HDF5 file" % path)
        return 2
    setup_matplotlib(args.show)
    with h5py.File(path, "r") as h5:
        return write_and_print(write_figures, h5, args.run_dir, args.format, args.show, note, DPI)


if __name__ == "__main__":
    sys.exit(main())
