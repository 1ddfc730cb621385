#!/usr/bin/python3
"""Self-test for analysis/plot_run.py (unittest only).

Builds synthetic drillsim.h5 files in the layout the drillsim CLI writes, runs
plot_run.py on them with /usr/bin/python3 through subprocess and checks the output.

Run:  /usr/bin/python3 analysis/test_plot_run.py
"""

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
SCRIPT = os.path.join(HERE, "plot_run.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

ALL_PLOTS = ["modes", "mode_shapes", "torque_curve", "campbell", "stability_map", "p_unstable", "stability_point",
             "time_series", "time_zoom", "torque_time", "spectrogram", "spectrum"]
TIME_PLOTS = ["time_series", "time_zoom", "torque_time", "spectrogram", "spectrum"]


# ---------------------------------------------------------------------------------------
# Synthetic file in the drillsim layout


def put(g, name, data, unit, fixed_len_unit=False):
    """A float64 dataset with a "unit" attribute (vlen string, or fixed-length bytes)."""
    d = g.create_dataset(name, data=np.asarray(data, dtype=np.float64))
    if fixed_len_unit:
        d.attrs["unit"] = np.bytes_(unit.encode("utf-8"))  # fixed-length string attribute
    else:
        d.attrs["unit"] = unit  # h5py writes a variable-length UTF-8 string
    d.attrs["doc"] = "synthetic " + name
    return d


def write_string_modes(f, axial=True, shapes=True):
    L, nodes, m = 2000.0, 41, 40
    z = np.linspace(0.0, L, nodes)
    g = f.create_group("string_modes")
    put(g, "z_m", z, "m")
    zf = z[1:]  # top node clamped
    families = [("torsion", 3200.0, m)] + ([("axial", 5100.0, 35)] if axial else [])
    for kind, c, mk in families:
        s = g.create_group(kind)
        k = np.arange(1, mk + 1)
        put(s, "frequency_Hz", (2 * k - 1) * c / (4 * L), "Hz", fixed_len_unit=(kind == "axial"))
        if shapes:
            phi = np.sin(np.outer(zf, (2 * k - 1) * math.pi / (2 * L))) * (0.5 + k)
            put(s, "shapes", phi, "1")
        put(s, "bit_amplitude", np.ones(mk) / k, "1")
        put(s, "z_m", zf, "m")


def write_campbell(g, rpm, wob_N=150e3, modes=10):
    """/string_stability/campbell: mode j at 0.25 (2j - 1) Hz stiffening slightly with rpm; the first
    unstable below ~147 rpm, the others damped more with frequency; mode 9 absent above 180 rpm."""
    c = g.create_group("campbell")
    k = np.arange(1, modes + 1)
    fr = np.outer(1.0 + 1e-4 * rpm, 0.25 * (2 * k - 1))
    gr = -0.05 * k[None, :] - 0.001 * rpm[:, None]
    gr[:, 0] = 0.35 - 0.004 * (rpm - 60.0)
    fr[rpm > 180.0, 8] = np.nan
    gr[rpm > 180.0, 8] = np.nan
    put(c, "rpm", rpm, "rev/min")
    put(c, "wob_N", wob_N, "N")
    put(c, "frequency_Hz", fr, "Hz")
    put(c, "growth_rate_1_s", gr, "1/s")
    return c


def write_string_stability(f, single_wob=False, point=True, campbell=True):
    g = f.create_group("string_stability")
    rpm = np.linspace(20.0, 200.0, 30)
    omega = rpm * 2 * math.pi / 60
    wob = np.array([50e3, 100e3, 150e3, 200e3])
    tc = g.create_group("torque_curve")
    put(tc, "rpm", rpm, "rpm")
    put(tc, "wob_N", wob, "N")
    mu = 0.3 + 0.4 * np.exp(-omega / 4.0)
    tob = np.outer(wob, mu) * 0.1  # N m
    put(tc, "tob_N_m", tob, "N m")
    put(tc, "slope_N_m_s_rad", np.gradient(tob, omega, axis=1), "N m s/rad")
    put(tc, "doc_m", np.outer(wob / 1e8, 1.0 / (1.0 + omega)), "m")

    if campbell:
        write_campbell(g, rpm)

    mp = g.create_group("map")
    w_map = np.array([120e3]) if single_wob else np.linspace(20e3, 250e3, 20)
    R, W = np.meshgrid(rpm, w_map)
    growth = 0.5 * (W / 1e5) - 0.02 * R
    put(mp, "rpm", rpm, "rpm")
    put(mp, "wob_N", w_map, "N")
    put(mp, "max_growth_rate_1_s", growth, "1/s")
    put(mp, "frequency_Hz", 0.2 + 0.001 * R + 0.0 * W, "Hz")
    put(mp, "hohl_max_growth_1_s", growth + 0.3, "1/s")
    if not single_wob:
        # p_unstable of a slope error: a normal cdf of the growth over its spread
        put(mp, "p_unstable", 0.5 * (1 + np.tanh(growth / 0.5)), "-")
        mp.attrs["error_model"] = "linear"

    if point:
        pt = g.create_group("point")
        pt.attrs["rpm"] = 60.0
        pt.attrs["wob_N"] = 150e3
        k = np.arange(1, 11)
        fr = 0.25 * (2 * k - 1)
        gr = np.r_[0.35, -0.05 * k[1:]]
        lam = np.concatenate([gr + 2j * math.pi * fr, gr - 2j * math.pi * fr, [-40.0, -80.0]])
        d = put(pt, "eigenvalues", np.column_stack([lam.real, lam.imag]), "1/s")
        d.attrs["layout"] = "complex as (n, 2): [re, im]"
        md = pt.create_group("modes")
        put(md, "frequency_Hz", fr, "Hz")
        put(md, "growth_rate_1_s", gr, "1/s")
        put(md, "hohl_growth_rate_1_s", gr + 0.03, "1/s")
        put(md, "damping_ratio", -gr / (2 * math.pi * fr), "1")
        put(md, "bit_amplitude", 1.0 / k, "1")


def write_string_time(f, v_bit=True, varying_wob=False, metrics=True):
    g = f.create_group("string_time")
    dt, T, f0 = 0.01, 60.0, 0.4
    t = np.arange(0.0, T, dt)
    omega_top = np.full_like(t, 60 * 2 * math.pi / 60)
    grow = np.minimum(np.exp(0.08 * t) * 0.05, 1.0)
    omega_bit = np.maximum(omega_top * (1 + 1.5 * grow * np.sin(2 * math.pi * f0 * t)), 0.0)
    tob = 8000.0 + 3000.0 * grow * np.cos(2 * math.pi * f0 * t)
    wob = 120e3 + (20e3 * np.sin(0.1 * t) if varying_wob else 0.0 * t)
    doc = 2e-3 * (1 + 0.5 * grow * np.sin(2 * math.pi * f0 * t))
    cols = ["t_s", "omega_top_rad_s", "omega_bit_rad_s", "tob_N_m", "wob_N", "doc_m", "top_torque_N_m"]
    units = ["s", "rad/s", "rad/s", "N m", "N", "m", "N m"]
    data = [t, omega_top, omega_bit, tob, wob, doc, 8500.0 + 50.0 * np.sin(0.4 * t)]
    if v_bit:
        cols.append("v_bit_m_s")
        units.append("m/s")
        data.append(0.005 + 0.001 * np.sin(2 * math.pi * f0 * t))
    d = g.create_dataset("series", data=np.column_stack(data), maxshape=(None, len(cols)),
                         chunks=(1024, len(cols)))
    d.attrs["unit"] = "per column: see 'units'"
    # one list as fixed-length byte strings, the other as variable-length strings
    d.attrs["columns"] = np.array([c.encode() for c in cols], dtype="S")
    d.attrs.create("units", units, dtype=h5py.string_dtype("utf-8"))

    sp = g.create_group("spectrum")
    win = t >= 20.0
    x = omega_bit[win] - omega_bit[win].mean()
    amp = 2.0 * np.abs(np.fft.rfft(x)) / x.size
    put(sp, "frequency_Hz", np.fft.rfftfreq(x.size, dt), "Hz")
    put(sp, "amplitude_rad_s", amp, "rad/s")

    if metrics:
        mt = g.create_group("metrics")
        put(mt, "dominant_frequency_Hz", f0, "Hz")
        put(mt, "amplitude_rad_s", float(amp.max()), "rad/s")
        put(mt, "stick_fraction", float(np.mean(omega_bit[win] <= 1e-9)), "1")
        put(mt, "growth_rate_fit_1_s", 0.079, "1/s")
        put(mt, "growth_rate_predicted_1_s", 0.08, "1/s")
        put(mt, "metrics_start_s", 20.0, "s")


def write_file(path, status="complete", modes=True, stability=True, time=True, **kw):
    with h5py.File(path, "w") as f:
        f.attrs["drillsim_version"] = "test"
        f.attrs["status"] = status
        if modes:
            write_string_modes(f, axial=kw.get("axial", True), shapes=kw.get("shapes", True))
        if stability:
            write_string_stability(f, single_wob=kw.get("single_wob", False),
                                   point=kw.get("point", True))
        if time:
            write_string_time(f, v_bit=kw.get("v_bit", True),
                              varying_wob=kw.get("varying_wob", False),
                              metrics=kw.get("metrics", True))


def run_plot(run_dir, *extra):
    env = dict(os.environ, MPLBACKEND="")
    env.pop("DISPLAY", None)
    env["MPLCONFIGDIR"] = os.path.join(run_dir, ".mplconfig")
    return subprocess.run([PYTHON, SCRIPT, run_dir] + list(extra), capture_output=True,
                          text=True, timeout=300, env=env)


# ---------------------------------------------------------------------------------------


class PlotRunTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_run_test_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def run_dir(self, name):
        d = os.path.join(self.tmp, name)
        os.makedirs(d)
        return d

    def assert_plots(self, run_dir, names, fmt="png", proc=None):
        printed = set(proc.stdout.split()) if proc is not None else None
        for n in names:
            p = os.path.join(run_dir, "plots", "%s.%s" % (n, fmt))
            self.assertTrue(os.path.isfile(p), "missing %s\nstderr:\n%s"
                            % (p, proc.stderr if proc else ""))
            self.assertGreater(os.path.getsize(p), 1000, "%s is (nearly) empty" % p)
            with open(p, "rb") as fh:
                head = fh.read(8)
            if fmt == "png":
                self.assertEqual(head, PNG_MAGIC, "%s is not a PNG" % p)
            else:
                self.assertTrue(head.startswith(b"%PDF"), "%s is not a PDF" % p)
            if printed is not None:
                self.assertIn(p, printed, "%s written but its path was not printed" % p)

    def test_full_file_writes_every_plot(self):
        d = self.run_dir("full")
        write_file(os.path.join(d, "drillsim.h5"))
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_plots(d, ALL_PLOTS, proc=proc)
        self.assertEqual(len(proc.stdout.split()), len(ALL_PLOTS), proc.stdout)

    def test_only_string_time(self):
        d = self.run_dir("time_only")
        write_file(os.path.join(d, "drillsim.h5"), status="interrupted", modes=False,
                   stability=False)
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_plots(d, TIME_PLOTS, proc=proc)
        for n in set(ALL_PLOTS) - set(TIME_PLOTS):
            self.assertFalse(os.path.exists(os.path.join(d, "plots", n + ".png")), n)
        self.assertIn("/string_modes absent", proc.stderr)
        self.assertIn("/string_stability absent", proc.stderr)

    def test_missing_file_exit_2(self):
        d = self.run_dir("empty")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("not found", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "plots")))

    def test_missing_run_dir_exit_2(self):
        proc = run_plot(os.path.join(self.tmp, "does_not_exist"))
        self.assertEqual(proc.returncode, 2)

    def test_not_hdf5_exit_2(self):
        d = self.run_dir("garbage")
        with open(os.path.join(d, "drillsim.h5"), "w") as fh:
            fh.write("this is not HDF5\n")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("not an HDF5 file", proc.stderr)

    def test_degenerate_and_partial_data_pdf(self):
        """Single-WOB map (line plots), no axial modes, no point, no metrics, varying WOB."""
        d = self.run_dir("partial")
        write_file(os.path.join(d, "drillsim.h5"), status="failed", axial=False,
                   single_wob=True, point=False, metrics=False, v_bit=False, varying_wob=True)
        proc = run_plot(d, "--format", "pdf")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assert_plots(d, ["modes", "mode_shapes", "torque_curve", "stability_map",
                              "time_series", "spectrum"], fmt="pdf", proc=proc)
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "stability_point.pdf")))
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "time_zoom.pdf")))  # no f_dom
        self.assertIn("/string_modes/axial absent", proc.stderr)

    def test_groups_without_datasets(self):
        """Scene groups present but emptied: skipped with messages, no traceback."""
        d = self.run_dir("hollow")
        with h5py.File(os.path.join(d, "drillsim.h5"), "w") as f:
            f.attrs["status"] = np.bytes_(b"complete")  # fixed-length root attribute
            f.create_group("string_modes/torsion")
            f.create_group("string_stability/map")
            f.create_group("string_stability/point")
            f.create_group("string_time/metrics")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)
        self.assertIn("absent", proc.stderr)
        self.assertEqual(proc.stdout.strip(), "")

    def test_incomplete_status_in_every_title(self):
        """In-process: every figure title carries the incomplete-run marker."""
        d = self.run_dir("titles")
        path = os.path.join(d, "drillsim.h5")
        write_file(path, status="interrupted")
        sys.dont_write_bytecode = True  # no __pycache__ left in analysis/
        sys.path.insert(0, HERE)
        try:
            import plot_run
        finally:
            sys.path.remove(HERE)
        plot_run.setup_matplotlib(show=False)
        with h5py.File(path, "r") as f:
            figs, failed = plot_run.build_figures(f)
        self.assertFalse(failed)
        self.assertEqual(sorted(n for n, _ in figs), sorted(ALL_PLOTS))
        for name, fig in figs:
            self.assertIn("(incomplete run: interrupted)", fig._suptitle.get_text(), name)
            plot_run.plt.close(fig)
        write_file(path, status="complete")
        with h5py.File(path, "r") as f:
            figs, _ = plot_run.build_figures(f)
        for name, fig in figs:
            self.assertNotIn("incomplete", fig._suptitle.get_text(), name)
            plot_run.plt.close(fig)


if __name__ == "__main__":
    unittest.main(verbosity=2)
