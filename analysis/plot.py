#!/usr/bin/python3
"""Draw every figure of one drillsim run.

usage: /usr/bin/python3 analysis/plot.py RUN_DIR [--format png|pdf] [--show]

Finds the run's HDF5 file (RUN_DIR/summary.json "h5_file"), the scenes in it (root attribute
"scenes", else its top-level groups), and draws all their figures into RUN_DIR/plots/ through the
per-scene modules of analysis/ (plot_run, plot_coupling, plot_dem, plot_dem_cut,
plot_cut_snapshots, plot_dem_cut_series, plot_cutter_test); each figure's title starts with the
case (its title, else its file name). Prints the path of every file written on stdout; notes go
to stderr.

Exit codes: 0 figures written; 1 a figure failed (the others are still written) or the file has
nothing to draw; 2 no run file in RUN_DIR, a file that is not HDF5, or a bad command line.
"""

import argparse
import importlib
import os
import sys

try:
    import h5py
except ImportError:  # pragma: no cover - depends on the interpreter used
    sys.stderr.write("plot.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

import matplotlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runfiles import FigureDir, case_title, find_h5, scene_names, show_figures  # noqa: E402

# (module, the scenes it draws), in drawing order.
MODULES = (("plot_run", ("string_modes", "string_stability", "string_time")),
           ("plot_coupling", ("torque_curve", "bit_compare", "force_map", "map_resolution")),
           ("plot_dem", ("dem_ucs", "dem_biaxial", "dem_brazilian")),
           ("plot_dem_cut", ("dem_cut",)),
           ("plot_cut_snapshots", ("dem_cut",)),
           ("plot_dem_cut_series", ("dem_cut_series",)),
           ("plot_cutter_test", ("cutter_test",)),
           ("plot_cosim", ("cosim",)),
           ("plot_calibrate", ("dem_calibrate",)))


def note(msg):
    sys.stderr.write("plot.py: " + msg + "\n")


def open_run(run_dir):
    """(open file, path) of the run, or (None, message)."""
    path = find_h5(run_dir)
    if path is None:
        why = "not a directory" if not os.path.isdir(run_dir) else "no summary.json naming an existing h5_file, " \
              "and not exactly one *.h5"
        return None, "no drillsim run file in %s (%s)" % (run_dir, why)
    try:
        ok = h5py.is_hdf5(path)
    except OSError:
        ok = False
    if not ok:
        return None, "%s is not an HDF5 file" % path
    try:
        return h5py.File(path, "r"), path
    except OSError as e:
        return None, "cannot open %s: %s" % (path, e)


def draw(h5, run_dir, out):
    """Every module's figures of the scenes in h5; returns True when one failed."""
    scenes = scene_names(h5)
    present = [s for s in scenes if s in h5]
    for s in scenes:
        if s not in h5:
            note("scene %s has no group in %s (the run ended before it): no figures" % (s, h5.filename))
    known = {s for _, names in MODULES for s in names}
    for s in present:
        if s not in known:
            note("no figures for scene %s" % s)
    failed = False
    for name, names in MODULES:
        if not any(s in present for s in names):
            continue
        extra = {}
        if name == "plot_run" and "torque_curve" in present:
            extra["skip"] = ("torque_curve",)  # the same law: bit_torque_curve of the torque_curve scene
        before = len(out.paths)
        try:
            failed |= bool(importlib.import_module(name).write_figures(h5, out, run_dir=run_dir, **extra))
        except Exception as e:  # noqa: BLE001 - one module's failure leaves the others' figures
            note("%s failed: %s: %s" % (name, type(e).__name__, e))
            failed = True
        for p in out.paths[before:]:
            print(p, flush=True)
    return failed


def main(argv=None):
    p = argparse.ArgumentParser(prog="plot.py", description="Draw every figure of a drillsim run into RUN_DIR/plots/.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="drillsim output directory")
    p.add_argument("--format", choices=("png", "pdf"), default="png", help="file format of the figures (png)")
    p.add_argument("--show", action="store_true", help="also open the figures in windows")
    try:
        a = p.parse_args(sys.argv[1:] if argv is None else argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    h5, path = open_run(a.run_dir)
    if h5 is None:
        note("error: " + path)
        return 2
    if not a.show:
        matplotlib.use("Agg")
    with h5:
        out = FigureDir(os.path.join(a.run_dir, "plots"), a.format, case_title(h5, a.run_dir), show=a.show)
        failed = draw(h5, a.run_dir, out)
        scenes = scene_names(h5)
    if not out.paths:
        note("no figure drawn from %s (scenes: %s)" % (path, ", ".join(scenes) or "none"))
        return 1
    if a.show:
        show_figures(note)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
