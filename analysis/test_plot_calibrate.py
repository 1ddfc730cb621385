"""Self-test of analysis/plot_calibrate.py through `plot.py` on a synthetic dem_calibrate run:
the figure is written, the best point is the search's (not the lowest misfit of a sensitivity
point), and a history whose columns do not fit the targets fails (exit 1) without a figure."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import plot_calibrate  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def make_run(d, columns_ok=True):
    os.makedirs(d)
    targets = [{"name": "cohesion_Pa", "target": 18.5e6, "tolerance": 2.8e6},
               {"name": "triaxial_peak_Pa", "confinement_Pa": 1e7, "target": 1.27e8, "tolerance": 1e7},
               {"name": "friction_angle_deg", "target": 40.3, "tolerance": 3.0}]
    X = np.array([[0.7, 5e7], [0.6, 8e7], [0.62, 8.1e7], [0.55, 8.1e7]])
    A = np.array([[13e6, 1e6, 150e6, 12e6, 49.6, 2.8, 30.0, 2],
                  [20e6, 1e6, 140e6, 5e6, 43.0, 1.5, 2.0, 2],
                  [21e6, 1e6, 143e6, 5e6, 41.4, 1.6, 1.1, 2],
                  [19e6, 1e6, 130e6, 5e6, 40.0, 1.6, 0.4, 2]])
    if not columns_ok:
        A = A[:, :6]
    with h5py.File(os.path.join(d, "run.h5"), "w") as f:
        g = f.create_group("dem_calibrate")
        g.create_dataset("history/parameters", data=X)
        g.create_dataset("history/achieved", data=A)
        g.create_dataset("history/stages", data="design,optimizer,optimizer,sensitivity")
        g.create_dataset("best/parameters", data=X[2])
        f.attrs["scenes"] = "dem_calibrate"
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump({"status": "complete", "h5_file": "run.h5", "scenes": ["dem_calibrate"],
                   "dem_calibrate": {"targets": targets}}, f)


def run(d):
    return subprocess.run([sys.executable, os.path.join(HERE, "plot.py"), d], capture_output=True, text=True)


class PlotCalibrate(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp()

    def test_history_figure(self):
        d = os.path.join(self.tmp, "ok")
        make_run(d)
        r = run(d)
        self.assertEqual(r.returncode, 0, r.stderr)
        path = os.path.join(d, "plots", "dem_calibrate_history.png")
        with open(path, "rb") as f:
            self.assertEqual(f.read(8), PNG_MAGIC)
        self.assertGreater(os.path.getsize(path), 5000)

    def test_best_is_the_search_best(self):
        d = os.path.join(self.tmp, "best")
        make_run(d)
        with h5py.File(os.path.join(d, "run.h5"), "r") as f:
            self.assertEqual(plot_calibrate.best_row(f["dem_calibrate"]), 2)  # not row 3, the lowest J

    def test_units_and_labels(self):
        self.assertEqual(plot_calibrate.scale_of("cohesion_Pa", 18.5e6), (1e-6, "MPa"))
        self.assertEqual(plot_calibrate.scale_of("youngs_modulus_Pa", 5e10), (1e-9, "GPa"))
        self.assertEqual(plot_calibrate.scale_of("friction_angle_deg", 40.0), (1.0, "deg"))
        self.assertEqual(plot_calibrate.label_of({"name": "triaxial_peak_Pa", "confinement_Pa": 1e7}),
                         "triaxial peak σ1 at σ3 = 10 MPa")

    def test_columns_that_do_not_fit_fail(self):
        d = os.path.join(self.tmp, "bad")
        make_run(d, columns_ok=False)
        r = run(d)
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertIn("columns", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "dem_calibrate_history.png")))


if __name__ == "__main__":
    unittest.main()
