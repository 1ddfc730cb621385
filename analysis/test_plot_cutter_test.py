#!/usr/bin/python3
"""Self-test for analysis/plot_cutter_test.py (unittest only).

Builds synthetic HDF5 files in the layout drillsim's cutter_test scene writes, runs
plot_cutter_test.py on them with /usr/bin/python3 through subprocess and checks the output.

Run:  /usr/bin/python3 analysis/test_plot_cutter_test.py
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "plot_cutter_test.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
ALL_PLOTS = ["cutter_forces", "cutter_rate", "cutter_regression", "cutter_noise"]


def put(g, name, data, unit):
    d = g.create_dataset(name, data=np.asarray(data, dtype=np.float64))
    d.attrs["unit"] = unit
    d.attrs["doc"] = "synthetic " + name
    return d


def write_test(root, k, rpm, ds=150e6, se=120e6, tone=False):
    g = root.create_group("test_%02d" % k)
    g.attrs["label"] = "%g rpm" % rpm
    fs, revs = 100.0, 5.0
    n = int(revs * 60.0 / rpm * fs) + 1
    t = np.arange(n) / fs
    rev = t * rpm / 60.0
    aoc = 1e-6 * (2.0 + 0.8 * rev)
    rng = np.random.default_rng(k)
    s = g.create_group("series")
    put(s, "time_s", t, "s")
    put(s, "revolution", rev, "rev")
    put(s, "aoc_m2", aoc, "m2")
    for name, k_ in (("fn", ds), ("ft", se), ("fr", 0.1 * ds)):
        put(s, name + "_N", k_ * aoc, "N")
        put(s, name + "_raw_N", k_ * aoc + 20 * rng.standard_normal(n), "N")
    b = g.create_group("blocks")
    A = 1e-6 * (2.0 + 0.8 * (np.arange(4) + 1.5))
    put(b, "aoc_m2", A, "m2")
    put(b, "fn_N", ds * A, "N")
    put(b, "ft_N", se * A, "N")
    f = g.create_group("fit")
    put(f, "drilling_strength_Pa", ds, "Pa")
    put(f, "specific_energy_Pa", se, "Pa")
    put(f, "fn_intercept_N", 0.0, "N")
    put(f, "ft_intercept_N", 0.0, "N")
    nz = g.create_group("noise/fn")
    fr = np.linspace(0, 50, 65)
    psd = np.full_like(fr, 8e2)
    if tone:
        psd[40] *= 30
    floor = np.where(fr >= 10, 8e2, np.nan)
    put(nz, "frequency_Hz", fr, "Hz")
    put(nz, "psd_N2_Hz", psd, "N2/Hz")
    put(nz, "floor_N2_Hz", floor, "N2/Hz")
    put(nz, "p_value", 0.4, "-")
    put(nz, "threshold_dB", 6.0, "dB")
    put(nz, "peak_to_floor_dB", 10 * math.log10(30) if tone else 2.0, "dB")
    put(nz, "peak_frequency_Hz", fr[40], "Hz")
    nz.create_dataset("tone", data=np.int64(1 if tone else 0))
    put(g, "rpm_measured", rpm, "rev/min")
    put(g, "rpm_nominal", rpm, "rev/min")


def write_file(path, status="complete", rpms=(30, 60, 120), rate_fit=True):
    with h5py.File(path, "w") as f:
        f.attrs["status"] = status
        root = f.create_group("cutter_test")
        o = root.create_group("options")
        o.create_dataset("drop_revolutions", data=np.int64(1))
        put(o, "confidence", 0.95, "-")
        ds = [150e6 * (1 + 0.25 * (r / 60 - 1)) for r in rpms]
        for k, r in enumerate(rpms):
            write_test(root, k, r, ds=ds[k], tone=(k == 1))
        rate = root.create_group("rate")
        put(rate, "rpm", rpms, "rev/min")
        put(rate, "drilling_strength_Pa", ds, "Pa")
        put(rate, "drilling_strength_ci_Pa", [1e6] * len(rpms), "Pa")
        put(rate, "specific_energy_Pa", [120e6] * len(rpms), "Pa")
        put(rate, "specific_energy_ci_Pa", [1e6] * len(rpms), "Pa")
        put(rate, "aggressiveness", [120e6 / d for d in ds], "-")
        put(rate, "aggressiveness_ci", [0.01] * len(rpms), "-")
        if rate_fit:
            for q, b, a in (("drilling_strength", 0.625e6, 112.5e6), ("specific_energy", 0.0, 120e6),
                            ("aggressiveness", -0.003, 0.95)):
                g = rate.create_group("fit/" + q)
                put(g, "linear_slope", b, "")
                put(g, "linear_intercept", a, "")
                put(g, "linear_slope_ci", abs(b) * 0.1 + 1e-9, "")
                put(g, "log_slope", 40 * b, "")
                put(g, "log_intercept", a - 100 * b, "")
                put(g, "log_slope_ci", abs(b) * 4 + 1e-9, "")


def run_plot(run_dir, *extra):
    env = dict(os.environ, MPLBACKEND="")
    env.pop("DISPLAY", None)
    env["MPLCONFIGDIR"] = os.path.join(run_dir, ".mplconfig")
    return subprocess.run([PYTHON, SCRIPT, run_dir] + list(extra), capture_output=True,
                          text=True, timeout=300, env=env)


class PlotCutterTestTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_cutter_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_dir(self, name):
        d = os.path.join(self.tmp, name)
        os.makedirs(d)
        return d

    def assert_plots(self, run_dir, names, proc, fmt="png"):
        printed = set(proc.stdout.split())
        for n in names:
            p = os.path.join(run_dir, "plots", "%s.%s" % (n, fmt))
            self.assertTrue(os.path.isfile(p), "missing %s\nstderr:\n%s" % (p, proc.stderr))
            self.assertGreater(os.path.getsize(p), 1000, "%s is (nearly) empty" % p)
            with open(p, "rb") as fh:
                head = fh.read(8)
            self.assertTrue(head == PNG_MAGIC if fmt == "png" else head.startswith(b"%PDF"), p)
            self.assertIn(p, printed, "%s written but its path was not printed" % p)

    def test_full_file_through_summary_json(self):
        d = self.run_dir("full")
        write_file(os.path.join(d, "case.h5"))
        with open(os.path.join(d, "summary.json"), "w") as fh:
            json.dump({"status": "complete", "h5_file": "case.h5"}, fh)
        with open(os.path.join(d, "other.h5"), "w") as fh:  # must not be picked
            fh.write("x")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_plots(d, ALL_PLOTS, proc)
        self.assertEqual(len(proc.stdout.split()), len(ALL_PLOTS), proc.stdout)
        self.assertNotIn("Traceback", proc.stderr)

    def test_single_test_without_rate_fit_pdf(self):
        d = self.run_dir("single")
        write_file(os.path.join(d, "drillsim.h5"), rpms=(60,), rate_fit=False)
        proc = run_plot(d, "--format", "pdf")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_plots(d, ALL_PLOTS, proc, fmt="pdf")

    def test_no_cutter_test_group(self):
        d = self.run_dir("other_scene")
        with h5py.File(os.path.join(d, "drillsim.h5"), "w") as f:
            f.attrs["status"] = "complete"
            f.create_group("string_time")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("/cutter_test absent", proc.stderr)
        self.assertEqual(proc.stdout.strip(), "")

    def test_hollow_groups(self):
        d = self.run_dir("hollow")
        with h5py.File(os.path.join(d, "drillsim.h5"), "w") as f:
            f.attrs["status"] = "failed"
            f.create_group("cutter_test/test_00/series")
            f.create_group("cutter_test/rate")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertIn("absent", proc.stderr)

    def test_missing_and_garbage_exit_2(self):
        d = self.run_dir("empty")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("not found", proc.stderr)
        g = self.run_dir("garbage")
        with open(os.path.join(g, "drillsim.h5"), "w") as fh:
            fh.write("this is not HDF5\n")
        proc = run_plot(g)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("not an HDF5 file", proc.stderr)
        self.assertEqual(run_plot(os.path.join(self.tmp, "nope")).returncode, 2)

    def test_incomplete_status_in_every_title(self):
        d = self.run_dir("titles")
        path = os.path.join(d, "drillsim.h5")
        write_file(path, status="interrupted")
        sys.dont_write_bytecode = True  # no __pycache__ left in analysis/
        sys.path.insert(0, HERE)
        try:
            import plot_cutter_test
        finally:
            sys.path.remove(HERE)
        plot_cutter_test.setup_matplotlib(show=False)
        with h5py.File(path, "r") as f:
            figs, failed = plot_cutter_test.build_figures(f)
        self.assertFalse(failed)
        self.assertEqual(sorted(n for n, _ in figs), sorted(ALL_PLOTS))
        for name, fig in figs:
            self.assertIn("(incomplete run: interrupted)", fig._suptitle.get_text(), name)
            plot_cutter_test.plt.close(fig)


if __name__ == "__main__":
    unittest.main(verbosity=2)
