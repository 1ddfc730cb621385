#!/usr/bin/env python3
"""Self-test of analysis/cosim_accuracy_table.py on synthetic cosim runs with known window means:
the per-run metrics (window, depth weighting, CPU share), the ensemble means and standard errors,
the differences to each axis' reference with their SE and z (unpaired and paired), the map row,
runs left out and the exit codes (run with /usr/bin/python3)."""
import contextlib
import io
import json
import math
import os
import sys
import tempfile
import unittest

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import cosim_accuracy_table as cat  # noqa: E402

COLS = ["t_s", "omega_top_rad_s", "omega_bit_rad_s", "omega_bit_mean_rad_s", "tob_applied_N_m",
        "wob_applied_N", "tob_cutters_N_m", "wob_cutters_N", "doc_m", "top_torque_N_m", "v_bit_m_s",
        "work_string_J", "work_cutters_J"]


CASE = """scene = "cosim"
[cosim]
live_cutters = 1
[specimen]
width_m = 0.010
height_m = 0.004
seed = 42
"""


def write_run(d, h, K, tob_kNm, rpm, rpm_amp, doc_mm, factor=None, scheme="hold", status="complete",
              n=40, skip_n=10, wall_ms=2.0, cpu=None, energy=0.01, extra="", grains=150):
    """A cosim run of n intervals of h: the first skip_n intervals (t <= skip_n h) carry other
    values (the window must leave them out); after them TOB = tob_kNm, the interval-mean bit
    speed = rpm, the end-of-interval speed alternates rpm +- rpm_amp, and cutter k cuts
    doc_mm[k] per revolution (its depth doc_share_k x doc_mm[k])."""
    os.makedirs(d)
    t = h * np.arange(1, n + 1)
    s = np.zeros((n, len(COLS)))
    s[:, 0] = t
    w = rpm / cat.RPM
    amp = rpm_amp / cat.RPM
    # +-amp in the pattern + - - +, orthogonal to a constant and a line over whole periods, on a
    # ramp the detrending removes
    s[:, 2] = w + 0.3 * (t - t[-1] / 2) / t[-1] + amp * np.tile([1.0, -1.0, -1.0, 1.0], n // 4)
    s[:, 3] = w
    s[:, 6] = tob_kNm * 1e3
    s[:skip_n, 2] = 3 * w
    s[:skip_n, 3] = 3 * w
    s[:skip_n, 6] = 50e3
    share = np.linspace(0.3, 0.9, K)
    wobw = np.linspace(0.01, 0.05, K)
    depth = np.tile(share * np.asarray(doc_mm, dtype=float) * 1e-3, (n, 1))
    depth[:skip_n] *= 4.0
    over = "specimen.seed=1\n" + ("" if factor is None else "dem.time_step_factor=%g\n" % factor) + extra
    with h5py.File(os.path.join(d, "cosim_quick.h5"), "w") as f:
        ds = f.create_dataset("cosim/series", data=s)
        ds.attrs["columns"] = np.array(COLS, dtype=h5py.string_dtype())
        f["cosim/cutters/mean_depth_m"] = depth
        f["cosim/cutters/doc_share"] = share
        f["cosim/cutters/wob_weight_m"] = wobw
        f["case/overrides"] = over
        f["case/text"] = CASE
        f["cosim/cutters/describe"] = np.array(["DEM cutter: %d grains, dt 1.1e-08 s" % (grains + k) for k in range(K)],
                                               dtype=h5py.string_dtype())
    summ = {"status": status, "h5_file": "cosim_quick.h5",
            "cosim": {"coupling_interval_s": h, "cutters": K, "scheme": scheme, "intervals": n,
                      "simulated_s": n * h, "wall_s_per_simulated_ms": wall_ms,
                      "energy_balance_rel_error": energy}}
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(summ, f)
    if cpu is not None:
        with open(d + ".cpu", "w") as f:
            f.write("%g %g %g\n" % cpu)
    return share, wobw


def se(v):
    v = np.asarray(v, float)
    return np.std(v, ddof=1) / math.sqrt(v.size)


# Per configuration and seed: TOB [kN m], bit speed [rpm], bit-speed amplitude [rpm], depth [mm/rev].
H = 1e-4
STUDY = {
    "base": dict(h=H, K=1, seeds={1: (9.0, 100.0, 1.0, 2.0), 2: (10.0, 99.0, 1.5, 2.2), 3: (11.5, 98.5, 2.0, 2.1)}),
    "h_5e-5": dict(h=5e-5, K=1, seeds={1: (9.5, 100.5, 0.8, 2.0), 2: (10.2, 99.5, 1.2, 2.3),
                                       3: (10.9, 99.0, 1.1, 2.0)}),
    "K_3": dict(h=H, K=3, seeds={1: (8.1, 101.0, 0.5, 1.9), 2: (8.9, 100.2, 0.6, 2.0), 3: (8.4, 100.8, 0.4, 2.0),
                                 4: (8.6, 100.1, 0.5, 2.1)}),
    "dt_0.1": dict(h=H, K=1, factor=0.1, seeds={1: (9.3, 99.9, 1.2, 2.1), 2: (10.4, 99.2, 1.6, 2.2)}),
    "block_18x6": dict(h=H, K=1, extra="specimen.width_m=0.012\nspecimen.width_m=0.018\nspecimen.height_m=0.006\n",
                       seeds={1: (9.6, 99.1, 1.0, 2.0), 2: (9.8, 99.4, 1.1, 2.0), 3: (10.6, 99.2, 1.3, 2.0)}),
    "extrap": dict(h=H, K=1, scheme="extrapolate", seeds={1: (9.9, 99.0, 3.0, 2.0), 2: (10.1, 98.0, 4.0, 2.0)}),
}
N, SKIP = 44, 12


class StudyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = cls.tmp.name
        for name, c in STUDY.items():
            for seed, (tob, rpm, amp, doc) in c["seeds"].items():
                write_run(os.path.join(cls.dir, name, "seed%d" % seed), c["h"], c["K"], tob, rpm, amp, [doc] * c["K"],
                          factor=c.get("factor"), scheme=c.get("scheme", "hold"), n=N, skip_n=SKIP,
                          extra=c.get("extra", ""),
                          wall_ms=2.0 * c["K"], cpu=(3.0 * c["K"], 0.5, 10.0))
        # an interrupted run is left out
        write_run(os.path.join(cls.dir, "base", "seed9"), H, 1, 99.0, 1.0, 1.0, [1.0], status="interrupted")
        os.makedirs(os.path.join(cls.dir, "map"))
        with open(os.path.join(cls.dir, "map", "summary.json"), "w") as f:
            json.dump({"string_stability": {"point": {"tob_N_m": 8600.0, "rpm": 100.0}}}, f)
        # the window starts after SKIP intervals of the base's h (the h_5e-5 runs keep 30 intervals)
        cls.skip_s = SKIP * H
        cls.configs, cls.left_out = cat.load_study(cls.dir, cls.skip_s)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_run_metrics_window_and_weights(self):
        d = os.path.join(self.dir, "single")
        share, wobw = write_run(d, H, 3, 9.0, 100.0, 2.0, [1.0, 2.0, 4.0], n=N, skip_n=SKIP, wall_ms=5.0,
                                cpu=(6.0, 1.0, 25.0))
        r = cat.run_metrics(d, SKIP * H)
        self.assertAlmostEqual(r["tob"], 9.0, places=9)
        self.assertAlmostEqual(r["rpm"], 100.0, places=9)
        # +-2 rpm about the ramp over the 32 window samples (whole periods): sd (n-2) = 2 sqrt(32/30)
        self.assertAlmostEqual(r["rpm_sd"], 2.0 * math.sqrt(32 / 30), places=9)
        self.assertAlmostEqual(r["doc"], float(np.dot(wobw, [1.0, 2.0, 4.0]) / wobw.sum()), places=9)
        self.assertEqual(r["riding"], 0.0)
        # riding: 8 of the 32 window intervals at a depth per revolution below 0.25 mm
        d2 = os.path.join(self.dir, "riding")
        write_run(d2, H, 1, 9.0, 100.0, 2.0, [1.0], n=N, skip_n=SKIP)
        with h5py.File(os.path.join(d2, "cosim_quick.h5"), "a") as f:
            dep = f["cosim/cutters/mean_depth_m"][()]
            dep[SKIP + 4:SKIP + 12] = 0.2e-3 * f["cosim/cutters/doc_share"][()]
            f["cosim/cutters/mean_depth_m"][...] = dep
        self.assertAlmostEqual(cat.run_metrics(d2, SKIP * H)["riding"], 25.0, places=9)
        # CPU of the loop: 7 s of CPU over 25 s of wall, the loop 5 s/ms x 4.4 ms = 22 s of it
        self.assertAlmostEqual(r["cpu_ms"], 7.0 * 22.0 / 25.0 / 4.4, places=9)
        self.assertEqual(r["factor"], cat.DEFAULT_FACTOR)
        self.assertEqual(r["block"], (10.0, 4.0))
        self.assertEqual((r["grains"], r["dt_ns"]), (151.0, 11.0))
        os.remove(d + ".cpu")
        self.assertIsNone(cat.run_metrics(d, SKIP * H)["cpu_ms"])
        self.assertIsNone(cat.run_metrics(d, N * H))  # nothing left in the window

    def test_ensemble(self):
        m, s, n = cat.ensemble([1.0, 2.0, 3.0, 4.0])
        self.assertEqual((m, n), (2.5, 4))
        self.assertAlmostEqual(s, math.sqrt(5.0 / 3.0) / 2.0, places=12)
        self.assertTrue(math.isnan(cat.ensemble([3.0])[1]))

    def test_loaded_and_left_out(self):
        self.assertEqual(sorted(self.configs), sorted(STUDY))
        self.assertEqual(self.left_out, ["base/seed9"])
        self.assertEqual(sorted(self.configs["K_3"]), [1, 2, 3, 4])
        self.assertEqual(self.configs["dt_0.1"][1]["factor"], 0.1)
        # the last override wins over the case text and earlier overrides
        self.assertEqual(self.configs["block_18x6"][1]["block"], (18.0, 6.0))

    def test_references_one_choice_at_a_time(self):
        pairs, base, refs, order = cat.reference(self.configs)
        self.assertEqual(order, ["base", "h_5e-5", "K_3", "dt_0.1", "block_18x6", "extrap"])
        self.assertEqual(base, "base")
        self.assertEqual(refs, {"h": "h_5e-5", "K": "K_3", "factor": "dt_0.1", "block": "block_18x6"})
        self.assertEqual(pairs, [("base", "h_5e-5", "h"), ("base", "K_3", "K"), ("base", "dt_0.1", "factor"),
                                 ("base", "block_18x6", "block"), ("extrap", "base", "other")])

    def check_tables(self, paired):
        _, _, _, res = cat.tables(self.configs, self.left_out, cat.load_map(self.dir), paired=paired,
                                  skip_s=self.skip_s)
        for name, c in STUDY.items():
            row = res["configs"][name]
            for k, key in enumerate(("tob", "rpm", "rpm_sd", "doc")):
                v = [x[k] for x in c["seeds"].values()]
                if key == "rpm_sd":  # +-amp about the ramp over the window's samples
                    nw = N - int(round(self.skip_s / c["h"]))
                    v = [a * math.sqrt(nw / (nw - 2)) for a in v]
                self.assertAlmostEqual(row[key][0], np.mean(v), places=9, msg=(name, key))
                self.assertAlmostEqual(row[key][1], se(v), places=9, msg=(name, key))
            self.assertAlmostEqual(row["wall_ms"][0], 2.0 * c["K"], places=12)
        errs = {(e["config"], e["against"]): e for e in res["errors"]}
        for (n, ref) in (("base", "h_5e-5"), ("base", "K_3"), ("base", "dt_0.1"), ("base", "block_18x6"),
                         ("extrap", "base")):
            a, b = STUDY[n]["seeds"], STUDY[ref]["seeds"]
            if paired:
                dv = [a[s][0] - b[s][0] for s in sorted(set(a) & set(b))]
                d, s = np.mean(dv), se(dv)
            else:
                va, vb = [x[0] for x in a.values()], [x[0] for x in b.values()]
                d, s = np.mean(va) - np.mean(vb), math.hypot(se(va), se(vb))
            e = errs[(n, ref)]["tob"]
            self.assertAlmostEqual(e[0], d, places=9, msg=(n, ref))
            self.assertAlmostEqual(e[1], s, places=9, msg=(n, ref))
            self.assertAlmostEqual(e[2], d / s, places=9, msg=(n, ref))
        # CPU per simulated ms (4.4 ms): base 3.5 s CPU x (loop 2 s/ms x 4.4 ms / 10 s wall); K_3's
        # loop (6 s/ms x 4.4 ms) exceeds its 10 s wall, so all its 9.5 s count
        self.assertAlmostEqual(res["configs"]["base"]["cpu_ms"][0], 3.5 * 0.88 / 4.4, places=9)
        self.assertAlmostEqual(errs[("base", "K_3")]["cost_ratio"], (3.5 * 0.88 / 4.4) / (9.5 / 4.4), places=9)
        # the map row against the largest K: 8.6 kN m and 100 rpm against K_3's mean, K_3's SE
        k3 = [x[0] for x in STUDY["K_3"]["seeds"].values()]
        d, s, z = res["map"]["d_tob"]
        self.assertAlmostEqual(d, 8.6 - np.mean(k3), places=9)
        self.assertAlmostEqual(s, se(k3), places=9)
        self.assertAlmostEqual(z, d / s, places=9)
        self.assertEqual(res["map"]["against"], "K_3")

    def test_unpaired(self):
        self.check_tables(False)

    def test_paired(self):
        self.check_tables(True)

    def test_fmt(self):
        self.assertEqual(cat.fmt(9.8765, 0.0432), "9.877 ± 0.043")
        self.assertEqual(cat.fmt(101.3, 2.4), "101.3 ± 2.4")
        self.assertEqual(cat.fmt(5.0, float("nan")), "5")

    def test_main_prints_markdown_and_exit_codes(self):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            rc = cat.main([self.dir, "--skip-s", str(self.skip_s)])
        self.assertEqual(rc, 0)
        text = out.getvalue()
        self.assertIn("| `base` | 0.0001 | 1 | 10 × 4 (150) | 0.2 (11.00) | 3 |", text)
        self.assertIn("| map law | `K_3` |", text)
        self.assertIn("Left out (missing, incomplete or failed): base/seed9.", text)
        with tempfile.TemporaryDirectory() as empty, contextlib.redirect_stderr(io.StringIO()):
            self.assertEqual(cat.main([empty]), 2)
            self.assertEqual(cat.main([os.path.join(empty, "absent")]), 2)
            self.assertEqual(cat.main([self.dir, "--map-against", "nonesuch"]), 2)


if __name__ == "__main__":
    unittest.main()
