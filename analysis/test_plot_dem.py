#!/usr/bin/python3
"""Self-test for analysis/plot_dem.py (unittest only).

Builds synthetic run directories in the layout drillsim writes for dem_ucs and dem_biaxial,
runs plot_dem.py on them with /usr/bin/python3 and checks the figures and exit codes.

Run:  /usr/bin/python3 analysis/test_plot_dem.py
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
SCRIPT = os.path.join(HERE, "plot_dem.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
COLUMNS = ["step", "time_s", "axial_strain", "lateral_strain", "volumetric_strain", "axial_stress_Pa",
           "deviatoric_stress_Pa", "bottom_stress_Pa", "top_stress_Pa", "width_m", "height_m",
           "broken_tension", "broken_shear", "kinetic_J", "elastic_J"]


def put(g, name, value, unit):
    d = g.create_dataset(name, data=np.asarray(value, dtype=float))
    d.attrs["unit"] = unit
    return d


def write_test(g, s3, peak, e=60e9, n=200):
    ea = np.linspace(0.0, 1.4 * peak / e, n)
    q = np.where(ea <= peak / e, e * ea, peak - 3 * e * (ea - peak / e))
    data = np.zeros((n, len(COLUMNS)))
    col = COLUMNS.index
    data[:, col("axial_strain")] = ea
    data[:, col("lateral_strain")] = -0.25 * ea - np.maximum(0, ea - 0.8 * peak / e) * 2
    data[:, col("volumetric_strain")] = ea + data[:, col("lateral_strain")]
    data[:, col("deviatoric_stress_Pa")] = q
    data[:, col("axial_stress_Pa")] = q + s3
    data[:, col("broken_tension")] = np.cumsum(ea > 0.7 * peak / e)
    data[:, col("broken_shear")] = np.cumsum(ea > 0.9 * peak / e)
    d = g.create_dataset("series", data=data)
    d.attrs["columns"] = np.array(COLUMNS, dtype=h5py.string_dtype())
    d.attrs["units"] = np.array(["-"] * len(COLUMNS), dtype=h5py.string_dtype())
    rng = np.random.default_rng(1)
    br = np.zeros((50, 6))
    br[:, 1:3] = rng.uniform(0, 0.01, (50, 2))
    br[:, 3] = rng.integers(1, 3, 50)
    g.create_dataset("breaks", data=br)
    r = g.create_group("results")
    put(r, "confining_pressure_Pa", s3, "Pa")
    put(r, "youngs_modulus_secant_Pa", e, "Pa")
    put(r, "youngs_modulus_tangent_Pa", e, "Pa")
    return q.max() + s3


def make_run(d, scene, pressures, h5_name="case.h5", mohr=True):
    os.makedirs(d, exist_ok=True)
    with h5py.File(os.path.join(d, h5_name), "w") as f:
        g = f.create_group(scene)
        s1 = [write_test(g.create_group("test_%d" % k), p, 100e6 + 3 * p) for k, p in enumerate(pressures)]
        if scene == "dem_biaxial" and mohr:
            m = g.create_group("mohr_coulomb")
            put(m, "sigma3_Pa", pressures, "Pa")
            put(m, "sigma1_peak_Pa", s1, "Pa")
            put(m, "cohesion_Pa", 100e6 / (2 * 3 ** 0.5), "Pa")
            put(m, "friction_angle_deg", 30.0, "deg")
            put(m, "residual_rms_Pa", 0.0, "Pa")
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"status": "complete", "h5_file": h5_name}, f)


def run(*args):
    return subprocess.run([PYTHON, SCRIPT] + list(args), capture_output=True, text=True)


class PlotDemTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_dem_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def check_png(self, path):
        self.assertTrue(os.path.exists(path), path)
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), PNG_MAGIC)
        self.assertGreater(os.path.getsize(path), 5000)

    def test_ucs(self):
        d = os.path.join(self.tmp, "ucs")
        make_run(d, "dem_ucs", [0.0])
        r = run(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("stress_strain", "volumetric", "broken_bonds", "breaks_map"):
            self.check_png(os.path.join(d, "plots", "dem_ucs_%s.png" % name))
        self.assertEqual(len(r.stdout.split()), 4)

    def test_brazilian(self):
        d = os.path.join(self.tmp, "bz")
        os.makedirs(d)
        cols = ["axial_strain", "tensile_stress_Pa", "broken_tension", "broken_shear"]
        e = np.linspace(0.0, 0.004, 100)
        data = np.stack([e, np.where(e < 0.003, 1e10 * e, 3e7 - 3e10 * (e - 0.003)), np.cumsum(e > 0.002),
                         np.cumsum(e > 0.0028)], axis=1)
        with h5py.File(os.path.join(d, "case.h5"), "w") as f:
            g = f.create_group("dem_brazilian").create_group("test_0")
            ds = g.create_dataset("series", data=data)
            ds.attrs["columns"] = np.array(cols, dtype=h5py.string_dtype())
            br = np.zeros((20, 6))
            br[:, 1:3] = np.random.default_rng(2).uniform(0, 0.01, (20, 2))
            br[:, 3] = 1
            g.create_dataset("breaks", data=br)
        with open(os.path.join(d, "summary.json"), "w") as f:
            json.dump({"status": "complete", "h5_file": "case.h5"}, f)
        r = run(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("stress_strain", "broken_bonds", "breaks_map"):
            self.check_png(os.path.join(d, "plots", "dem_brazilian_%s.png" % name))
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "dem_brazilian_volumetric.png")))

    def test_biaxial_with_mohr(self):
        d = os.path.join(self.tmp, "bx")
        make_run(d, "dem_biaxial", [0.0, 5e6, 10e6, 20e6])
        out = os.path.join(self.tmp, "figs")
        r = run(d, "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("stress_strain", "volumetric", "broken_bonds", "breaks_map", "mohr"):
            self.check_png(os.path.join(out, "dem_biaxial_%s.png" % name))

    def test_pdf_and_summary_naming(self):
        d = os.path.join(self.tmp, "pdf")
        make_run(d, "dem_ucs", [0.0], h5_name="other_name.h5")
        r = run(d, "--format", "pdf")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(d, "plots", "dem_ucs_stress_strain.pdf"), "rb") as f:
            self.assertEqual(f.read(4), b"%PDF")

    def test_missing_file_and_bad_data(self):
        r = run(os.path.join(self.tmp, "nothing"))
        self.assertEqual(r.returncode, 2)
        d = os.path.join(self.tmp, "bad")
        make_run(d, "dem_ucs", [0.0])
        with h5py.File(os.path.join(d, "case.h5"), "a") as f:
            del f["dem_ucs/test_0/series"].attrs["columns"]
        r = run(d)
        self.assertEqual(r.returncode, 1)
        self.assertIn("columns", r.stderr)

    def test_no_dem_scene(self):
        d = os.path.join(self.tmp, "other")
        os.makedirs(d)
        with h5py.File(os.path.join(d, "x.h5"), "w") as f:
            f.create_group("string_modes")
        r = run(d)
        self.assertEqual(r.returncode, 0)
        self.assertIn("no DEM lab scene", r.stderr)


if __name__ == "__main__":
    unittest.main()
