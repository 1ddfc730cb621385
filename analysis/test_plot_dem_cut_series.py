#!/usr/bin/python3
"""Self-test for analysis/plot_dem_cut_series.py (unittest only).

Builds a synthetic run directory in the layout drillsim writes for dem_cut_series (points and
means tables, per-group trends, per-point series and fields), runs the script on it with
/usr/bin/python3 and checks the figures and the exit codes.

Run:  /usr/bin/python3 analysis/test_plot_dem_cut_series.py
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
SCRIPT = os.path.join(HERE, "plot_dem_cut_series.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
POINT_COLS = ["group", "rpm", "replicate", "speed_m_s", "target_force_N_m", "depth_m", "depth_se_m", "ft_N_m",
              "ft_se_N_m", "fn_N_m", "fn_se_N_m", "aggressiveness", "aggressiveness_se", "specific_energy_Pa",
              "specific_energy_se_Pa", "drilling_strength_Pa", "drilling_strength_se_Pa", "window_samples", "usable",
              "settled", "broken_tension", "broken_shear", "chips", "done", "wall_s"]
MEAN_COLS = ["group", "rpm", "n", "fn_N_m", "fn_se_N_m", "ft_N_m", "ft_se_N_m", "aggressiveness",
             "aggressiveness_se", "depth_m", "depth_se_m", "fn_spread_se_N_m", "ft_spread_se_N_m"]


def table(g, name, cols, rows):
    d = g.create_dataset(name, data=np.asarray(rows, dtype=float))
    d.attrs["columns"] = np.array(cols, dtype=h5py.string_dtype())
    return d


def make_run(d, fields=True):
    os.makedirs(d, exist_ok=True)
    rpms = [30.0, 60.0, 90.0]
    with h5py.File(os.path.join(d, "series.h5"), "w") as f:
        g = f.create_group("dem_cut_series")
        g.attrs["figure"] = "Fig. 9 (synthetic)"
        prow, mrow = [], []
        for grp in range(2):
            for r in rpms:
                fn = 3e5 * (1 + grp * 0.004 * (r - 60))
                ft = 2.5e5
                row = dict.fromkeys(POINT_COLS, 0.0)
                row.update(group=grp, rpm=r, speed_m_s=r / 60 * 0.2 * np.pi, depth_m=1.5e-3, ft_N_m=ft,
                           ft_se_N_m=1e4, fn_N_m=fn, fn_se_N_m=1e4, aggressiveness=ft / fn,
                           aggressiveness_se=0.02, done=1.0, usable=1.0, settled=1.0)
                prow.append([row[c] for c in POINT_COLS])
                mrow.append([grp, r, 1, fn, 1e4, ft, 1e4, ft / fn, 0.02, 1.5e-3, 1e-5, np.nan, np.nan])
        table(g, "points", POINT_COLS, prow)
        table(g, "means", MEAN_COLS, mrow)
        for grp in range(2):
            tg = g.create_group("trends/group_%02d" % grp)
            tg.attrs["rate_model"] = "none" if grp == 0 else "C"
            tg.attrs["variant"] = "chamfered"
            tg.attrs["target_force_N_m"] = 0.0
            for q in ("fn_N_m", "ft_N_m", "aggressiveness", "depth_m"):
                qg = tg.create_group(q)
                qg["z"] = 0.5 if grp == 0 else 4.0
                qg["verdict"] = "no trend" if grp == 0 else "rises"
        for k in range(6):
            pg = g.create_group("point_%02d" % k)
            x = np.linspace(0, 8e-3, 50)
            table(pg, "series", ["time_s", "travel_m", "depth_m", "ft_N_m", "fn_N_m", "target_N_m"],
                  np.column_stack([x / 0.6, x, np.full_like(x, 1.5e-3), 2.5e5 + 0 * x, 3e5 + 0 * x, 0 * x]))
            pg["window_start_m"] = 2e-3
            pg["window_end_m"] = 8e-3
            if fields:
                fg = pg.create_group("fields")
                fg["x_m"] = np.linspace(-3e-3, 5e-3, 8)
                fg["y_m"] = np.linspace(-3e-3, 3e-3, 6)
                v = np.outer(np.linspace(1, 2, 6), np.linspace(1, 2, 8))
                fg["normal_force_N"] = 1e3 * v
                fg["relative_velocity_m_s"] = 0.1 * v
                vs = -1e6 * v
                vs[0, 0] = np.nan
                fg["volumetric_stress_Pa"] = vs
                fg["cutter_x_m"] = np.array([0.0, 1e-3, 2e-3])
                fg["cutter_y_m"] = np.array([0.0, 1e-3, 3e-3])
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"h5_file": "series.h5", "status": "complete"}, f)


def run(*args):
    return subprocess.run([PYTHON, SCRIPT] + list(args), capture_output=True, text=True)


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == PNG_MAGIC


class PlotDemCutSeries(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp()

    def tearDown(self):
        shutil.rmtree(self.tmp)

    def test_all_three_figures(self):
        d = os.path.join(self.tmp, "run")
        make_run(d)
        r = run(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        for name in ("trends", "forces", "fields"):
            p = os.path.join(d, "plots", "dem_cut_series_%s.png" % name)
            self.assertTrue(os.path.exists(p), name)
            self.assertTrue(is_png(p), name)
            self.assertIn(p, r.stdout)

    def test_without_fields(self):
        d = os.path.join(self.tmp, "nofields")
        make_run(d, fields=False)
        r = run(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "dem_cut_series_fields.png")))
        self.assertTrue(os.path.exists(os.path.join(d, "plots", "dem_cut_series_trends.png")))

    def test_missing_h5_and_wrong_scene(self):
        r = run(os.path.join(self.tmp, "nothing"))
        self.assertEqual(r.returncode, 2)
        d = os.path.join(self.tmp, "other")
        os.makedirs(d)
        with h5py.File(os.path.join(d, "x.h5"), "w") as f:
            f.create_group("dem_cut")
        r = run(d)
        self.assertEqual(r.returncode, 2)
        self.assertIn("dem_cut_series", r.stderr)


if __name__ == "__main__":
    unittest.main()
