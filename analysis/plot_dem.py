#!/usr/bin/python3
"""Plot the DEM lab tests of one drillsim run (scenes dem_ucs, dem_biaxial and dem_brazilian).

usage: /usr/bin/python3 analysis/plot_dem.py RUN_DIR [--format png|pdf] [--out DIR] [--show]

Reads the run's HDF5 file (named by RUN_DIR/summary.json "h5_file"; else the only *.h5 in
RUN_DIR) and, for each scene group present, writes into RUN_DIR/plots/ (or --out):
  <scene>_stress_strain   deviatoric stress q = sigma1 - sigma3 vs axial strain, peaks marked
                          (dem_brazilian: 2F/(pi D t) vs platen approach / D; no _volumetric)
                          (dem_ucs: with the secant E50 and tangent moduli)
  <scene>_volumetric      volumetric and lateral strain vs axial strain
  <scene>_broken_bonds    bonds broken in tension and in shear vs axial strain
  <scene>_breaks_map      where the bonds broke (tension / shear), one panel per test
  dem_biaxial_mohr        Mohr circles at the peaks with the fitted Mohr-Coulomb envelope
Prints the path of every file written.  Conventions as in the output: compression and
shortening positive, volumetric strain negative = dilation.

Exit codes: 0 all plots written (or nothing to plot), 1 a plot failed on unexpected data (the
others are still written), 2 no HDF5 file or a bad command line.
"""

import argparse
import math
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter used
    sys.stderr.write("plot_dem.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib
from runfiles import find_h5, write_and_print

DPI = 150
SCENES = ("dem_ucs", "dem_biaxial", "dem_brazilian")
plt = None


def setup_matplotlib(show=False):
    global plt
    if plt is None:
        if not show:
            matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
        plt = pyplot
    return plt


def note(msg):
    sys.stderr.write("plot_dem.py: " + msg + "\n")


def to_str(v):
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace")
    return str(v)


class Series:
    """The per-test series table with its columns by name."""

    def __init__(self, dset):
        self.data = np.asarray(dset[()], dtype=float)
        if self.data.ndim != 2:
            raise ValueError("%s is not a 2-D table" % dset.name)
        cols = dset.attrs.get("columns")
        if cols is None:
            raise ValueError("%s has no 'columns' attribute" % dset.name)
        self.cols = [to_str(c) for c in np.asarray(cols).reshape(-1)]

    def __getitem__(self, name):
        if name not in self.cols:
            raise KeyError("column %r missing (have %s)" % (name, ", ".join(self.cols)))
        return self.data[:, self.cols.index(name)]


def scalar(g, path, default=float("nan")):
    try:
        return float(np.asarray(g[path][()]).reshape(-1)[0])
    except (KeyError, IndexError, ValueError, TypeError):
        return default


def tests_of(scene_group):
    """[(name, group, sigma3)] of the tests in index order."""
    out = []
    for name in scene_group:
        if name.startswith("test_") and isinstance(scene_group[name], h5py.Group):
            g = scene_group[name]
            if "series" in g:
                out.append((int(name[5:]), name, g, scalar(g, "results/confining_pressure_Pa", 0.0)))
    return [(n, g, s3) for _, n, g, s3 in sorted(out)]


def label(s3):
    return "UCS" if s3 == 0 else "σ3 = %g MPa" % (s3 / 1e6)




def plot_stress_strain(scene, tests, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for name, g, s3 in tests:
        s = Series(g["series"])
        ea, q = s["axial_strain"], s["deviatoric_stress_Pa"] / 1e6
        line, = ax.plot(ea * 1e3, q, label=label(s3))
        if len(q):
            k = int(np.argmax(q))
            ax.plot(ea[k] * 1e3, q[k], "o", color=line.get_color())
        if scene == "dem_ucs":
            for key, style, text in (("youngs_modulus_secant_Pa", ":", "E50"), ("youngs_modulus_tangent_Pa", "--", "E tangent")):
                e = scalar(g, "results/" + key)
                if math.isfinite(e) and len(q):
                    x = np.array([0.0, ea[int(np.argmax(q))]])
                    ax.plot(x * 1e3, e * x / 1e6, style, color="grey", lw=1,
                            label="%s = %.1f GPa" % (text, e / 1e9))
    ax.set_xlabel("axial strain [‰]")
    ax.set_ylabel("deviatoric stress σ1 − σ3 [MPa]")
    ax.set_title("%s: stress–strain" % scene)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return out.save(fig, scene + "_stress_strain")


def plot_volumetric(scene, tests, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for name, g, s3 in tests:
        s = Series(g["series"])
        ea = s["axial_strain"] * 1e3
        line, = ax.plot(ea, s["volumetric_strain"] * 1e3, label=label(s3) + " volumetric")
        ax.plot(ea, s["lateral_strain"] * 1e3, "--", color=line.get_color(), lw=1, label=label(s3) + " lateral")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("axial strain [‰]")
    ax.set_ylabel("strain [‰] (compression +, dilation −)")
    ax.set_title("%s: volumetric (area) and lateral strain" % scene)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return out.save(fig, scene + "_volumetric")


def plot_broken_bonds(scene, tests, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for name, g, s3 in tests:
        s = Series(g["series"])
        ea = s["axial_strain"] * 1e3
        line, = ax.plot(ea, s["broken_tension"], label=label(s3) + " tension")
        ax.plot(ea, s["broken_shear"], "--", color=line.get_color(), label=label(s3) + " shear")
    ax.set_xlabel("axial strain [‰]")
    ax.set_ylabel("broken bonds")
    ax.set_title("%s: bond breaks" % scene)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return out.save(fig, scene + "_broken_bonds")


def plot_breaks_map(scene, tests, out):
    """Where the bonds broke (tension / shear), one panel per test: the crack pattern."""
    tests = [(n, g, s3) for n, g, s3 in tests if "breaks" in g]
    if not tests:
        note("%s: no breaks datasets, no crack map" % scene)
        return None
    fig, axes = plt.subplots(1, len(tests), figsize=(2.6 * len(tests) + 0.6, 4.8), squeeze=False)
    for ax, (name, g, s3) in zip(axes[0], tests):
        b = np.asarray(g["breaks"][()], dtype=float).reshape(-1, 6)
        for mode, color, text in ((1, "tab:red", "tension"), (2, "tab:blue", "shear")):
            m = b[:, 3] == mode
            ax.plot(b[m, 1] * 1e3, b[m, 2] * 1e3, ".", ms=3, color=color, label="%s (%d)" % (text, m.sum()))
        ax.set_aspect("equal")
        ax.set_title(label(s3), fontsize=9)
        ax.set_xlabel("x [mm]", labelpad=1)
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, frameon=False)
    axes[0][0].set_ylabel("y [mm]")
    fig.suptitle("%s: bond breaks at the end of each test" % scene, fontsize=10)
    return out.save(fig, scene + "_breaks_map")


def plot_brazilian(scene, tests, out):
    """dem_brazilian: sigma_t = 2F/(pi D t) against the platen strain (approach / D), peak marked."""
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for name, g, s3 in tests:
        s = Series(g["series"])
        e, st = s["axial_strain"], s["tensile_stress_Pa"] / 1e6
        ax.plot(e * 1e3, st, label="Brazilian")
        if len(st):
            k = int(np.argmax(st))
            ax.plot(e[k] * 1e3, st[k], "o", label="σ_t = %.1f MPa" % st[k])
    ax.set_xlabel("platen approach / D [‰]")
    ax.set_ylabel("2F/(πDt) [MPa]")
    ax.set_title("%s: splitting tensile stress" % scene)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return out.save(fig, scene + "_stress_strain")


def plot_mohr(g, out):
    mc = g["mohr_coulomb"]
    s3 = np.asarray(mc["sigma3_Pa"][()], dtype=float).reshape(-1) / 1e6
    s1 = np.asarray(mc["sigma1_peak_Pa"][()], dtype=float).reshape(-1) / 1e6
    if s3.size == 0:
        note("dem_biaxial: no completed test, no Mohr circles")
        return None
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    t = np.linspace(0.0, math.pi, 200)
    for a, b in zip(s3, s1):
        c, r = 0.5 * (a + b), 0.5 * (b - a)
        ax.plot(c + r * np.cos(t), r * np.sin(t), label=label(a * 1e6))
    coh, phi = scalar(mc, "cohesion_Pa") / 1e6, scalar(mc, "friction_angle_deg")
    res = scalar(mc, "residual_rms_Pa") / 1e6
    if math.isfinite(coh) and math.isfinite(phi):
        sig = np.linspace(0.0, s1.max() * 1.05, 50)
        ax.plot(sig, coh + sig * math.tan(math.radians(phi)), "k--",
                label="c = %.1f MPa, φ = %.1f°, rms %.2g MPa" % (coh, phi, res))
    ax.set_xlabel("normal stress σ [MPa]")
    ax.set_ylabel("shear stress τ [MPa]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_ylim(bottom=0.0)
    ax.set_title("dem_biaxial: Mohr circles at the peak and Mohr–Coulomb envelope")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return out.save(fig, "dem_biaxial_mohr")


def write_figures(h5, out, run_dir=None):
    """Draw the DEM lab figures of an open file into out (a runfiles.FigureDir); returns True when a
    figure failed.
    (run_dir: where the file is; not needed here.)"""
    global plt
    import matplotlib.pyplot as plt  # the caller (main, or plot.py) has chosen the backend
    failed = False
    present = [s for s in SCENES if s in h5]
    if not present:
        note("%s has no DEM lab scene (%s)" % (h5.filename, ", ".join(SCENES)))
    for scene in present:
        tests = tests_of(h5[scene])
        plots = [plot_stress_strain, plot_volumetric, plot_broken_bonds, plot_breaks_map]
        if scene == "dem_brazilian":
            plots = [plot_brazilian, plot_broken_bonds, plot_breaks_map]
        for fn in plots:
            try:
                fn(scene, tests, out)
            except (KeyError, ValueError, IndexError) as e:
                note("%s: %s failed: %s" % (scene, fn.__name__, e))
                failed = True
        if scene == "dem_biaxial" and "mohr_coulomb" in h5[scene]:
            try:
                plot_mohr(h5[scene], out)
            except (KeyError, ValueError, IndexError) as e:
                note("dem_biaxial: plot_mohr failed: %s" % e)
                failed = True
    return failed


def main(argv=None):
    p = argparse.ArgumentParser(description="Plot the DEM lab tests of a drillsim run.")
    p.add_argument("run_dir")
    p.add_argument("--format", default="png", choices=["png", "pdf"])
    p.add_argument("--out", default=None, help="directory for the figures (default RUN_DIR/plots)")
    p.add_argument("--show", action="store_true", help="also show the figures")
    try:
        a = p.parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    h5 = find_h5(a.run_dir)
    if h5 is None:
        note("no HDF5 file in %s" % a.run_dir)
        return 2
    setup_matplotlib(a.show)
    try:
        f = h5py.File(h5, "r")
    except OSError as e:
        note("%s is not an HDF5 file: %s" % (h5, e))
        return 2
    with f:
        return write_and_print(write_figures, f, a.run_dir, a.format, a.show, note, DPI, a.out)


if __name__ == "__main__":
    sys.exit(main())
