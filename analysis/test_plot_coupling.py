#!/usr/bin/python3
"""Self-test for analysis/plot_coupling.py (unittest only).

Builds synthetic run files in the layout the coupling scenes write (torque_curve, force_map,
bit_compare, map_resolution), runs plot_coupling.py on them with /usr/bin/python3 and checks
the figures and the exit codes.

Run:  /usr/bin/python3 analysis/test_plot_coupling.py
"""

import json
import os
import shutil
import subprocess
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "plot_coupling.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def put(g, name, data, unit):
    d = g.create_dataset(name, data=np.asarray(data, dtype=np.float64))
    d.attrs["unit"] = unit
    d.attrs["doc"] = "synthetic " + name
    return d


def put_strings(g, name, items):
    g.create_dataset(name, data=np.array(items, dtype=h5py.string_dtype()))


def write_torque_curve(f):
    g = f.create_group("torque_curve")
    g.attrs["law"] = "map (test bit)"
    rpm = np.linspace(20, 200, 10)
    wob = np.array([50e3, 100e3])
    T = np.outer(wob, 1.0 / (1 + rpm / 60.0)) * 0.1
    put(g, "rpm", rpm, "rev/min")
    put(g, "wob_N", wob, "N")
    put(g, "tob_N_m", T, "N m")
    S = -np.outer(wob, 1.0 / (1 + rpm / 60.0) ** 2) * 0.1 / 60.0 * 60 / (2 * np.pi)
    put(g, "slope_N_m_s_rad", S, "N m s/rad")
    put(g, "slope_fd_N_m_s_rad", S * (1 + 1e-9), "N m s/rad")
    r = g.create_group("rop")
    put(r, "rop_m_h", [10.0], "m/h")
    put(r, "tob_N_m", T[:1] * 0.5, "N m")
    put(r, "slope_N_m_s_rad", S[:1] * 2, "N m s/rad")
    e = g.create_group("es")
    put(e, "rpm", [60.0, 120.0], "rev/min")
    d = np.linspace(1e-3, 2e-2, 5)
    put(e, "doc_m", d, "m")
    put(e, "E_Pa", np.full((2, 5), 100e6), "Pa")
    put(e, "S_Pa", np.array([[80e6] * 5, [120e6] * 5]), "Pa")
    put(e, "reference_E_Pa", np.full((2, 5), 100e6), "Pa")
    put(e, "reference_S_Pa", np.array([[80e6] * 5, [120e6] * 5]), "Pa")


def write_force_map(f):
    g = f.create_group("force_map")
    g.attrs["runner"] = "analytic"
    v = np.array([0.0, 0.5, 1.0, 2.0])
    d = np.array([0.5e-3, 1e-3, 2e-3])
    put(g, "speed_m_s", v, "m/s")
    put(g, "doc_m", d, "m")
    put(g, "wear_m", [0.0, 1e-3], "m")
    for k in range(2):
        s = g.create_group("wear_%d" % k)
        put(s, "ft_N_m", np.outer(np.ones(4), 1e8 * d) + 6e4 * k, "N/m")
        put(s, "fn_N_m", np.outer(1 + v, 8e7 * d) + 6e4 * k, "N/m")


def write_bit_compare(f, with_time=True):
    g = f.create_group("bit_compare")
    g.attrs["common_rpm"] = 60.0
    g.attrs["common_wob_N"] = 100e3
    rpm = np.linspace(20, 200, 5)
    wob = np.linspace(20e3, 200e3, 4)
    put(g, "rpm", rpm, "rev/min")
    put(g, "wob_N", wob, "N")
    cols = ["slope_at_point_N_m_s", "slope_min_N_m_s", "slope_max_N_m_s", "stable_fraction", "stable_area_rpm_N",
            "growth_rate_at_point_1_s", "hfto_amplitude_rpm", "dominant_frequency_Hz", "stick_fraction",
            "tob_at_point_N_m", "wall_s"]
    put(g, "table", np.arange(22, dtype=float).reshape(2, 11), "-")
    put_strings(g, "columns", cols)
    put_strings(g, "labels", ["sharp", "dull"])
    for i, lab in enumerate(["sharp", "dull"]):
        b = g.create_group("bits/" + lab)
        G = np.subtract.outer(wob / 1e3, rpm) * (1 + i)
        put(b, "max_growth_rate_1_s", G, "1/s")
        put(b, "torque_slope_N_m_s", -np.ones((4, 5)), "N m s/rad")
        if with_time:
            t = np.linspace(0, 1, 200)
            put(b, "time/t_s", t, "s")
            put(b, "time/bit_rpm", 60 + np.sin(60 * t) * t, "rev/min")


def write_resolution(f):
    g = f.create_group("map_resolution")
    cols = ["speed_nodes", "doc_nodes", "points", "slope_max_rel_err", "slope_rms_rel_err", "boundary_max_err_rpm",
            "boundary_mean_err_rpm", "growth_max_err_1_s", "growth_max_rel_err", "build_s", "analysis_s"]
    n = np.array([3, 5, 9, 17])
    t = np.column_stack([n, n, n * n, 1.0 / n ** 2, 0.5 / n ** 2, 10.0 / n ** 2, 5.0 / n ** 2, 1.0 / n, 0.1 / n,
                         1e-3 * n, 0.1 * n])
    put(g, "table", t, "-")
    put_strings(g, "columns", cols)


class PlotCouplingTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="test_plot_coupling_")

    def tearDown(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def make_run(self, name, writers, status="complete"):
        run = os.path.join(self.dir, name)
        os.makedirs(run)
        with h5py.File(os.path.join(run, name + ".h5"), "w") as f:
            f.attrs["status"] = status
            for w in writers:
                w(f)
        with open(os.path.join(run, "summary.json"), "w") as s:
            json.dump({"h5_file": name + ".h5", "status": status}, s)
        return run

    def run_script(self, *args):
        return subprocess.run([PYTHON, SCRIPT] + list(args), capture_output=True, text=True, timeout=120)

    def check_png(self, path):
        self.assertTrue(os.path.exists(path), path)
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), PNG_MAGIC)

    def test_every_figure(self):
        run = self.make_run("all", [write_torque_curve, write_force_map, write_bit_compare, write_resolution])
        r = self.run_script(run)
        self.assertEqual(r.returncode, 0, r.stderr)
        names = ["bit_torque_curve", "es_diagram", "force_map", "bit_compare", "map_resolution"]
        printed = r.stdout.split()
        for n in names:
            p = os.path.join(run, "plots", n + ".png")
            self.check_png(p)
            self.assertIn(p, printed)

    def test_pdf_and_incomplete_run(self):
        run = self.make_run("part", [write_torque_curve], status="interrupted")
        r = self.run_script(run, "--format", "pdf")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(run, "plots", "bit_torque_curve.pdf")))
        self.assertFalse(os.path.exists(os.path.join(run, "plots", "force_map.pdf")))

    def test_bit_compare_without_time_runs(self):
        run = self.make_run("notime", [lambda f: write_bit_compare(f, with_time=False)])
        r = self.run_script(run)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.check_png(os.path.join(run, "plots", "bit_compare.png"))

    def test_nothing_to_plot(self):
        run = self.make_run("empty", [])
        r = self.run_script(run)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.strip(), "")

    def test_broken_group_is_reported_and_others_drawn(self):
        def broken(f):
            g = f.create_group("map_resolution")
            put(g, "table", np.ones((2, 3)), "-")
            put_strings(g, "columns", ["a", "b", "c"])
        run = self.make_run("broken", [broken, write_force_map])
        r = self.run_script(run)
        self.assertEqual(r.returncode, 1)
        self.assertIn("map_resolution failed", r.stderr)
        self.check_png(os.path.join(run, "plots", "force_map.png"))

    def test_missing_or_bad_file(self):
        self.assertEqual(self.run_script(os.path.join(self.dir, "nope")).returncode, 2)
        bad = os.path.join(self.dir, "bad")
        os.makedirs(bad)
        with open(os.path.join(bad, "x.h5"), "w") as f:
            f.write("not hdf5")
        r = self.run_script(bad)
        self.assertEqual(r.returncode, 2)
        self.assertIn("not an HDF5 file", r.stderr)
        self.assertEqual(self.run_script().returncode, 2)


if __name__ == "__main__":
    unittest.main()
