#!/usr/bin/python3
"""Self-test for analysis/steady_cut_table.py (unittest only).

A synthetic 200 mm dem_cut run whose forces are AR(1) noise about constant means: the error of an
L-long cut must follow the AR(1) closed form sd_x sqrt(2 tau_int / n_L) and fall as L^-1/2
beyond the correlation length; stretch means, cost rows and the plot are exercised.

Run:  /usr/bin/python3 analysis/test_steady_cut_table.py
"""

import io
import os
import shutil
import sys
import tempfile
import unittest
from contextlib import redirect_stdout

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import steady_cut_table as sct  # noqa: E402

PHI, SD_E, DS = 0.9, 40e3, 1e-5  # AR(1) coefficient, innovation sd [N/m], sample spacing [m]


def table(g, name, names, data):
    d = g.create_dataset(name, data=np.asarray(data, dtype=float))
    d.attrs["columns"] = np.array(names, dtype=object)


def make_run(d, seed=3):
    os.makedirs(d, exist_ok=True)
    rng = np.random.default_rng(seed)
    n = 20000
    x = np.arange(n) * DS
    def ar1():
        e = rng.normal(0.0, SD_E, n)
        a = np.zeros(n)
        for k in range(1, n):
            a[k] = PHI * a[k - 1] + e[k]
        return a
    fn, ft = 5e5 + ar1(), 8e5 + ar1()
    with h5py.File(os.path.join(d, "run.h5"), "w") as f:
        g = f.create_group("dem_cut")
        cols = ["time_s", "travel_m", "tip_x_m", "tip_y_m", "depth_m", "ft_N_m", "fn_N_m", "particles"]
        table(g, "series", cols, np.column_stack([x / 0.6, x, x, 0 * x, 1.5e-3 + 0 * x, ft, fn, 300 + 0 * x]))
        g["steady/window_start_m"] = 0.0
        g["steady/window_end_m"] = x[-1]
        for k, v in dict(drift_fn_relative=0.01, drift_fn_z=0.5, drift_ft_relative=-0.01, drift_ft_z=-0.4,
                         stationary=1, correlation_length_m=0.2e-3).items():
            g["stationarity/" + k] = v
        for k, v in dict(recycled_tiles=50, ribbons=5, particles_start=300, particles_end=302, particles_max=360,
                         mass_balance_kg=1e-17, bulk_bonds_per_m=1800.0, join_bonds_per_m=1700.0).items():
            g["domain/" + k] = v
        g["domain/tile_join_x_m"] = np.arange(0.01, 0.2, 0.004)
        g["domain/join_generated"] = (np.arange(len(np.arange(0.01, 0.2, 0.004))) % 12 == 0).astype(float)
        for k, v in dict(removed_particles=900, removed_clusters=850, removed_mass_kg=0.6).items():
            g["cuttings/" + k] = v
        px = np.linspace(0, x[-1], 200)
        g["cost/progress_travel_m"] = px
        g["cost/progress_wall_s"] = px * 1e4  # 10 s per mm
        g["cost/progress_particle_steps"] = px * 1e10
        g["cost/progress_particles"] = 300 + 0 * px


class SteadyCutTable(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp()
        make_run(self.tmp)

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def test_error_follows_ar1_and_half_power(self):
        r = sct.load(self.tmp)
        w = sct.window(r)
        rows = sct.error_vs_length(w, [1e-3, 2e-3, 5e-3, 10e-3, 20e-3])
        self.assertEqual([q[0] for q in rows], [1e-3, 2e-3, 5e-3, 10e-3, 20e-3])
        tau = (1 + PHI) / (2 * (1 - PHI))
        sd_x = SD_E / np.sqrt(1 - PHI ** 2)
        for L, nb, efn, eft in rows:
            expect = sd_x * np.sqrt(2 * tau / (L / DS)) / 5e5
            # sd of nb block means has a relative sampling error of ~1/sqrt(2(nb-1)): 3 of them
            tol = 3.0 / np.sqrt(2 * (nb - 1))
            self.assertLess(abs(efn / expect - 1), tol, "L %g: %g vs %g" % (L, efn, expect))
        # beyond the correlation length (0.19 mm) the slope is -1/2 (1 mm -> 10 mm: 30 and 3 blocks... use 1 -> 5)
        slope = np.log(rows[2][2] / rows[0][2]) / np.log(5.0)
        self.assertLess(abs(slope + 0.5), 0.2)

    def test_tables_and_plot(self):
        png = os.path.join(self.tmp, "plots", "steady.png")
        out = io.StringIO()
        with redirect_stdout(out):
            rc = sct.main([self.tmp, "--stretch", "20", "--plot", png])
        self.assertEqual(rc, 0)
        text = out.getvalue()
        self.assertIn("| stationary (abs z <= 2) | yes |", text)
        self.assertIn("| tiles / ribbons | 50 / 5 |", text)
        self.assertIn("Means over consecutive 20 mm stretches", text)
        # 10 s per mm and 1e7 particle-steps per mm in every stretch, no spread
        self.assertIn("| 20 | 10.00 | 1e+07 | 300 |", text)
        self.assertIn("| spread (max/min - 1) | 0 % | 0 % | |", text)
        self.assertTrue(os.path.getsize(png) > 10000)

    def test_not_a_dem_cut_run(self):
        d = os.path.join(self.tmp, "other")
        os.makedirs(d)
        with h5py.File(os.path.join(d, "x.h5"), "w") as f:
            f["string_time/x"] = 1.0
        with self.assertRaises(SystemExit):
            sct.load(d)


if __name__ == "__main__":
    unittest.main()
