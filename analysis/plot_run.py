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
from runfiles import operating_point, scene_names, write_and_print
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
    return {"N m": "N\u00b7m", "kN m": "kN\u00b7m", "N m s/rad": "N\u00b7m\u00b7s/rad", "rpm": "rpm"}.get(nu, unit)


def label(quantity, unit):
    unit = pretty_unit(unit)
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
    """What every figure of a run shares: its status and its operating point (rpm, WOB in N)."""

    def __init__(self, status, point=(None, None), skip=()):
        self.status = status
        self.incomplete = status != "complete"
        self.point = point
        self.skip = set(skip)  # figure names not to draw
        self.failed = False
        self.point_modes = (np.zeros(0), np.zeros(0))  # (frequency_Hz, growth_rate_1_s) at the point

    def add(self, figs, name, func, *args):
        """figs += (name, func(*args)) unless it returns None; a failure is noted (the run's
        other figures are still drawn) and remembered."""
        before = set(plt.get_fignums())
        try:
            fig = func(*args)
        except Exception as exc:  # unexpected data must not take the other figures down
            self.failed = True
            note("%s plot failed: %s: %s" % (name, type(exc).__name__, exc))
            for n in set(plt.get_fignums()) - before:  # the half-drawn figure
                plt.close(n)
            return
        if fig is not None:
            figs.append((name, fig))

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


ROBUST_PERCENTILE = 90.0


def growth_norm(values, q=ROBUST_PERCENTILE):
    """A colour scale for growth rates, centred on 0, that an outlier cannot swamp: each side ends
    at the q-th percentile of its own magnitudes, so the colours near the boundary stay apart;
    values beyond are drawn in the end colour and the colour bar gets an arrow. A one-signed
    field gets a symmetric scale (all stable reads as all blue). Returns (norm, extend)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    pos, neg = v[v > 0], -v[v < 0]
    hi = float(np.percentile(pos, q)) if pos.size else 0.0
    lo = float(np.percentile(neg, q)) if neg.size else 0.0
    if not (hi > 0 or lo > 0):
        hi = lo = 1.0
    hi, lo = (hi if hi > 0 else lo), (lo if lo > 0 else hi)
    over = bool(pos.size) and float(pos.max()) > hi * (1 + 1e-9)
    under = bool(neg.size) and float(neg.max()) > lo * (1 + 1e-9)
    extend = {(True, True): "both", (True, False): "max", (False, True): "min"}.get((over, under), "neither")
    return matplotlib.colors.TwoSlopeNorm(vmin=-lo, vcenter=0.0, vmax=hi), extend


def growth_colorbar(fig, mappable, ax, extend, text):
    cb = fig.colorbar(mappable, ax=ax, extend=extend)
    cb.set_ticks(_two_slope_ticks(mappable.norm.vmin, mappable.norm.vmax))
    cb.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    cb.set_label(text)
    return cb


def mark_operating_point(ax, ctx, wob_axis=True):
    """The operating point as a star (WOB in kN on the y axis) or, without a WOB axis, a dashed
    vertical line at its rpm. Returns the artist (gid "operating_point") or None."""
    rpm, wob = ctx.point
    if rpm is None or (wob_axis and wob is None):
        return None
    text = "operating point: %.4g rpm" % rpm + (", %.4g kN" % (wob / 1e3) if wob is not None else "")
    if wob_axis:
        (h,) = ax.plot([rpm], [wob / 1e3], marker="*", ms=16, color="gold", mec="k", mew=1.0, ls="none",
                       label=text, zorder=6)
    else:
        h = ax.axvline(rpm, color="k", ls="--", lw=1.0, label=text, zorder=4)
    h.set_gid("operating_point")
    return h


def unstable_point_modes(ctx):
    """(frequency_Hz, growth_rate_1_s) of the modes unstable at the operating point (may be empty)."""
    f, g = ctx.point_modes
    u = np.isfinite(g) & (g > 0) & np.isfinite(f)
    return f[u], g[u]


def match_modes(freq, targets, rel_tol=0.03):
    """Index into freq of the mode nearest each target frequency (within rel_tol), else -1."""
    out = []
    for ft in targets:
        if freq.size == 0:
            out.append(-1)
            continue
        k = int(np.argmin(np.abs(freq - ft)))
        out.append(k if abs(freq[k] - ft) <= rel_tol * max(abs(ft), 1e-9) else -1)
    return out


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
    ctx.add(figs, "modes", plot_mode_frequencies, rd, ctx)
    ctx.add(figs, "mode_shapes", plot_mode_shapes, rd, ctx)
    return figs


def plot_mode_frequencies(rd, ctx):
    families = []
    uf, ug = unstable_point_modes(ctx)
    for kind, name in (("torsion", "torsional"), ("axial", "axial")):
        if rd.group("/string_modes/" + kind, quiet=True) is None:
            note("/string_modes/%s absent: no %s modes in modes plot" % (kind, name))
            continue
        f, unit = rd.array("/string_modes/%s/frequency_Hz" % kind, ndim=1)
        if f is None:
            continue
        # Torsional: every mode up to the highest one unstable at the operating point.
        hit = match_modes(f, uf) if kind == "torsion" else []
        shown = max([min(N_MODES_BAR, f.size)] + [k + 1 + 2 for k in hit if k >= 0])
        families.append((name, f[:min(shown, f.size)], unit or "Hz", f.size, hit))
    if not families:
        note("no mode frequencies: skipping modes plot")
        return None
    fig, axes = new_figure(ctx, "Drill-string natural frequencies", 1, len(families),
                           figsize=(6.5 * len(families), 4.8))
    colors = {"torsional": "tab:blue", "axial": "tab:orange"}
    for ax, (name, f, unit, total, hit) in zip(axes.flat, families):
        n = np.arange(1, f.size + 1)
        if f.size:
            markerline, stemlines, baseline = ax.stem(n, f, basefmt=" ")
            plt.setp(markerline, color=colors[name], ms=4 if f.size > 40 else 6)
            plt.setp(stemlines, color=colors[name], lw=0.8 if f.size > 40 else 1.5)
            if f.size <= 12:
                for i, fi in zip(n, f):
                    ax.annotate("%.3g" % fi, (i, fi), textcoords="offset points", xytext=(0, 5),
                                ha="center", fontsize=7)
        else:
            no_data(ax, "no modes")
        if name == "torsional" and uf.size:
            first = True
            for k, fu, gu in zip(hit, uf, ug):
                lab = "unstable at the operating point" if first else None
                if 0 <= k < f.size:
                    h, = ax.plot([k + 1], [f[k]], "o", ms=9, mfc="none", mec="tab:red", mew=1.8, label=lab)
                    ax.annotate("%.4g Hz\n+%.3g 1/s" % (fu, gu), (k + 1, f[k]), textcoords="offset points",
                                xytext=(-8, 6), ha="right", fontsize=7, color="tab:red")
                else:  # not among the written modes: a line at its frequency says so
                    h = ax.axhline(fu, color="tab:red", ls="--", lw=1.0, label=lab)
                    where = "above the %d written modes" % total if fu > np.max(f) else "no written mode there"
                    ax.annotate("%.4g Hz, +%.3g 1/s: %s" % (fu, gu, where),
                                (0.98, fu), xycoords=("axes fraction", "data"), textcoords="offset points",
                                xytext=(0, 3), ha="right", fontsize=7, color="tab:red")
                h.set_gid("unstable_mode")
                first = False
            ax.legend(fontsize=8, loc="upper left")
        shown = "first %d of %d" % (f.size, total) if total > f.size else "%d modes" % total
        ax.set_title("%s modes (%s)" % (name.capitalize(), shown))
        ax.set_xlabel("mode number [-]")
        ax.set_ylabel(label("natural frequency", unit))
        ax.set_ylim(bottom=0)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    return fig


def _signed_shape(phi, z):
    """Shape scaled to max|phi| = 1, positive at the deepest node (the bit) when it moves there;
    None for a zero or invalid shape."""
    peak = np.nanmax(np.abs(phi)) if phi.size else 0.0
    if not np.isfinite(peak) or peak == 0.0:
        return None
    phi = phi / peak
    deepest = int(np.nanargmax(z))
    if phi[deepest] < -1e-12 or (abs(phi[deepest]) <= 1e-12 and phi[np.nanargmax(np.abs(phi))] < 0):
        phi = -phi
    return phi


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
    if m == 0:
        note("%s/shapes has no modes: skipping mode_shapes plot" % base)
        return None
    # The first modes, then every mode unstable at the operating point (thick).
    uf, ug = unstable_point_modes(ctx)
    hit = match_modes(freq, uf) if freq is not None else [-1] * uf.size
    unstable = {k: g for k, g in zip(hit, ug) if 0 <= k < m}
    missing = [fu for k, fu in zip(hit, uf) if not 0 <= k < m]
    first = min(N_MODE_SHAPES if not unstable else 3, m)
    chosen = sorted(set(range(first)) | set(unstable))
    drawn = []
    for j in chosen:
        phi = _signed_shape(shapes[:, j].astype(float), z)
        if phi is None:
            note("torsional mode %d has a zero/invalid shape: skipped" % (j + 1))
            continue
        drawn.append((j, phi))
    # Unstable modes of a BHA are local: each gets a panel of its own on the depths where it moves
    # (|phi| > 5 % of its peak); the overview has the first modes and the unstable ones that span
    # the string.
    zmin, zmax = float(np.min(z)), float(np.max(z))
    local = []
    for j, phi in drawn:
        if j in unstable:
            moving = z[np.abs(phi) > 0.05]
            z0, z1 = float(moving.min()), float(moving.max())
            if z1 - z0 < 0.5 * (zmax - zmin):
                pad = 0.05 * (z1 - z0) + 1e-9
                local.append((j, max(z0 - pad, zmin), min(z1 + pad, zmax)))
    local = local[:4]
    title = "Torsional mode shapes"
    if unstable:
        title += " (thick: unstable at the operating point)"
    if missing:
        title += "\nunstable mode%s at %s Hz not among the %d written shapes" % (
            "s" if len(missing) > 1 else "", ", ".join("%.4g" % x for x in missing), m)
    ncols = 1 + len(local)
    fig, axes = new_figure(ctx, title, 1, ncols, figsize=(6.5 + 3.4 * len(local), 7.5),
                           gridspec_kw={"width_ratios": [2] + [1] * len(local)})

    colour = {j: "C%d" % (k % 10) for k, (j, _) in enumerate(drawn)}

    def curve(ax, j, phi):
        lab = "mode %d" % (j + 1)
        if freq is not None and j < freq.size:
            lab += ": %.4g %s" % (freq[j], funit or "Hz")
        if j in unstable:
            lab += ", +%.3g 1/s" % unstable[j]
        h, = ax.plot(phi, z, lw=2.4 if j in unstable else 1.2, label=lab, color=colour[j])
        if j in unstable:
            h.set_gid("unstable_mode")

    ax = axes[0, 0]
    in_zoom = {j for j, _, _ in local}
    for j, phi in drawn:
        if j not in in_zoom:
            curve(ax, j, phi)
    for j, z0, z1 in local:
        ax.axhspan(z0, z1, color="0.88", lw=0, zorder=0)
    ax.invert_yaxis()  # depth increases downwards
    ax.set_title("surface at top, bit at bottom" + ("; shaded: zoomed at the right" if local else ""), fontsize=10)
    ax.legend(loc="best", fontsize=8)
    for ax, (j, z0, z1) in zip(axes[0, 1:], local):
        curve(ax, j, dict(drawn)[j])
        ax.set_ylim(z1, z0)
        ax.set_title(ax.get_lines()[0].get_label(), fontsize=9)
    for ax in axes[0]:
        ax.axvline(0.0, color="0.3", lw=0.8)
        ax.set_xlim(-1.1, 1.1)
        ax.set_xlabel("normalised twist \u03c6 / max|\u03c6| [-]")
    axes[0, 0].set_ylabel(depth_label)
    return fig



# ---------------------------------------------------------------------------------------
# /string_stability


def plot_string_stability(rd, ctx):
    figs = []
    if rd.group("/string_stability") is None:
        return figs
    for sub, name, func in (("torque_curve", "torque_curve", plot_torque_curve),
                            ("campbell", "campbell", plot_campbell),
                            ("map", "stability_map", plot_stability_map),
                            ("map", "p_unstable", plot_p_unstable),
                            ("point", "stability_point", plot_stability_point)):
        if name in ctx.skip:
            note("%s: drawn from the torque_curve scene instead (the same law)" % name)
            continue
        if rd.group("/string_stability/" + sub, quiet=True) is None:
            note("/string_stability/%s absent: skipping %s plot" % (sub, name))
            continue
        ctx.add(figs, name, func, rd, ctx)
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
    tob_se, _ = rd.array(base + "/tob_se_N_m", ndim=2, quiet=True)
    slope_se, _ = rd.array(base + "/slope_se_N_m_s_rad", ndim=2, quiet=True)
    tob_se = tob_se if tob_se is not None and tob_se.shape == tob.shape else None
    if tob_se is not None:
        tob_se = convert(tob_se, tob_unit, "torque_kNm", base + "/tob_se_N_m")[0]
    slope_se = slope_se if slope_se is not None and slope is not None and slope_se.shape == slope.shape else None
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
        if tob_se is not None:  # one standard error from the force map's errors
            se = tob_se[i, order]
            axes[0, 0].fill_between(x, tob_d[i, order] - se, tob_d[i, order] + se, color=colors[i],
                                    alpha=0.15, lw=0)
        if slope is not None:
            axes[0, 1].plot(x, slope[i, order], "-", color=colors[i], label=lab)
            if slope_se is not None:
                axes[0, 1].fill_between(x, slope[i, order] - slope_se[i, order],
                                        slope[i, order] + slope_se[i, order], color=colors[i], alpha=0.15, lw=0)
    for ax in axes[0]:
        mark_operating_point(ax, ctx, wob_axis=False)
    if tob_se is not None or slope_se is not None:
        fig.suptitle(fig._suptitle.get_text() + " (bands: \u00b11 standard error from the force map)")
    xlab = label("bit speed", rpm_unit or "rpm")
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
    elif ctx.point[0] is not None:
        axes[0, 0].legend(fontsize=8, loc="best")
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


def track_modes(fr, gr, rel_tol=0.05, abs_tol_Hz=0.05):
    """Follow each mode across the rows (rpm) of a Campbell table by frequency: a mode's index
    among those ordered by frequency shifts when one appears or goes (a real eigenvalue at 0 Hz, a
    mode beyond the reported range), so rows are joined nearest frequency first within
    rel_tol*f + abs_tol_Hz. Returns (F, G) with one column per track, NaN where it is absent."""
    n = fr.shape[0]
    tracks = []  # lists of (row, column) per track
    last = {}    # track -> frequency in the previous row
    for i in range(n):
        cols = [j for j in range(fr.shape[1]) if np.isfinite(fr[i, j]) and np.isfinite(gr[i, j])]
        pairs = sorted((abs(fr[i, j] - f0), t, j) for t, f0 in last.items() for j in cols
                       if abs(fr[i, j] - f0) <= rel_tol * abs(f0) + abs_tol_Hz)
        now, used = {}, set()
        for _, t, j in pairs:
            if t in now or j in used:
                continue
            now[t] = fr[i, j]
            used.add(j)
            tracks[t].append((i, j))
        for j in cols:
            if j not in used:
                tracks.append([(i, j)])
                now[len(tracks) - 1] = fr[i, j]
        last = now
    F = np.full((n, len(tracks)), np.nan)
    G = np.full((n, len(tracks)), np.nan)
    for t, members in enumerate(tracks):
        for i, j in members:
            F[i, t], G[i, t] = fr[i, j], gr[i, j]
    order = np.argsort([np.nanmedian(F[:, t]) for t in range(len(tracks))]) if tracks else []
    return F[:, order], G[:, order]


def plot_campbell(rd, ctx):
    """Campbell-type diagram: damped frequency and growth rate of each mode against rpm at one WOB,
    the operating rpm and the modes unstable there marked."""
    base = "/string_stability/campbell"
    rpm, rpm_unit = rd.array(base + "/rpm", ndim=1)
    fr, fr_unit = rd.array(base + "/frequency_Hz", ndim=2)
    gr, gr_unit = rd.array(base + "/growth_rate_1_s", ndim=2)
    if rpm is None or fr is None or gr is None:
        note("skipping campbell plot")
        return None
    if not check_shape(base + "/frequency_Hz", fr, (rpm.size, fr.shape[1])) or \
            not check_shape(base + "/growth_rate_1_s", gr, fr.shape):
        return None
    wob, _ = rd.scalar(base + "/wob_N")
    order = np.argsort(rpm)
    rpm, fr, gr = rpm[order], fr[order], gr[order]
    n, m = fr.shape
    ok = np.isfinite(fr) & np.isfinite(gr)
    if not ok.any():
        note("%s: no finite mode: skipping campbell plot" % base)
        return None
    unstable = ok & (gr > 0)
    TF, TG = track_modes(fr, gr)
    title = "Campbell diagram: damped frequency and growth rate of each mode"
    if wob is not None:
        title += " at WOB %.4g kN" % (wob / 1e3)
    fig, axes = new_figure(ctx, title, 2, 1, figsize=(10, 9), sharex=True,
                           gridspec_kw={"height_ratios": [3, 2]}, layout="constrained")
    ax, bx = axes[0, 0], axes[1, 0]
    R = np.broadcast_to(rpm[:, None], fr.shape)
    for j in range(TF.shape[1]):
        ax.plot(rpm, TF[:, j], "-", color="0.8", lw=0.7, zorder=1)
    norm, extend = growth_norm(gr[ok])
    dense = ok.sum() > 1500
    sc = ax.scatter(R[ok], fr[ok], c=gr[ok], cmap="RdBu_r", norm=norm, s=6 if dense else 14, lw=0, zorder=2)
    growth_colorbar(fig, sc, [ax, bx], extend, label("growth rate (>0 unstable)", gr_unit or "1/s"))
    if unstable.any():
        ax.scatter(R[unstable], fr[unstable], s=30 if dense else 46, facecolors="none", edgecolors="k", lw=0.9,
                   zorder=3, label="unstable (growth > 0)")
    uf, ug = unstable_point_modes(ctx)
    rpm0 = ctx.point[0]
    if rpm0 is not None and uf.size:
        h, = ax.plot(np.full(uf.size, rpm0), uf, "*", ms=13, color="gold", mec="k", ls="none", zorder=5,
                     label="unstable at the operating point")
        for fu, gu in zip(uf, ug):
            ax.annotate(" %.4g Hz, +%.3g 1/s" % (fu, gu), (rpm0, fu), fontsize=7, va="bottom")
    ax.set_ylim(0, float(np.nanmax(fr[ok])) * 1.05)
    ax.set_ylabel(label("damped frequency Im \u03bb / 2\u03c0", fr_unit or "Hz"))
    ax.set_title("Frequency of each mode (colour: its growth rate)"
                 + ("; blank: a mode the run did not report at that rpm" if not ok.all() else ""), fontsize=10)

    # Growth of each mode: the modes unstable somewhere in colour, the others grey.
    ever = [j for j in range(TF.shape[1]) if np.any(TG[:, j] > 0)]
    for j in range(TF.shape[1]):
        if j not in ever:
            bx.plot(rpm, TG[:, j], "-", color="0.75", lw=0.7)
    for k, j in enumerate(ever):
        fm = float(np.nanmedian(TF[:, j]))
        bx.plot(rpm, TG[:, j], "-", marker="." if np.sum(np.isfinite(TG[:, j])) < 3 else None, lw=1.8,
                color="C%d" % (k % 10), label="mode at %.4g Hz" % fm)
    bx.axhline(0.0, color="k", lw=0.9)
    top = float(np.nanmax(gr[ok]))
    lin = max(top, 0.0) * 1.2 or float(np.nanmedian(np.abs(gr[ok]))) or 1.0
    if float(np.nanmin(gr[ok])) < -10.0 * lin:  # heavily damped modes would squash the unstable ones
        bx.set_yscale("symlog", linthresh=lin)
        bx.set_ylabel(label("growth rate Re \u03bb", gr_unit or "1/s") + " (symlog)")
    else:
        bx.set_ylabel(label("growth rate Re \u03bb", gr_unit or "1/s"))
    y0, y1 = bx.get_ylim()
    if y1 > 0:
        bx.axhspan(0.0, y1, color="tab:red", alpha=0.07, lw=0)
        bx.set_ylim(y0, y1)
    bx.set_title("Growth rate of each mode (grey: stable over the whole range)", fontsize=10)
    bx.set_xlabel(label("rotary speed", rpm_unit or "rpm"))
    for a in (ax, bx):
        mark_operating_point(a, ctx, wob_axis=False)
    if len(ever) <= 12:
        bx.legend(fontsize=7, loc="best", ncol=2 if len(ever) > 4 else 1)
    ax.legend(fontsize=8, loc="best", framealpha=0.9)
    ax.set_xlim(float(rpm[0]), float(rpm[-1]))
    return fig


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
    pun, _ = rd.array(base + "/p_unstable", ndim=2, quiet=True)
    if pun is not None and pun.shape != shape:
        pun = None
    wob_kN, wob_u = convert(wob, wob_unit, "force_kN", base + "/wob_N")
    rpm_s, wob_s, (grow, freq, hohl, pun) = _sorted_grid(rpm, wob_kN, grow, freq, hohl, pun)
    grow_u = grow_unit or "1/s"
    freq_u = freq_unit or "Hz"
    xlab = label("rotary speed", rpm_unit or "rpm")
    ylab = label("WOB", wob_u)
    unstable = np.isfinite(grow) & (grow > 0)
    if freq is not None:
        oscillating = np.isfinite(freq) & (freq > 0)
        freq_unstable = np.ma.masked_where(~unstable | ~oscillating, freq)
        real_unstable = unstable & np.isfinite(freq) & (freq == 0)
    else:
        freq_unstable, real_unstable = None, np.zeros_like(unstable)

    if rpm.size == 1 or wob.size == 1:
        return _stability_lines(ctx, rpm_s, wob_s, grow, hohl, freq_unstable, xlab, ylab,
                                rpm_unit or "rpm", wob_u, grow_u, freq_u)

    fig, axes = new_figure(ctx, "Stability map", 1, 2, figsize=(14, 5.6))
    for ax in axes.flat:
        ax.grid(False)  # a grid over a colour map hides it
    ax = axes[0, 0]
    handles, names = [], []
    if not np.isfinite(grow).any():
        no_data(ax, "growth rate is all NaN")
    else:
        norm, extend = growth_norm(grow)
        pm = ax.pcolormesh(rpm_s, wob_s, np.ma.masked_invalid(grow), shading="nearest", cmap="RdBu_r", norm=norm)
        growth_colorbar(fig, pm, ax, extend, label("max growth rate", grow_u))
        if extend != "neither":
            ax.text(0.5, 1.01, "colours end at the %gth percentile of each sign (arrows)" % ROBUST_PERCENTILE,
                    transform=ax.transAxes, ha="center", va="bottom", fontsize=7, color="0.3")
        h = _zero_contour(ax, rpm_s, wob_s, grow, "solid", "eigenvalue")
        if h is not None:
            handles.append(h)
            names.append("growth = 0 (eigenvalues)")
        if hohl is not None:
            h = _zero_contour(ax, rpm_s, wob_s, hohl, "dashed", "Hohl")
            if h is not None:
                handles.append(h)
                names.append("growth = 0 (Hohl criterion)")
        h = _p_contours(ax, rpm_s, wob_s, pun)
        if h is not None:
            handles.append(h)
            names.append("P(unstable) = 0.05, 0.5, 0.95")
    h = mark_operating_point(ax, ctx)
    if h is not None:
        handles.append(h)
        names.append(h.get_label())
    if handles:
        ax.legend(handles, names, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    ax.set_title("Largest modal growth rate (> 0: unstable)", pad=14)
    ax.set_xlabel(xlab)
    ax.set_ylabel(ylab)

    ax = axes[0, 1]
    handles = []
    if freq_unstable is None:
        no_data(ax, "frequency_Hz absent")
    elif freq_unstable.count() == 0 and not real_unstable.any():
        no_data(ax, "no unstable operating point in the map")
    else:
        if freq_unstable.count():
            fpos = freq_unstable.compressed()
            lo, hi, mid = float(fpos.min()), float(fpos.max()), float(np.median(fpos))
            if hi > 10 * lo:
                fnorm = matplotlib.colors.LogNorm(vmin=lo, vmax=hi)
            else:  # one mode whose frequency hardly moves: do not stretch 0.1 % over the whole scale
                fnorm = matplotlib.colors.Normalize(vmin=min(lo, 0.95 * mid), vmax=max(hi, 1.05 * mid))
            pm = ax.pcolormesh(rpm_s, wob_s, freq_unstable, shading="nearest", cmap="viridis", norm=fnorm)
            cb = fig.colorbar(pm, ax=ax)
            cb.set_label(label("frequency of the most unstable mode", freq_u))
        if real_unstable.any():
            # The least stable eigenvalue is real there: a non-oscillatory divergence, 0 Hz.
            ax.pcolormesh(rpm_s, wob_s, np.ma.masked_where(~real_unstable, np.ones_like(grow)), shading="nearest",
                          cmap=matplotlib.colors.ListedColormap(["0.55"]))
            handles.append(matplotlib.patches.Patch(facecolor="0.55",
                                                    label="0 Hz: a real eigenvalue > 0 (non-oscillatory)"))
        data = np.ma.masked_invalid(grow)
        if data.count() and data.min() < 0.0 < data.max():
            ax.contour(rpm_s, wob_s, data, levels=[0.0], colors="k", linewidths=1.2)
    handles.append(matplotlib.patches.Patch(facecolor="white", edgecolor="0.6", label="stable (growth < 0)"))
    h = mark_operating_point(ax, ctx)
    if h is not None:
        handles.append(h)
    ax.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2)
    ax.set_xlim(axes[0, 0].get_xlim())
    ax.set_ylim(axes[0, 0].get_ylim())
    ax.set_title("Frequency of the most unstable mode (growth > 0 only)", pad=14)
    ax.set_xlabel(xlab)
    ax.set_ylabel(ylab)
    return fig


def _p_contours(ax, x, y, p, color="tab:purple"):
    """P(unstable) = 0.05, 0.5, 0.95 as thin labelled contours; a legend handle or None."""
    if p is None:
        return None
    data = np.ma.masked_invalid(p)
    levels = [lv for lv in (0.05, 0.5, 0.95) if data.count() and data.min() < lv < data.max()]
    if not levels or np.all((data.compressed() == 0) | (data.compressed() == 1)):
        return None  # no errors carried (an exact law): P is the verdict itself, the zero contour
    styles = {0.05: "dotted", 0.5: "solid", 0.95: "dashed"}
    cs = ax.contour(x, y, data, levels=levels, colors=color, linewidths=1.0,
                    linestyles=[styles[lv] for lv in levels])
    ax.clabel(cs, fmt="p=%.2f", fontsize=7)
    return matplotlib.lines.Line2D([], [], color=color, lw=1.0)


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
    cb.set_label("P(unstable) [-]")
    _p_contours(ax, rpm_s, wob_s, p, color="k")
    h = mark_operating_point(ax, ctx)
    if h is not None:
        p0 = attr_float(rd.group("/string_stability/point", quiet=True), "p_unstable") \
            if rd.group("/string_stability/point", quiet=True) is not None else None
        if p0 is None:
            p0, _ = rd.scalar("/string_stability/point/p_unstable")
        if p0 is not None:
            h.set_label(h.get_label() + " (P = %.2g)" % p0)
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
    if wob_kN.size == 1:
        mark_operating_point(ax, ctx, wob_axis=False)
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
    rd.group(base)
    rpm, wob = ctx.point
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
        up = np.flatnonzero(np.isfinite(mg) & (mg > 0))
        for k in up[np.argsort(-mg[up])][:8]:  # the unstable modes named, the fastest first
            ax.annotate("%.4g Hz" % mf[k], (mf[k], mg[k]), textcoords="offset points", xytext=(5, 4), fontsize=7)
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
             "growth_rate_predicted_1_s", "metrics_start_s", "growth_start_s", "growth_end_s"]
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
        for name, func in (("time_series", plot_time_series), ("time_zoom", plot_time_zoom),
                           ("torque_time", plot_torque_time), ("spectrogram", plot_spectrogram)):
            ctx.add(figs, name, func, series, metrics, ctx)
    ctx.add(figs, "spectrum", plot_spectrum, rd, metrics, ctx)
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
        panels.append((speed_panel, label("speed", convert([0.0], u, "rpm", "speed")[1]),
                       "Bit and top-drive speed"))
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

    def torque_panel(ax):
        for col, name, style, color in (("tob_N_m", "bit (TOB)", "-", "tab:green"),
                                        ("top_torque_N_m", "surface", "--", "tab:olive")):
            v, u = s.get(col)
            if v is not None:
                ax.plot(t, convert(v, u, "torque_kNm", "series column " + col)[0], style, lw=1.0,
                        color=color, label=name)

    if s.has("tob_N_m") or s.has("top_torque_N_m"):
        u = s.get("tob_N_m")[1] if s.has("tob_N_m") else s.get("top_torque_N_m")[1]
        panels.append((torque_panel, label("torque", convert([0.0], u, "torque_kNm", "torque")[1]),
                       "Torque at the bit and at the surface"))
    else:
        note("series has no tob_N_m column: no torque panel")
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
        _flat_panel(ax, ylab)
        if mark:
            ax.axvline(t0, color="tab:gray", ls=":", lw=1.2,
                       label="analysis window start" if i == 0 else None)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best", framealpha=0.85)
    axes[-1, 0].set_xlabel(t_lab)
    axes[-1, 0].set_xlim(t[0], t[-1])
    return fig


def _flat_panel(ax, ylab):
    """Each curve's peak-to-peak variation in its legend entry; a panel whose curves hardly move
    reads flat (no axis offset stretching 1e-4 over the height) and says so."""
    ax.ticklabel_format(axis="y", useOffset=False)
    unit = ylab[ylab.find("[") + 1:-1] if ylab.endswith("]") else ""
    lines = [ln for ln in ax.get_lines() if len(ln.get_ydata()) > 2]
    flat = bool(lines)
    lo, hi, level = np.inf, -np.inf, 0.0
    for ln in lines:
        y = np.asarray(ln.get_ydata(), dtype=float)
        y = y[np.isfinite(y)]
        if y.size == 0:
            continue
        ptp, mid = float(np.ptp(y)), float(np.median(y))
        lo, hi, level = min(lo, float(y.min())), max(hi, float(y.max())), max(level, abs(mid))
        flat &= ptp < 1e-3 * abs(mid)
        if not ln.get_label().startswith("_"):
            ln.set_label("%s (peak-to-peak %.3g %s)" % (ln.get_label(), ptp, unit))
    if flat and level > 0 and np.isfinite(lo):
        text = "flat: every curve varies by less than 0.1 % of its level"
        if len(lines) == 1:  # (several curves: their levels set the scale already)
            ax.set_ylim(lo - 0.02 * level, hi + 0.02 * level)
            text = "flat: peak-to-peak %.3g %s" % (hi - lo, unit)
        ax.text(0.01, 0.5, text, transform=ax.transAxes, fontsize=8, va="center", color="0.3",
                bbox=dict(boxstyle="round", fc="white", ec="0.8", alpha=0.85))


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
    ax.set_ylabel(label("speed", vu))
    ax.set_title("period 1/f = %.4g s" % (1.0 / f), fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return fig


def plot_torque_time(s, metrics, ctx):
    """Surface (top-drive) and bit torque against time: the whole run, and its last periods."""
    t, t_unit = s.get("t_s")
    tob, tob_u = s.get("tob_N_m")
    top, top_u = s.get("top_torque_N_m")
    if t is None or top is None or tob is None:
        note("series lacks t_s, tob_N_m or top_torque_N_m: skipping torque_time plot")
        return None
    tob_d, unit = convert(tob, tob_u, "torque_kNm", "series column tob_N_m")
    top_d, _ = convert(top, top_u, "torque_kNm", "series column top_torque_N_m")
    f = metrics.get("dominant_frequency_Hz", (None, None))[0]
    zoom = f is not None and f > 0 and t[-1] - 2 * N_ZOOM_PERIODS / f > t[0]
    fig, axes = new_figure(ctx, "Surface and bit torque", 2 if zoom else 1, 1,
                           figsize=(10, 7.5 if zoom else 4.5))
    spans = [(t[0], t[-1], "whole run")]
    if zoom:
        spans.append((t[-1] - 2 * N_ZOOM_PERIODS / f, t[-1], "last %d periods of f = %.4g Hz" % (2 * N_ZOOM_PERIODS, f)))
    for ax, (t0, t1, what) in zip(axes[:, 0], spans):
        sel = (t >= t0) & (t <= t1)
        ax.plot(t[sel], tob_d[sel], lw=1.0, color="tab:green", label="bit (TOB)")
        ax.plot(t[sel], top_d[sel], lw=1.4, color="tab:olive", ls="--", label="surface (top drive)")
        ax.set_xlim(t0, t1)
        ax.set_ylabel(label("torque", unit))
        ax.set_xlabel(label("time", t_unit or "s"))
        rng = lambda v: float(np.ptp(v[sel])) if sel.any() else 0.0
        ax.set_title("%s: peak-to-peak bit %.3g, surface %.3g %s" % (what, rng(tob_d), rng(top_d), unit), fontsize=10)
        ax.legend(fontsize=8, loc="best")
    return fig


def stft_amplitude(x, fs, nper, step, pad=4):
    """Short-time amplitude spectrum of x: Hann windows of nper samples every step samples, each
    segment's straight-line trend removed (a drifting or growing mean would leak into the low
    frequencies), zero-padded to pad*nper. Returns window centres [samples], frequencies [Hz],
    amplitude (unit of x; a sinusoid of amplitude A reads A)."""
    w = np.hanning(nper)
    starts = np.arange(0, x.size - nper + 1, step)
    seg = np.lib.stride_tricks.sliding_window_view(x, nper)[starts]
    u = np.linspace(-1.0, 1.0, nper)
    seg = seg - seg.mean(axis=1, keepdims=True)
    seg = seg - np.outer(seg @ u / (u @ u), u)
    amp = 2.0 * np.abs(np.fft.rfft(seg * w, n=pad * nper, axis=1)) / w.sum()
    return starts + nper / 2.0, np.fft.rfftfreq(pad * nper, 1.0 / fs), amp


def plot_spectrogram(s, metrics, ctx):
    """Spectrogram of the bit speed (HFTO onset), and the amplitude at the dominant frequency on a
    log scale against time with the predicted growth rate as a slope."""
    t, t_unit = s.get("t_s")
    wb, wb_u = s.get("omega_bit_rad_s")
    if t is None or wb is None:
        note("series lacks t_s or omega_bit_rad_s: skipping spectrogram plot")
        return None
    v, v_u = convert(wb, wb_u, "rpm", "series column omega_bit_rad_s")
    ok = np.isfinite(t) & np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 64:
        note("fewer than 64 samples: skipping spectrogram plot")
        return None
    dt = float(np.median(np.diff(t)))
    if not dt > 0:
        note("time column not increasing: skipping spectrogram plot")
        return None
    tu = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    v = np.interp(tu, t, v)  # a uniform grid (the solver's output times are uniform already)
    fs = 1.0 / dt
    fd = metrics.get("dominant_frequency_Hz", (None, None))[0]
    if fd is None or not fd > 0:
        a = np.abs(np.fft.rfft(v - v.mean()))
        ff = np.fft.rfftfreq(v.size, dt)
        fd = float(ff[1:][np.argmax(a[1:])]) if a.size > 1 else None
    # About 16 periods of the dominant frequency per window (1/16 of it as resolution).
    want = 16.0 * fs / fd if fd else v.size / 16.0
    nper = int(2 ** np.floor(np.log2(max(32.0, min(want, v.size / 4.0)))))
    cs, f, amp = stft_amplitude(v, fs, nper, max(1, nper // 4))
    tc = tu[0] + cs * dt
    fig, axes = new_figure(ctx, "Bit speed spectrogram", 2, 1, figsize=(10, 8), sharex=True,
                           gridspec_kw={"height_ratios": [3, 2]}, layout="constrained")
    ax, bx = axes[0, 0], axes[1, 0]
    ax.grid(False)
    top = float(np.max(amp)) if amp.size else 0.0
    if not top > 0:
        no_data(ax, "bit speed is constant")
        return fig
    # The frequency followed: the dominant one when a window resolves it, else the strongest
    # line of the windows (a dominant frequency below the resolution is no line here).
    res = fs / nper
    track, what = fd, "dominant"
    if not (fd and fd >= 2.0 * res):
        usable = f >= 2.0 * res
        track = float(f[usable][np.argmax(amp[:, usable].mean(axis=0))]) if usable.any() else None
        what = "strongest"
    fmax = min(3.0 * max(track or 0.0, fd or 0.0), fs / 2.0) if track else fs / 2.0
    keep = f <= fmax * 1.001
    floor = top * 1e-4
    norm = matplotlib.colors.LogNorm(vmin=floor, vmax=top)
    pm = ax.pcolormesh(tc, f[keep], np.maximum(amp[:, keep].T, floor), shading="nearest", cmap="magma",
                       norm=norm)
    fig.colorbar(pm, ax=[ax, bx], label=label("bit speed amplitude", v_u))
    ax.set_ylim(0, fmax)
    ax.set_ylabel(label("frequency", "Hz"))
    sub = "window %.3g s (%d samples), resolution %.3g Hz; shown up to 3\u00d7 the %s frequency" % (
        nper * dt, nper, res, what)
    if what == "strongest" and fd:
        sub += "\n(the dominant %.4g Hz of the whole run is below the resolution of a window)" % fd
    ax.set_title(sub, fontsize=9)
    for fl, name in ((fd, "dominant"), (track if what == "strongest" else None, "strongest")):
        if fl and fl <= fmax:
            ax.axhline(fl, color="w", ls=":", lw=1.0)
            ax.annotate("%s %.4g Hz" % (name, fl), (tc[0], fl), xytext=(4, 4), textcoords="offset points",
                        color="w", fontsize=8)
    if track:
        band = np.abs(f - track) <= max(res, 0.05 * track)
        env = amp[:, band].max(axis=1)
        bx.semilogy(tc, env, color="tab:blue", lw=1.4, label="amplitude at %.4g Hz" % track)
        g0, g1 = metrics.get("growth_start_s", (None,))[0], metrics.get("growth_end_s", (None,))[0]
        if g0 is not None and g1 is not None and g1 > g0 and what == "dominant":
            bx.axvspan(g0, g1, color="0.9", lw=0, label="growth-rate fit window")
            for key, style, name in (("growth_rate_predicted_1_s", "--", "predicted"),
                                     ("growth_rate_fit_1_s", ":", "fitted")):
                sig = metrics.get(key, (None,))[0]
                if sig is None:
                    continue
                tm = 0.5 * (g0 + g1)
                a0 = float(np.interp(tm, tc, env))
                tt = np.array([g0, g1])
                bx.semilogy(tt, a0 * np.exp(sig * (tt - tm)), style, color="k", lw=1.2,
                            label="%s growth %.3g 1/s" % (name, sig))
        else:  # the eigenvalue of that mode at the operating point, as a slope through the middle
            pf, pg = ctx.point_modes
            k = match_modes(pf, [track], rel_tol=0.05)[0]
            if k >= 0 and np.isfinite(pg[k]):
                tm = 0.5 * (tc[0] + tc[-1])
                a0 = float(np.interp(tm, tc, env))
                bx.semilogy(tc, a0 * np.exp(pg[k] * (tc - tm)), "--", color="k", lw=1.2,
                            label="eigenvalue growth of the %.4g Hz mode: %.3g 1/s" % (pf[k], pg[k]))
        bx.set_ylim(bottom=max(float(env.min()), float(env.max()) * 1e-6) * 0.5)
        bx.legend(fontsize=8, loc="best")
    else:
        no_data(bx, "no frequency to follow")
    bx.set_ylabel(label("amplitude", v_u))
    bx.set_xlabel(label("time", t_unit or "s"))
    bx.set_xlim(tc[0], tc[-1])
    bx.grid(True, which="both", alpha=0.3)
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
    a, a_unit = convert(a, a_unit, "rpm", base + "/amplitude_rad_s")
    title = "Bit speed spectrum"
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
                v, u = metrics["amplitude_rad_s"]
                text += "\namplitude %.3g rpm" % convert([v], u or "rad/s", "rpm", "amplitude_rad_s")[0][0]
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
    ax.set_ylabel(label("bit speed amplitude", a_unit))
    ax.grid(True, which="both", alpha=0.3)
    return fig


# ---------------------------------------------------------------------------------------
# Driver

SCENES = (("string_modes", plot_string_modes),
          ("string_stability", plot_string_stability),
          ("string_time", plot_string_time))


def build_figures(h5, run_dir=None, skip=()):
    """All figures for an open drillsim file: list of (basename, figure), and a failure flag.
    run_dir: where summary.json is (the operating point of older files); skip: figure names
    not to draw."""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    status = attr_str(h5, "status", None)
    if status is None:
        note("root attribute 'status' absent: treating the run as incomplete (unknown)")
        status = "unknown"
    ctx = Context(status, operating_point(h5, run_dir), skip)
    rd = Reader(h5)
    pf, _ = rd.array("/string_stability/point/modes/frequency_Hz", ndim=1, quiet=True)
    pg, _ = rd.array("/string_stability/point/modes/growth_rate_1_s", ndim=1, quiet=True)
    if pf is not None and pg is not None and pf.size == pg.size:
        ctx.point_modes = (pf, pg)
    figs = []
    for name, func in SCENES:
        if name not in h5:
            note("/%s absent: skipping its plots" % name)
            continue
        try:
            figs.extend(func(rd, ctx))
        except Exception as exc:  # unexpected data must not take the other scenes down
            ctx.failed = True
            note("plotting /%s failed: %s: %s" % (name, type(exc).__name__, exc))
    return figs, ctx.failed


def write_figures(h5, out, run_dir=None, skip=()):
    """Draw the drill-string figures of an open file into out (a runfiles.FigureDir); returns
    True when a figure failed. run_dir: where summary.json is (the operating point of older
    files); skip: figure names not to draw."""
    figs, failed = build_figures(h5, run_dir, skip)
    return out.save_all(figs, note) or failed


def parse_args(argv):
    p = argparse.ArgumentParser(prog="plot_run.py",
                                description="Plot the drill-string scenes of RUN_DIR into RUN_DIR/plots/.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="drillsim output directory")
    p.add_argument("--format", choices=("png", "pdf"), default="png", help="file format (png)")
    p.add_argument("--show", action="store_true", help="also open the figures in a window")
    return p.parse_args(argv)


def open_run(path, prog):
    """The open HDF5 file at path, or None after an error message (missing, not HDF5)."""
    if not os.path.isfile(path):
        msg = "error: %s not found" % path
        if os.path.isfile(path + ".tmp"):
            msg += " (%s.tmp exists: the run is still going or was killed before closing)" % path
        sys.stderr.write("%s: %s\n" % (prog, msg))
        return None
    try:
        is_h5 = h5py.is_hdf5(path)
    except OSError:
        is_h5 = False
    if not is_h5:
        sys.stderr.write("%s: error: %s is not an HDF5 file\n" % (prog, path))
        return None
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        sys.stderr.write("%s: error: cannot open %s as HDF5: %s\n" % (prog, path, exc))
        return None


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    path = find_h5(args.run_dir)
    setup_matplotlib(args.show)
    h5 = open_run(path, "plot_run.py")
    if h5 is None:
        return 2
    with h5:
        if not any(name in h5 for name, _ in SCENES):
            note("no drill-string scene in %s (scenes: %s); analysis/plot.py draws every scene"
                 % (path, ", ".join(scene_names(h5)) or "none"))
            return 0
        return write_and_print(write_figures, h5, args.run_dir, args.format, args.show, note, DPI)


if __name__ == "__main__":
    sys.exit(main())
