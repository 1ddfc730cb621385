#!/usr/bin/python3
"""Plot the results of one drillsim run.

usage: /usr/bin/python3 analysis/plot_run.py RUN_DIR [--format png|pdf] [--show]

Reads RUN_DIR/drillsim.h5 (written by the drillsim CLI) and, for each scene group
present (/string_modes, /string_stability, /string_time), writes figures into
RUN_DIR/plots/, printing the path of every file written on stdout.  Messages about
absent groups or datasets go to stderr and do not stop the other plots.

Exit codes: 0 all requested plots written (or nothing to plot), 1 a plot failed on
unexpected data (the others are still written), 2 RUN_DIR/drillsim.h5 missing or
not an HDF5 file, or a bad command line.
"""

import argparse
import math
import os
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter used
    sys.stderr.write("plot_run.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib
from runfiles import find_h5 as _find_h5

H5_NAME = "drillsim.h5"


def find_h5(run_dir):
    """The run's HDF5 file (see runfiles.find_h5); else RUN_DIR/drillsim.h5."""
    return _find_h5(run_dir, os.path.join(run_dir, H5_NAME))


DPI = 150
N_MODES_BAR = 30
N_MODE_SHAPES = 6
N_ZOOM_PERIODS = 5
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)

plt = None  # matplotlib.pyplot, imported by setup_matplotlib() once the backend is chosen


def setup_matplotlib(show=False):
    """Select the backend (Agg unless an interactive window is wanted) and import pyplot."""
    global plt
    if plt is None:
        if not show:
            matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
        plt = pyplot
    return plt


def note(msg):
    sys.stderr.write("plot_run.py: " + msg + "\n")


# ---------------------------------------------------------------------------------------
# Reading helpers


def to_str(value):
    """Decode an attribute value (vlen str, fixed-length bytes, 0-d/1-element array) to str."""
    if isinstance(value, np.ndarray):
        if value.size == 1:
            return to_str(value.reshape(-1)[0])
        return ", ".join(to_str(v) for v in value.reshape(-1))
    if isinstance(value, (bytes, bytearray, np.bytes_)):
        return bytes(value).rstrip(b"\x00").decode("utf-8", errors="replace").strip()
    if isinstance(value, (str, np.str_)):
        return str(value).rstrip("\x00").strip()
    return str(value)


def to_str_list(value):
    """Decode a string-list attribute (array of vlen/fixed strings, or one delimited string)."""
    if value is None:
        return None
    if isinstance(value, np.ndarray) and value.ndim > 0:
        return [to_str(v) for v in value.reshape(-1)]
    if isinstance(value, (list, tuple)):
        return [to_str(v) for v in value]
    s = to_str(value)
    for sep in (",", ";", "\t"):
        if sep in s:
            return [p.strip() for p in s.split(sep)]
    return s.split()


def attr_str(obj, name, default=None):
    try:
        if name not in obj.attrs:
            return default
        return to_str(obj.attrs[name])
    except Exception as exc:  # unreadable attribute type
        note("cannot read attribute %r of %s: %s" % (name, obj.name, exc))
        return default


def attr_float(obj, name, default=None):
    try:
        if name not in obj.attrs:
            return default
        v = np.asarray(obj.attrs[name]).reshape(-1)
        return float(v[0]) if v.size else default
    except Exception:
        return default


# Unit inferred from a dataset name's suffix when the "unit" attribute is absent or empty.
_SUFFIX_UNITS = [
    ("_N_m_s_rad", "N m s/rad"),
    ("_rad_s", "rad/s"),
    ("_N_m", "N m"),
    ("_m_s", "m/s"),
    ("_1_s", "1/s"),
    ("_Hz", "Hz"),
    ("_N", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("rpm", "rpm"),
]


def unit_from_name(name):
    base = name.rsplit("/", 1)[-1]
    for suffix, unit in _SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    return None


def dataset_unit(ds, name=None):
    """The dataset's "unit" attribute; falls back to the unit implied by its name (or None)."""
    unit = attr_str(ds, "unit", "") if ds is not None else ""
    if unit and not unit.startswith("per column"):
        return unit
    return unit_from_name(name if name is not None else ds.name)


def _norm_unit(unit):
    if unit is None:
        return None
    u = unit.strip()
    for ch in ("\u00b7", "*", "\u22c5"):
        u = u.replace(ch, " ")
    u = " ".join(u.replace("N.m", "N m").split())
    aliases = {
        "Nm": "N m",
        "rad s^-1": "rad/s", "rad s-1": "rad/s", "rad/sec": "rad/s",
        "s^-1": "1/s", "s-1": "1/s", "1/sec": "1/s",
        "r/min": "rpm", "1/min": "rpm", "rev/min": "rpm", "RPM": "rpm",
        "kNm": "kN m",
        "m/rev": "m", "mm/rev": "mm",
    }
    return aliases.get(u, u)


# (target kind) -> (display unit, {normalised source unit: factor})
_CONVERSIONS = {
    "force_kN": ("kN", {"N": 1e-3, "kN": 1.0}),
    "torque_kNm": ("kN\u00b7m", {"N m": 1e-3, "kN m": 1.0}),
    "rpm": ("rpm", {"rad/s": RAD_S_TO_RPM, "rpm": 1.0}),
    "mm": ("mm", {"m": 1e3, "mm": 1.0}),
}


def convert(values, unit, kind, what):
    """Convert values to the display unit of `kind`; unknown units are kept and reported."""
    target, factors = _CONVERSIONS[kind]
    nu = _norm_unit(unit)
    if nu is None:
        note("%s has no unit; assuming %s" % (what, target))
        return np.asarray(values, dtype=float), target
    if nu in factors:
        return np.asarray(values, dtype=float) * factors[nu], target
    note("%s has unit %r, not convertible to %s; plotting as stored" % (what, unit, target))
    return np.asarray(values, dtype=float), pretty_unit(unit)


def pretty_unit(unit):
    if unit is None:
        return None
    nu = _norm_unit(unit)
    return {"N m": "N\u00b7m", "kN m": "kN\u00b7m", "N m s/rad": "N\u00b7m\u00b7s/rad"}.get(nu, unit)


def label(quantity, unit):
    return "%s [%s]" % (quantity, unit) if unit else quantity


class Reader:
    """Reads datasets by path, reporting (not raising on) absent or malformed ones."""

    def __init__(self, h5):
        self.h5 = h5

    def group(self, path, quiet=False):
        obj = self.h5.get(path)
        if obj is None or not isinstance(obj, h5py.Group):
            if not quiet:
                note("%s absent: skipping" % path)
            return None
        return obj

    def node(self, path, quiet=False):
        obj = self.h5.get(path)
        if obj is None or not isinstance(obj, h5py.Dataset):
            if not quiet:
                note("dataset %s absent: skipping what needs it" % path)
            return None
        return obj

    def array(self, path, ndim=None, quiet=False):
        """(values as float ndarray, unit) or (None, None)."""
        ds = self.node(path, quiet)
        if ds is None:
            return None, None
        try:
            values = np.asarray(ds[()], dtype=float)
        except (TypeError, ValueError) as exc:
            note("dataset %s is not numeric (%s): skipping" % (path, exc))
            return None, None
        if ndim is not None and values.ndim != ndim:
            note("dataset %s has shape %s, expected %d-D: skipping" % (path, values.shape, ndim))
            return None, None
        return values, dataset_unit(ds, path)

    def scalar(self, path, quiet=True):
        values, unit = self.array(path, quiet=quiet)
        if values is None or values.size == 0:
            return None, unit
        v = float(values.reshape(-1)[0])
        return (v if math.isfinite(v) else None), unit


# ---------------------------------------------------------------------------------------
# Figure helpers


class Context:
    def __init__(self, status):
        self.status = status
        self.incomplete = status != "complete"

    def title(self, text):
        if self.incomplete:
            return "%s (incomplete run: %s)" % (text, self.status)
        return text


def new_figure(ctx, title, nrows=1, ncols=1, figsize=(8, 5), **kw):
    fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False, **kw)
    fig.suptitle(ctx.title(title))
    for ax in axes.flat:
        ax.grid(True, alpha=0.4)
    return fig, axes


def no_data(ax, text):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def check_shape(name, arr, shape):
    if arr.shape != tuple(shape):
        note("%s has shape %s, expected %s: skipping" % (name, arr.shape, tuple(shape)))
        return False
    return True


def fmt_num(v, unit=""):
    s = "%.4g" % v
    return s + (" " + unit if unit else "")


# ---------------------------------------------------------------------------------------
# /string_modes


def plot_string_modes(rd, ctx):
    figs = []
    g = rd.group("/string_modes")
    if g is None:
        return figs
    fig = plot_mode_frequencies(rd, ctx)
    if fig is not None:
        figs.append(("modes", fig))
    fig = plot_mode_shapes(rd, ctx)
    if fig is not None:
        figs.append(("mode_shapes", fig))
    return figs


def plot_mode_frequencies(rd, ctx):
    families = []
    for kind, name in (("torsion", "torsional"), ("axial", "axial")):
        if rd.group("/string_modes/" + kind, quiet=True) is None:
            note("/string_modes/%s absent: no %s modes in modes plot" % (kind, name))
            continue
        f, unit = rd.array("/string_modes/%s/frequency_Hz" % kind, ndim=1)
        if f is None:
            continue
        families.append((name, f[:N_MODES_BAR], unit or "Hz", f.size))
    if not families:
        note("no mode frequencies: skipping modes plot")
        return None
    fig, axes = new_figure(ctx, "Drill-string natural frequencies", 1, len(families),
                           figsize=(6 * len(families), 4.5))
    colors = {"torsional": "tab:blue", "axial": "tab:orange"}
    for ax, (name, f, unit, total) in zip(axes.flat, families):
        n = np.arange(1, f.size + 1)
        if f.size:
            markerline, stemlines, baseline = ax.stem(n, f, basefmt=" ")
            plt.setp(markerline, color=colors[name])
            plt.setp(stemlines, color=colors[name])
            if f.size <= 12:
                for i, fi in zip(n, f):
                    ax.annotate("%.3g" % fi, (i, fi), textcoords="offset points", xytext=(0, 5),
                                ha="center", fontsize=7)
        else:
            no_data(ax, "no modes")
        shown = "first %d of %d" % (f.size, total) if total > f.size else "%d modes" % total
        ax.set_title("%s modes (%s)" % (name.capitalize(), shown))
        ax.set_xlabel("mode number [-]")
        ax.set_ylabel(label("natural frequency", unit))
        ax.set_ylim(bottom=0)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    return fig


def plot_mode_shapes(rd, ctx):
    base = "/string_modes/torsion"
    if rd.group(base, quiet=True) is None:
        note("%s absent: skipping mode_shapes plot" % base)
        return None
    shapes, _ = rd.array(base + "/shapes", ndim=2)
    if shapes is None:
        return None
    freq, funit = rd.array(base + "/frequency_Hz", ndim=1, quiet=True)
    z, zunit = rd.array(base + "/z_m", ndim=1)
    nfree, m = shapes.shape
    depth_label = label("depth below surface", zunit or "m")
    if z is None or z.size != nfree:
        if z is not None:
            note("%s/z_m has %d entries but shapes has %d rows: plotting against node index"
                 % (base, z.size, nfree))
        z = np.arange(nfree, dtype=float)
        depth_label = "free node index [-] (depth order)"
    k = min(N_MODE_SHAPES, m)
    if k == 0:
        note("%s/shapes has no modes: skipping mode_shapes plot" % base)
        return None
    fig, axes = new_figure(ctx, "First %d torsional mode shapes" % k, figsize=(6.5, 7))
    ax = axes[0, 0]
    for j in range(k):
        phi = shapes[:, j].astype(float)
        peak = np.nanmax(np.abs(phi)) if phi.size else 0.0
        if not np.isfinite(peak) or peak == 0.0:
            note("torsional mode %d has a zero/invalid shape: skipped" % (j + 1))
            continue
        phi = phi / peak
        # Sign convention: positive at the deepest node (the bit) when it moves there.
        deepest = int(np.nanargmax(z))
        if phi[deepest] < -1e-12 or (abs(phi[deepest]) <= 1e-12 and phi[np.nanargmax(np.abs(phi))] < 0):
            phi = -phi
        lab = "mode %d" % (j + 1)
        if freq is not None and j < freq.size:
            lab += ": %.4g %s" % (freq[j], funit or "Hz")
        ax.plot(phi, z, lw=1.6, label=lab)
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.set_xlim(-1.1, 1.1)
    ax.invert_yaxis()  # depth increases downwards
    ax.set_xlabel("normalised twist \u03c6 / max|\u03c6| [-]")
    ax.set_ylabel(depth_label)
    ax.set_title("surface at top, bit at bottom")
    ax.legend(loc="best", fontsize=8)
    return fig


# ---------------------------------------------------------------------------------------
# /string_stability


def plot_string_stability(rd, ctx):
    figs = []
    if rd.group("/string_stability") is None:
        return figs
    for sub, name, func in (("torque_curve", "torque_curve", plot_torque_curve),
                            ("map", "stability_map", plot_stability_map),
                            ("map", "p_unstable", plot_p_unstable),
                            ("point", "stability_point", plot_stability_point)):
        if rd.group("/string_stability/" + sub, quiet=True) is None:
            note("/string_stability/%s absent: skipping %s plot" % (sub, name))
            continue
        fig = func(rd, ctx)
        if fig is not None:
            figs.append((name, fig))
    return figs


def _wob_norm(wob_kN):
    lo, hi = float(np.nanmin(wob_kN)), float(np.nanmax(wob_kN))
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    return matplotlib.colors.Normalize(vmin=lo, vmax=hi)


def plot_torque_curve(rd, ctx):
    base = "/string_stability/torque_curve"
    rpm, rpm_unit = rd.array(base + "/rpm", ndim=1)
    wob, wob_unit = rd.array(base + "/wob_N", ndim=1)
    tob, tob_unit = rd.array(base + "/tob_N_m", ndim=2)
    if rpm is None or wob is None or tob is None:
        note("skipping torque_curve plot")
        return None
    if not check_shape(base + "/tob_N_m", tob, (wob.size, rpm.size)):
        return None
    slope, slope_unit = rd.array(base + "/slope_N_m_s_rad", ndim=2)
    if slope is not None and not check_shape(base + "/slope_N_m_s_rad", slope, tob.shape):
        slope = None
    wob_kN, wob_u = convert(wob, wob_unit, "force_kN", base + "/wob_N")
    tob_d, tob_u = convert(tob, tob_unit, "torque_kNm", base + "/tob_N_m")
    order = np.argsort(rpm)
    x = rpm[order]
    fig, axes = new_figure(ctx, "Bit torque curve", 1, 2, figsize=(12, 4.8))
    cmap = plt.get_cmap("viridis")
    wnorm = _wob_norm(wob_kN)
    colors = [cmap(0.9 * wnorm(w)) for w in wob_kN]
    for i in range(wob.size):
        lab = "%.4g %s" % (wob_kN[i], wob_u)
        axes[0, 0].plot(x, tob_d[i, order], "-", marker="." if x.size < 40 else None,
                        color=colors[i], label=lab)
        if slope is not None:
            axes[0, 1].plot(x, slope[i, order], "-", color=colors[i], label=lab)
    xlab = label("rotary speed", rpm_unit or "rpm")
    ax = axes[0, 0]
    ax.set_title("Torque on bit")
    ax.set_xlabel(xlab)
    ax.set_ylabel(label("TOB", tob_u))
    ax = axes[0, 1]
    ax.set_title("Torque slope (negative: velocity weakening)")
    ax.set_xlabel(xlab)
    ax.set_ylabel(label("dTOB/d\u03a9", pretty_unit(slope_unit or "N m s/rad")))
    if slope is None:
        ax.set_xlim(axes[0, 0].get_xlim())
        no_data(ax, "slope_N_m_s_rad absent")
    else:
        ax.axhline(0.0, color="k", lw=0.8)
    if wob.size <= 12:
        axes[0, 0].legend(title="WOB", fontsize=8, title_fontsize=8, loc="best")
    else:
        sm = matplotlib.cm.ScalarMappable(
            cmap=matplotlib.colors.ListedColormap(cmap(np.linspace(0.0, 0.9, 256))), norm=wnorm)
        fig.colorbar(sm, ax=axes[0, 1], label=label("WOB", wob_u))
    return fig


def _sorted_grid(rpm, wob, *fields):
    """Sort the map axes ascending (pcolormesh/contour want monotonic coordinates)."""
    ir = np.argsort(rpm)
    iw = np.argsort(wob)
    out = [f[np.ix_(iw, ir)] if f is not None else None for f in fields]
    return rpm[ir], wob[iw], out


def _two_slope_ticks(vmin, vmax):
    """Ticks for a colorbar with TwoSlopeNorm: a few on each side of 0 (the default locator
    can leave the shorter half without any)."""
    loc = matplotlib.ticker.MaxNLocator(nbins=4)
    neg = [v for v in loc.tick_values(vmin, 0.0) if vmin <= v < 0.0]
    pos = [v for v in loc.tick_values(0.0, vmax) if 0.0 < v <= vmax]
    return neg + [0.0] + pos


def _zero_contour(ax, x, y, field, style, name):
    """Draw the zero level of field; returns a legend handle or None (no sign change)."""
    data = np.ma.masked_invalid(field)
    if data.count() == 0 or not (data.min() < 0.0 < data.max()):
        note("%s growth rate does not change sign over the map: no zero contour" % name)
        return None
    ax.contour(x, y, data, levels=[0.0], colors="k", linestyles=style, linewidths=1.6)
    return matplotlib.lines.Line2D([], [], color="k", linestyle=style, lw=1.6)


def plot_stability_map(rd, ctx):
    base = "/string_stability/map"
    rpm, rpm_unit = rd.array(base + "/rpm", ndim=1)
    wob, wob_unit = rd.array(base + "/wob_N", ndim=1)
    grow, grow_unit = rd.array(base + "/max_growth_rate_1_s", ndim=2)
    if rpm is None or wob is None or grow is None:
        note("skipping stability_map plot")
        return None
    shape = (wob.size, rpm.size)
    if not check_shape(base + "/max_growth_rate_1_s", grow, shape):
        return None
    freq, freq_unit = rd.array(base + "/frequency_Hz", ndim=2)
    if freq is not None and not check_shape(base + "/frequency_Hz", freq, shape):
        freq = None
    hohl, _ = rd.array(base + "/hohl_max_growth_1_s", ndim=2)
    if hohl is not None and not check_shape(base + "/hohl_max_growth_1_s", hohl, shape):
        hohl = None
    wob_kN, wob_u = convert(wob, wob_unit, "force_kN", base + "/wob_N")
    rpm_s, wob_s, (grow, freq, hohl) = _sorted_grid(rpm, wob_kN, grow, freq, hohl)
    grow_u = grow_unit or "1/s"
    freq_u = freq_unit or "Hz"
    xlab = label("rotary speed", rpm_unit or "rpm")
    ylab = label("WOB", wob_u)
    if freq is not None:
        unstable = np.isfinite(grow) & (grow > 0)
        freq_unstable = np.ma.masked_where(~unstable | ~np.isfinite(freq), freq)
    else:
        freq_unstable = None

    if rpm.size == 1 or wob.size == 1:
        return _stability_lines(ctx, rpm_s, wob_s, grow, hohl, freq_unstable, xlab, ylab,
                                rpm_unit or "rpm", wob_u, grow_u, freq_u)

    fig, axes = new_figure(ctx, "Stability map", 1, 2, figsize=(13, 5.2))
    for ax in axes.flat:
        ax.grid(False)  # a grid over a colour map hides it
    ax = axes[0, 0]
    finite = grow[np.isfinite(grow)]
    if finite.size == 0:
        no_data(ax, "growth rate is all NaN")
    else:
        lo, hi = float(finite.min()), float(finite.max())
        span = max(abs(lo), abs(hi), 1e-12)
        if lo < 0.0 < hi:
            vmin, vmax = lo, hi
        else:  # one-signed map: symmetric scale, so "all stable" reads as all blue
            vmin, vmax = -span, span
        norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=vmin, vmax=vmax)
        pm = ax.pcolormesh(rpm_s, wob_s, np.ma.masked_invalid(grow), shading="nearest",
                           cmap="RdBu_r", norm=norm)
        cb = fig.colorbar(pm, ax=ax)
        cb.set_ticks(_two_slope_ticks(vmin, vmax))
        cb.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
        cb.set_label(label("max growth rate (>0 unstable)", grow_u))
        handles, names = [], []
        h = _zero_contour(ax, rpm_s, wob_s, grow, "solid", "eigenvalue")
        if h is not None:
            handles.append(h)
            names.append("eigenvalues")
        if hohl is not None:
            h = _zero_contour(ax, rpm_s, wob_s, hohl, "dashed", "Hohl")
            if h is not None:
                handles.append(h)
                names.append("Hohl criterion")
        if handles:
            ax.legend(handles, names, title="growth = 0", fontsize=8, title_fontsize=8,
                      loc="best", framealpha=0.85)
    ax.set_title("Largest modal growth rate")
    ax.set_xlabel(xlab)
    ax.set_ylabel(ylab)

    ax = axes[0, 1]
    if freq_unstable is None:
        no_data(ax, "frequency_Hz absent")
    elif freq_unstable.count() == 0:
        no_data(ax, "no unstable operating point in the map")
    else:
        pm = ax.pcolormesh(rpm_s, wob_s, freq_unstable, shading="nearest", cmap="viridis")
        cb = fig.colorbar(pm, ax=ax)
        cb.set_label(label("frequency of most unstable mode", freq_u))
        data = np.ma.masked_invalid(grow)
        if data.count() and data.min() < 0.0 < data.max():
            ax.contour(rpm_s, wob_s, data, levels=[0.0], colors="k", linewidths=1.2)
    ax.set_xlim(axes[0, 0].get_xlim())
    ax.set_ylim(axes[0, 0].get_ylim())
    ax.set_title("Frequency of the most unstable mode (growth > 0 only)")
    ax.set_xlabel(xlab)
    ax.set_ylabel(ylab)
    return fig


def plot_p_unstable(rd, ctx):
    """Probability of instability given the force map's errors, with the operating point."""
    base = "/string_stability/map"
    rpm, rpm_unit = rd.array(base + "/rpm", ndim=1, quiet=True)
    wob, wob_unit = rd.array(base + "/wob_N", ndim=1, quiet=True)
    p, _ = rd.array(base + "/p_unstable", ndim=2, quiet=True)
    if rpm is None or wob is None or p is None or rpm.size < 2 or wob.size < 2:
        note("no p_unstable map (older file or a one-line map): skipping p_unstable plot")
        return None
    if not check_shape(base + "/p_unstable", p, (wob.size, rpm.size)):
        return None
    wob_kN, wob_u = convert(wob, wob_unit, "force_kN", base + "/wob_N")
    rpm_s, wob_s, (p,) = _sorted_grid(rpm, wob_kN, p)
    grp = rd.group(base, quiet=True)
    model = attr_str(grp, "error_model", "?") if grp is not None else "?"
    fig, axes = new_figure(ctx, "Probability of instability (map errors: %s)" % model, figsize=(8, 5.5))
    ax = axes[0, 0]
    ax.grid(False)
    pm = ax.pcolormesh(rpm_s, wob_s, np.ma.masked_invalid(p), shading="nearest", cmap="RdBu_r", vmin=0.0, vmax=1.0)
    cb = fig.colorbar(pm, ax=ax)
    cb.set_label("p_unstable [-]")
    data = np.ma.masked_invalid(p)
    levels = [lv for lv in (0.05, 0.5, 0.95) if data.count() and data.min() < lv < data.max()]
    if levels:
        cs = ax.contour(rpm_s, wob_s, data, levels=levels, colors="k", linewidths=1.0,
                        linestyles=["dotted", "solid", "dashed"][:len(levels)])
        ax.clabel(cs, fmt="%.2f", fontsize=8)
    pt = rd.group("/string_stability/point", quiet=True)
    if pt is not None:
        r0, w0, p0 = attr_float(pt, "rpm"), attr_float(pt, "wob_N"), attr_float(pt, "p_unstable")
        if r0 is not None and w0 is not None:
            w0_kN, _ = convert(np.array([w0]), "N", "force_kN", "/string_stability/point wob_N")
            ax.plot([r0], [w0_kN[0]], marker="*", markersize=14, color="gold", markeredgecolor="k", linestyle="none",
                    label="operating point" + ("" if p0 is None else " (p = %.2f)" % p0))
            ax.legend(loc="best", fontsize=8, framealpha=0.85)
    ax.set_title("P(unstable) given the force map's errors")
    ax.set_xlabel(label("rotary speed", rpm_unit or "rpm"))
    ax.set_ylabel(label("WOB", wob_u))
    return fig


def _stability_lines(ctx, rpm, wob_kN, grow, hohl, freq_unstable, xlab, ylab, rpm_u, wob_u,
                     grow_u, freq_u):
    """A map with a single WOB or single RPM: line plots along the axis that varies."""
    if wob_kN.size == 1:
        x, xl = rpm, xlab
        fixed = "WOB = %.4g %s" % (wob_kN[0], wob_u)
        take = lambda a: None if a is None else a[0, :]
    else:
        x, xl = wob_kN, ylab
        fixed = "rotary speed = %.4g %s" % (rpm[0], rpm_u)
        take = lambda a: None if a is None else a[:, 0]
    style = "-o" if x.size < 40 else "-"
    fig, axes = new_figure(ctx, "Stability along one axis (%s)" % fixed, 1, 2, figsize=(12, 4.8))
    ax = axes[0, 0]
    ax.plot(x, take(grow), style, color="k", ms=4, label="eigenvalues")
    if hohl is not None:
        ax.plot(x, take(hohl), "--", color="tab:red", label="Hohl criterion")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_title("Largest modal growth rate (>0 unstable)")
    ax.set_xlabel(xl)
    ax.set_ylabel(label("max growth rate", grow_u))
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    if freq_unstable is None:
        no_data(ax, "frequency_Hz absent")
    else:
        fu = take(freq_unstable)
        if np.ma.count(fu) == 0:
            no_data(ax, "no unstable point")
        ax.plot(x, fu, style, color="tab:purple", ms=4)
    ax.set_xlim(axes[0, 0].get_xlim())
    ax.set_title("Frequency of the most unstable mode (growth > 0 only)")
    ax.set_xlabel(xl)
    ax.set_ylabel(label("frequency", freq_u))
    return fig


def plot_stability_point(rd, ctx):
    base = "/string_stability/point"
    g = rd.group(base)
    rpm = attr_float(g, "rpm")
    wob = attr_float(g, "wob_N")
    eig, eig_unit = rd.array(base + "/eigenvalues", ndim=2)
    if eig is not None and eig.shape[1] != 2:
        note("%s/eigenvalues has shape %s, expected (k, 2): ignored" % (base, eig.shape))
        eig = None
    mf, mf_unit = rd.array(base + "/modes/frequency_Hz", ndim=1)
    mg, mg_unit = rd.array(base + "/modes/growth_rate_1_s", ndim=1)
    mh, _ = rd.array(base + "/modes/hohl_growth_rate_1_s", ndim=1)
    if eig is None and (mf is None or mg is None):
        note("skipping stability_point plot")
        return None
    where = []
    if rpm is not None:
        where.append("%.4g rpm" % rpm)
    if wob is not None:
        where.append("WOB %.4g kN" % (wob / 1e3))
    title = "Stability at one operating point" + (" (%s)" % ", ".join(where) if where else "")
    fig, axes = new_figure(ctx, title, 1, 2, figsize=(12.5, 5))

    ax = axes[0, 0]
    symlog = False
    if eig is None:
        no_data(ax, "eigenvalues absent")
    else:
        re, im_hz = eig[:, 0], eig[:, 1] / (2 * math.pi)
        unstable = re > 0
        ax.scatter(re[~unstable], im_hz[~unstable], s=14, color="tab:blue", label="stable")
        if unstable.any():
            ax.scatter(re[unstable], im_hz[unstable], s=22, color="tab:red", marker="D",
                       label="unstable (%d)" % int(unstable.sum()))
        fin = np.isfinite(re)
        lo = min(float(np.min(re[fin])) if fin.any() else -1.0, 0.0)
        hi = max(float(np.max(re[fin])) if fin.any() else 0.0, 0.0)
        pad = 0.08 * (hi - lo) if hi > lo else 1.0
        mag = np.abs(re[fin & (re != 0)])
        symlog = mag.size > 2 and mag.max() > 100.0 * np.median(mag)
        if symlog:  # heavily damped eigenvalues would squash the ones near Re = 0
            lin = float(np.median(mag))
            ax.set_xscale("symlog", linthresh=lin)
            lo, hi = min(lo * 1.5, -lin), max(hi * 1.5, lin)
            ax.set_xlim(lo, hi)
        else:
            ax.set_xlim(lo - pad, hi + pad)
        ax.axvspan(0.0, ax.get_xlim()[1], color="tab:red", alpha=0.10, lw=0,
                   label="Re > 0 (unstable)")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.legend(fontsize=8, loc="best")
    ax.set_title("Eigenvalues")
    eu = eig_unit or "1/s"
    ax.set_xlabel(label("Re \u03bb", eu) + (" (symlog scale)" if eig is not None and symlog else ""))
    ax.set_ylabel("Im \u03bb / 2\u03c0 [Hz]")

    ax = axes[0, 1]
    if mf is None or mg is None:
        no_data(ax, "per-mode growth rates absent")
    elif mf.size != mg.size:
        note("%s/modes: frequency_Hz and growth_rate_1_s differ in length: not plotted" % base)
        no_data(ax, "mode data inconsistent")
    else:
        ax.plot(mf, mg, "o", color="k", ms=5, label="from eigenvalues")
        if mh is not None and mh.size == mf.size:
            ax.plot(mf, mh, "x", color="tab:red", ms=7, mew=1.5, label="Hohl first-order estimate")
        elif mh is not None:
            note("%s/modes/hohl_growth_rate_1_s length differs: not plotted" % base)
        ax.axhline(0.0, color="0.3", lw=0.8)
        y0, y1 = ax.get_ylim()
        if y1 > 0:
            ax.axhspan(0.0, y1, color="tab:red", alpha=0.08, lw=0, label="unstable (> 0)")
        ax.set_ylim(y0, y1)
        ax.legend(fontsize=8, loc="best")
    ax.set_title("Per-mode growth rate (>0 unstable)")
    ax.set_xlabel(label("mode frequency", mf_unit or "Hz"))
    ax.set_ylabel(label("growth rate", mg_unit or "1/s"))
    return fig


# ---------------------------------------------------------------------------------------
# /string_time


class Series:
    def __init__(self, data, columns, units):
        self.data = data
        self.index = {c: i for i, c in enumerate(columns)}
        self.units = units

    def has(self, name):
        return name in self.index

    def get(self, name):
        if name not in self.index:
            return None, None
        i = self.index[name]
        return self.data[:, i], self.units[i]


def read_series(rd):
    path = "/string_time/series"
    ds = rd.node(path)
    if ds is None:
        return None
    columns = to_str_list(ds.attrs.get("columns"))
    if not columns:
        note("%s has no 'columns' attribute: skipping time_series plots" % path)
        return None
    try:
        data = np.asarray(ds[()], dtype=float)
    except (TypeError, ValueError) as exc:
        note("%s is not numeric (%s): skipping" % (path, exc))
        return None
    if data.ndim != 2 or data.shape[1] != len(columns):
        note("%s has shape %s but %d columns are named: skipping" % (path, data.shape, len(columns)))
        return None
    if data.shape[0] < 2:
        note("%s has %d rows: nothing to plot" % (path, data.shape[0]))
        return None
    units = to_str_list(ds.attrs.get("units"))
    if not units or len(units) != len(columns):
        if units:
            note("%s: 'units' has %d entries for %d columns: units inferred from names"
                 % (path, len(units), len(columns)))
        units = [None] * len(columns)
    units = [u if u else unit_from_name(c) for u, c in zip(units, columns)]
    return Series(data, columns, units)


def read_metrics(rd):
    names = ["dominant_frequency_Hz", "amplitude_rad_s", "stick_fraction", "growth_rate_fit_1_s",
             "growth_rate_predicted_1_s", "metrics_start_s"]
    out = {}
    if rd.group("/string_time/metrics", quiet=True) is None:
        note("/string_time/metrics absent: plots without metrics")
        return out
    for n in names:
        v, u = rd.scalar("/string_time/metrics/" + n)
        if v is not None:
            out[n] = (v, u)
    return out


def plot_string_time(rd, ctx):
    figs = []
    if rd.group("/string_time") is None:
        return figs
    metrics = read_metrics(rd)
    series = read_series(rd)
    if series is not None:
        fig = plot_time_series(series, metrics, ctx)
        if fig is not None:
            figs.append(("time_series", fig))
        fig = plot_time_zoom(series, metrics, ctx)
        if fig is not None:
            figs.append(("time_zoom", fig))
    fig = plot_spectrum(rd, metrics, ctx)
    if fig is not None:
        figs.append(("spectrum", fig))
    return figs


def _varies(x):
    x = x[np.isfinite(x)]
    if x.size < 2:
        return False
    scale = max(float(np.max(np.abs(x))), 1e-300)
    return float(np.ptp(x)) > 1e-6 * scale


def plot_time_series(s, metrics, ctx):
    t, t_unit = s.get("t_s")
    if t is None:
        note("series has no t_s column: skipping time_series plot")
        return None
    t_lab = label("time", t_unit or "s")
    panels = []  # (draw(ax), ylabel, title)

    def speed_panel(ax):
        for col, name, style in (("omega_bit_rad_s", "bit", "-"), ("omega_top_rad_s", "top", "--")):
            v, u = s.get(col)
            if v is not None:
                vv, _ = convert(v, u, "rpm", "series column " + col)
                ax.plot(t, vv, style, lw=1.0 if name == "bit" else 1.4, label=name)
        ax.axhline(0.0, color="0.3", lw=0.6)

    if s.has("omega_bit_rad_s") or s.has("omega_top_rad_s"):
        u = s.get("omega_bit_rad_s")[1] if s.has("omega_bit_rad_s") else s.get("omega_top_rad_s")[1]
        panels.append((speed_panel, label("rotary speed", convert([0.0], u, "rpm", "speed")[1]),
                       "Rotary speed at bit and top"))
    else:
        note("series has no omega columns: no speed panel")

    def simple_panel(col, kind, quantity, title, color):
        v, u = s.get(col)
        if v is None:
            note("series has no %s column: no %s panel" % (col, quantity))
            return
        if kind is not None:
            vv, du = convert(v, u, kind, "series column " + col)
        else:
            vv, du = v, pretty_unit(u)
        panels.append((lambda ax: ax.plot(t, vv, lw=1.0, color=color),
                       label(quantity, du), title))

    simple_panel("tob_N_m", "torque_kNm", "TOB", "Torque on bit", "tab:green")
    v, u = s.get("doc_m")
    if v is not None:
        vv, du = convert(v, u, "mm", "series column doc_m")
        panels.append((lambda ax: ax.plot(t, vv, lw=1.0, color="tab:brown"),
                       label("depth of cut", du + "/rev" if du == "mm" else du), "Depth of cut per revolution"))
    else:
        note("series has no doc_m column: no depth-of-cut panel")
    w, _ = s.get("wob_N")
    if w is not None and _varies(w):
        simple_panel("wob_N", "force_kN", "WOB", "Weight on bit", "tab:purple")
    if s.has("v_bit_m_s"):
        simple_panel("v_bit_m_s", None, "bit axial velocity", "Bit axial velocity", "tab:cyan")
    if not panels:
        note("no plottable columns: skipping time_series plot")
        return None

    n = len(panels)
    fig, axes = new_figure(ctx, "Time series", n, 1, figsize=(10, 2.3 * n + 1.0), sharex=True)
    t0 = metrics.get("metrics_start_s", (None, None))[0]
    mark = t0 is not None and t[0] < t0 <= t[-1]
    for i, (ax, (draw, ylab, title)) in enumerate(zip(axes[:, 0], panels)):
        draw(ax)
        ax.set_ylabel(ylab)
        ax.set_title(title, fontsize=10)
        if mark:
            ax.axvline(t0, color="tab:gray", ls=":", lw=1.2,
                       label="analysis window start" if i == 0 else None)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best", framealpha=0.85)
    axes[-1, 0].set_xlabel(t_lab)
    axes[-1, 0].set_xlim(t[0], t[-1])
    return fig


def plot_time_zoom(s, metrics, ctx):
    f = metrics.get("dominant_frequency_Hz", (None, None))[0]
    if f is None or not (f > 0):
        note("no positive dominant_frequency_Hz metric: skipping time_zoom plot")
        return None
    t, t_unit = s.get("t_s")
    wb, wb_u = s.get("omega_bit_rad_s")
    if t is None or wb is None:
        note("series lacks t_s or omega_bit_rad_s: skipping time_zoom plot")
        return None
    t_start = t[-1] - N_ZOOM_PERIODS / f
    sel = t >= t_start
    if sel.sum() < 2:
        note("fewer than 2 samples in the last %d periods: skipping time_zoom plot" % N_ZOOM_PERIODS)
        return None
    shown = "last %d periods" % N_ZOOM_PERIODS if t_start >= t[0] else "whole run (shorter than %d periods)" % N_ZOOM_PERIODS
    fig, axes = new_figure(ctx, "Bit speed, %s of f = %.4g Hz" % (shown, f), figsize=(9, 4.5))
    ax = axes[0, 0]
    vv, vu = convert(wb[sel], wb_u, "rpm", "series column omega_bit_rad_s")
    ax.plot(t[sel], vv, lw=1.3, label="bit")
    top, top_u = s.get("omega_top_rad_s")
    if top is not None:
        tv, _ = convert(top[sel], top_u, "rpm", "series column omega_top_rad_s")
        ax.plot(t[sel], tv, "--", lw=1.0, color="tab:orange", label="top")
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xlim(t[sel][0], t[sel][-1])
    ax.set_xlabel(label("time", t_unit or "s"))
    ax.set_ylabel(label("rotary speed", vu))
    ax.set_title("period 1/f = %.4g s" % (1.0 / f), fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def plot_spectrum(rd, metrics, ctx):
    base = "/string_time/spectrum"
    if rd.group(base, quiet=True) is None:
        note("%s absent: skipping spectrum plot" % base)
        return None
    f, f_unit = rd.array(base + "/frequency_Hz", ndim=1)
    a, a_unit = rd.array(base + "/amplitude_rad_s", ndim=1)
    if f is None or a is None:
        note("skipping spectrum plot")
        return None
    if f.size != a.size or f.size == 0:
        note("%s: frequency_Hz (%d) and amplitude_rad_s (%d) differ or are empty: skipping"
             % (base, f.size, a.size))
        return None
    title = "Bit angular-velocity spectrum"
    bits = []
    if "growth_rate_predicted_1_s" in metrics:
        v, u = metrics["growth_rate_predicted_1_s"]
        bits.append("predicted growth rate %s" % fmt_num(v, u or "1/s"))
    if "growth_rate_fit_1_s" in metrics:
        v, u = metrics["growth_rate_fit_1_s"]
        bits.append("fitted growth rate %s" % fmt_num(v, u or "1/s"))
    if bits:
        title += "\n" + ", ".join(bits)
    fig, axes = new_figure(ctx, title, figsize=(9, 5))
    ax = axes[0, 0]
    positive = np.isfinite(a) & (a > 0)
    if not positive.any():
        no_data(ax, "no positive amplitude to show on a log scale")
    else:
        ax.semilogy(f[positive], a[positive], lw=1.0, color="tab:blue")
        ap = a[positive]
        # a removed mean leaves a ~1e-15 DC bin: keep the axis to 8 decades below the peak
        ax.set_ylim(bottom=max(float(ap.min()), float(ap.max()) * 1e-8) * 0.5,
                    top=float(ap.max()) * 3.0)
    fd = metrics.get("dominant_frequency_Hz", (None, None))[0]
    src = "dominant frequency"
    if (fd is None or not fd > 0) and positive.any():
        cand = positive & (f > 0)
        if cand.any():
            fd = float(f[cand][np.argmax(a[cand])])
            src = "spectrum peak"
    if fd is not None and fd > 0:
        ax.axvline(fd, color="tab:red", ls="--", lw=1.0)
        if positive.any():
            order = np.argsort(f[positive])
            fy = float(np.interp(fd, f[positive][order], a[positive][order]))
            text = "%s\n%.4g Hz" % (src, fd)
            if "amplitude_rad_s" in metrics:
                text += "\namplitude %.3g rad/s" % metrics["amplitude_rad_s"][0]
            ax.annotate(text, (fd, fy), xytext=(20, -10), textcoords="offset points",
                        fontsize=8, color="tab:red", va="top",
                        bbox=dict(boxstyle="round", fc="white", ec="tab:red", alpha=0.9),
                        arrowprops=dict(arrowstyle="->", color="tab:red"))
        fmax = float(np.nanmax(f))
        if fmax > 10 * fd:
            ax.set_xlim(0, 10 * fd)
            ax.set_title("shown up to 10\u00d7 the dominant frequency", fontsize=9)
    if "stick_fraction" in metrics:
        ax.text(0.99, 0.98, "stick fraction %.3g" % metrics["stick_fraction"][0],
                transform=ax.transAxes, ha="right", va="top", fontsize=8,
                bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    ax.set_xlabel(label("frequency", f_unit or "Hz"))
    ax.set_ylabel(label("bit speed amplitude", a_unit or "rad/s"))
    ax.grid(True, which="both", alpha=0.3)
    return fig


# ---------------------------------------------------------------------------------------
# Driver

SCENES = (("string_modes", plot_string_modes),
          ("string_stability", plot_string_stability),
          ("string_time", plot_string_time))


def build_figures(h5):
    """All figures for an open drillsim file: list of (basename, figure), and a failure flag."""
    status = attr_str(h5, "status", None)
    if status is None:
        note("root attribute 'status' absent: treating the run as incomplete (unknown)")
        status = "unknown"
    ctx = Context(status)
    rd = Reader(h5)
    figs, failed = [], False
    for name, func in SCENES:
        if name not in h5:
            note("/%s absent: skipping its plots" % name)
            continue
        try:
            figs.extend(func(rd, ctx))
        except Exception as exc:  # unexpected data must not take the other scenes down
            failed = True
            note("plotting /%s failed: %s: %s" % (name, type(exc).__name__, exc))
    return figs, failed


def parse_args(argv):
    p = argparse.ArgumentParser(prog="plot_run.py",
                                description="Plot RUN_DIR/%s into RUN_DIR/plots/." % H5_NAME)
    p.add_argument("run_dir", metavar="RUN_DIR", help="drillsim output directory")
    p.add_argument("--format", choices=("png", "pdf"), default="png", help="file format (png)")
    p.add_argument("--show", action="store_true", help="also open the figures in a window")
    return p.parse_args(argv)


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    path = find_h5(args.run_dir)
    if not os.path.isfile(path):
        msg = "error: %s not found" % path
        if os.path.isfile(path + ".tmp"):
            msg += " (%s.tmp exists: the run is still going or was killed before closing)" % path
        sys.stderr.write("plot_run.py: " + msg + "\n")
        return 2
    try:
        is_h5 = h5py.is_hdf5(path)
    except OSError:
        is_h5 = False
    if not is_h5:
        sys.stderr.write("plot_run.py: error: %s is not an HDF5 file\n" % path)
        return 2
    setup_matplotlib(args.show)
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        sys.stderr.write("plot_run.py: error: cannot open %s as HDF5: %s\n" % (path, exc))
        return 2
    with h5:
        figs, failed = build_figures(h5)
    if not figs:
        note("nothing to plot in %s" % path)
        return 1 if failed else 0
    out_dir = os.path.join(args.run_dir, "plots")
    os.makedirs(out_dir, exist_ok=True)
    for name, fig in figs:
        out = os.path.join(out_dir, "%s.%s" % (name, args.format))
        try:
            fig.tight_layout()
            fig.savefig(out, dpi=DPI)
            print(out)
        except Exception as exc:
            failed = True
            note("writing %s failed: %s: %s" % (out, type(exc).__name__, exc))
        if not args.show:
            plt.close(fig)
    sys.stdout.flush()
    if args.show:
        if matplotlib.get_backend().lower() == "agg":
            note("--show: no interactive display available; figures were only saved")
        else:
            plt.show()
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
