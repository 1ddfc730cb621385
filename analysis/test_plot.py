#!/usr/bin/python3
"""Self-test for analysis/plot.py, the one plot entry point (unittest only).

Builds synthetic run directories in the layout drillsim writes (a string run with a Campbell
group, a DEM cut with snapshots, a coupling run with the drill string) and checks, through
/usr/bin/python3 analysis/plot.py RUN_DIR: every expected figure is a real PNG (the cut as an MP4,
or a GIF without ffmpeg) and its path printed; the exit codes (2 no run / not HDF5, 1 a failed
figure with the others written); and in-process: the operating-point marker, the growth-rate
colour scale an outlier cannot swamp, the unstable modes shown, the case in every title, the
units (rpm, the field map's N) and the short-time amplitude of a known sinusoid.

Run:  /usr/bin/python3 analysis/test_plot.py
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
SCRIPT = os.path.join(HERE, "plot.py")
PYTHON = "/usr/bin/python3"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

sys.dont_write_bytecode = True  # no __pycache__ left in analysis/
sys.path.insert(0, HERE)
import matplotlib  # noqa: E402

matplotlib.use("Agg")
matplotlib.rcParams["figure.max_open_warning"] = 0
import matplotlib.pyplot as plt  # noqa: E402
import plot_cut_snapshots  # noqa: E402
import plot_dem_cut  # noqa: E402
import plot_run  # noqa: E402
import runfiles  # noqa: E402
import test_plot_coupling as coupling_files  # noqa: E402
import test_plot_run as string_files  # noqa: E402
from test_plot_run import put  # noqa: E402

TITLE = "Synthetic HFTO case"
STRING_PLOTS = string_files.ALL_PLOTS
DEM_PLOTS = ["dem_cut_forces", "dem_cut_fields", "cut_displacement"]


def write_summary(d, h5_name, **extra):
    with open(os.path.join(d, "summary.json"), "w") as f:
        json.dump(dict(status="complete", h5_file=h5_name, **extra), f)


def string_run(d, title=TITLE, **kw):
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "case_a.h5")
    string_files.write_file(path, **kw)
    with h5py.File(path, "a") as f:
        f.attrs["scenes"] = "string_modes, string_stability, string_time"
        f.attrs["case_file"] = "cases/case_a.toml"
        if title:
            f.attrs["title"] = title
    write_summary(d, "case_a.h5")
    return path


def dem_cut_run(d, snapshots=True, cutter_in_snapshots=True, break_series=False):
    """A dem_cut run: series, steady window, fields, and (optionally) a snapshot file of a cutter
    moving at 3 m/s over a block of grains."""
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "cut.h5")
    n, speed, t = 400, 3.0, np.linspace(0.0, 1e-3, 400)
    prof_x, prof_y = np.array([0.0, 5e-4, 6e-3, -2e-3, -7e-3]), np.array([0.0, 2e-4, 1.5e-2, 1.8e-2, 2.6e-3])
    tip_y = 2.65e-3
    with h5py.File(path, "w") as f:
        f.attrs["status"] = "complete"
        f.attrs["scenes"] = "dem_cut"
        f.attrs["title"] = "Synthetic cut"
        g = f.create_group("dem_cut")
        cols = ["time_s", "travel_m", "tip_x_m", "tip_y_m", "ft_N_m", "fn_N_m"]
        rng = np.random.default_rng(3)
        data = np.column_stack([t, speed * t, -1.2e-3 + speed * t, np.full(n, tip_y),
                                5e4 + 5e3 * rng.standard_normal(n), 4e4 + 4e3 * rng.standard_normal(n)])
        s = g.create_dataset("series", data=data)
        if not break_series:
            s.attrs["columns"] = np.array([c.encode() for c in cols], dtype="S")
        st = g.create_group("steady")
        for k, v in (("window_start_m", 5e-4), ("window_end_m", 3e-3), ("ft_N_m", 5e4), ("ft_N_m_se", 500.0),
                     ("fn_N_m", 4e4), ("fn_N_m_se", 400.0), ("specific_energy_Pa", 3.8e7),
                     ("drilling_strength_Pa", 3.1e7), ("aggressiveness", 1.25)):
            put(st, k, v, "-")
        fl = g.create_group("fields")
        put(fl, "x_m", np.linspace(-3e-3, 3e-3, 12), "m")
        put(fl, "y_m", np.linspace(-2e-3, 2e-3, 8), "m")
        put(fl, "cutter_x_m", prof_x, "m")
        put(fl, "cutter_y_m", prof_y, "m")
        put(fl, "normal_force_N", rng.uniform(0, 50, (8, 12)), "N")
        put(fl, "relative_velocity_m_s", rng.uniform(0, 3, (8, 12)), "m/s")
        put(fl, "volumetric_stress_Pa", rng.uniform(-5e7, 1e7, (8, 12)), "Pa")
        put(g.create_group("setup"), "depth_of_cut_m", 1.3e-3, "m")
    extra = {}
    if snapshots:
        name = "cut_dem_cut_snapshots.h5"
        extra["dem_cut"] = {"snapshots": 6, "snapshots_h5": name}
        gx, gy = np.meshgrid(np.linspace(3e-4, 9.7e-3, 16), np.linspace(3e-4, 3.7e-3, 6))
        p0 = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
        with h5py.File(os.path.join(d, name), "w") as f:
            c = f.create_group("cut")
            c["radius"] = np.full(len(p0), 3e-4)
            for k in range(6):
                tk = 2e-5 + k * 2e-4
                s = c.create_group("step_%09d" % (k * 1000))
                s.attrs["time_s"] = tk
                p = p0.copy()
                tip_x = -1.2e-3 + speed * (tk - 2e-5)
                chip = (p[:, 1] > tip_y) & (p[:, 0] < tip_x + 1e-3)
                p[chip, 1] += 2e-4 * k  # grains in front of the cutter lifted
                s["position"] = p
                s["broken_bonds"] = chip.astype(np.int32)
                if cutter_in_snapshots:
                    s["cutter_position"] = np.column_stack([prof_x + tip_x, prof_y + tip_y, np.zeros(5)])
            if cutter_in_snapshots:
                c["cutter_connectivity"] = np.arange(5, dtype=np.int32)
    write_summary(d, "cut.h5", **extra)
    return path


def coupling_run(d):
    """The quickstart's layout: the torque_curve scene and the drill string on the same law."""
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "qs.h5")
    string_files.write_file(path, modes=False)
    with h5py.File(path, "a") as f:
        coupling_files.write_torque_curve(f)
        f.attrs["scenes"] = "torque_curve, string_stability, string_time"
        f.attrs["title"] = "Synthetic quickstart"
    write_summary(d, "qs.h5")
    return path


def cosim_run(d, k=2, n=30):
    """A cosim file in the scene's layout: series per coupling interval, k live cutters."""
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "cs.h5")
    t = 1e-4 * np.arange(1, n + 1)
    cols = ["t_s", "omega_top_rad_s", "omega_bit_rad_s", "omega_bit_mean_rad_s", "tob_applied_N_m",
            "wob_applied_N", "tob_cutters_N_m", "wob_cutters_N", "doc_m", "top_torque_N_m", "v_bit_m_s",
            "work_string_J", "work_cutters_J"]
    w = 10.47 + 0.3 * np.sin(2 * np.pi * 62 * t)
    tob = 9e3 + 500 * np.cos(t * 3e3)
    work = np.cumsum(tob * w * 1e-4)
    data = np.column_stack([t, np.full(n, 10.47), w, w, tob, np.full(n, 1e5), tob * 1.01, np.full(n, 1e5),
                            np.full(n, 2.5e-3), np.full(n, 9e3), np.full(n, 1e-3), work * 1.001, work])
    with h5py.File(path, "w") as f:
        f.attrs["scenes"] = "cosim"
        f.attrs["title"] = "Synthetic cosim"
        g = f.create_group("cosim")
        s = g.create_dataset("series", data=data)
        s.attrs["columns"] = np.array(cols, dtype=object)
        g["scheme"] = "hold"
        g["energy/balance_rel_error"] = 1e-3
        c = g.create_group("cutters")
        for name, base in (("ft_N_m", 4e5), ("fn_N_m", 8e5), ("ft_sd_N_m", 1e5), ("fn_sd_N_m", 2e5),
                           ("mean_depth_m", 1.5e-3), ("speed_m_s", 0.8)):
            c[name] = base * (1 + 0.1 * np.random.default_rng(1).standard_normal((n, k)))
        c["radius_m"] = np.linspace(0.03, 0.1, k)
    write_summary(d, "cs.h5")
    return path


def run_plot(run_dir, *extra):
    env = dict(os.environ, MPLCONFIGDIR=os.path.join(run_dir, ".mplconfig"))
    env.pop("DISPLAY", None)
    return subprocess.run([PYTHON, SCRIPT, run_dir] + list(extra), capture_output=True, text=True, timeout=600,
                          env=env)


class PlotEntryPoint(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="plot_test_")

    def tearDown(self):
        plt.close("all")
        shutil.rmtree(self.tmp, ignore_errors=True)

    def assert_png(self, run_dir, names, proc):
        printed = proc.stdout.split()
        for n in names:
            p = os.path.join(run_dir, "plots", n + ".png")
            self.assertTrue(os.path.isfile(p), "missing %s\nstderr:\n%s" % (p, proc.stderr))
            with open(p, "rb") as fh:
                self.assertEqual(fh.read(8), PNG_MAGIC, p)
            self.assertGreater(os.path.getsize(p), 5000, p)
            self.assertIn(p, printed, "%s written but not printed" % p)

    def plotted(self, name, make, **kw):
        """(run dir, plot.py's result) of a synthetic run made by make, asserting exit 0."""
        d = os.path.join(self.tmp, name)
        make(d, **kw)
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        return d, proc

    # -- through the command line ---------------------------------------------------------

    def test_string_run_every_figure(self):
        d, proc = self.plotted("string", string_run)
        self.assertIn("campbell", STRING_PLOTS)
        self.assert_png(d, STRING_PLOTS, proc)
        self.assertEqual(len(proc.stdout.split()), len(STRING_PLOTS), proc.stdout)
        self.assertNotIn("Traceback", proc.stderr)

    def test_dem_cut_run_figures_and_movie(self):
        d, proc = self.plotted("cut", dem_cut_run)
        self.assertNotIn("nothing to plot", proc.stdout + proc.stderr)
        self.assert_png(d, DEM_PLOTS, proc)
        mp4, gif = (os.path.join(d, "plots", "cut." + e) for e in ("mp4", "gif"))
        if shutil.which("ffmpeg"):
            self.assertTrue(os.path.isfile(mp4), proc.stderr)
            with open(mp4, "rb") as fh:
                self.assertEqual(fh.read(12)[4:8], b"ftyp", "not an MP4")
            self.assertIn(mp4, proc.stdout.split())
        else:
            self.assertTrue(os.path.isfile(gif), proc.stderr)
            self.assertIn("ffmpeg not found", proc.stderr)

    def test_cosim_run_figures(self):
        d, proc = self.plotted("cosim", cosim_run)
        self.assert_png(d, ["cosim_string", "cosim_cutters", "cosim_energy"], proc)

    def test_coupling_run_one_torque_curve(self):
        d, proc = self.plotted("coupling", coupling_run)
        self.assert_png(d, ["bit_torque_curve", "es_diagram", "campbell", "stability_map", "time_series"], proc)
        # the same law's curve is not drawn a second time from /string_stability/torque_curve
        self.assertFalse(os.path.exists(os.path.join(d, "plots", "torque_curve.png")))

    def test_exit_codes(self):
        self.assertEqual(run_plot(os.path.join(self.tmp, "nowhere")).returncode, 2)
        d = os.path.join(self.tmp, "junk")
        os.makedirs(d)
        with open(os.path.join(d, "x.h5"), "w") as fh:
            fh.write("not HDF5\n")
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 2)
        self.assertIn("not an HDF5 file", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "plots")))
        # A figure that fails (a series without its columns) exits 1; the others are written.
        d = os.path.join(self.tmp, "broken")
        dem_cut_run(d, snapshots=False, break_series=True)
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        self.assertIn("dem_cut_forces failed", proc.stderr)
        self.assert_png(d, ["dem_cut_fields"], proc)
        # A file with no scene group: nothing drawn is not success.
        d = os.path.join(self.tmp, "empty")
        os.makedirs(d)
        with h5py.File(os.path.join(d, "e.h5"), "w") as f:
            f.attrs["scenes"] = "string_time"
        proc = run_plot(d)
        self.assertEqual(proc.returncode, 1)
        self.assertIn("no figure drawn", proc.stderr)

    # -- in process ------------------------------------------------------------------------

    def build(self, path, run_dir=None):
        with h5py.File(path, "r") as f:
            figs, failed = plot_run.build_figures(f, run_dir)
        self.assertFalse(failed)
        return dict(figs)

    def markers(self, fig):
        return [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == "operating_point"]

    def test_operating_point_marked(self):
        d = os.path.join(self.tmp, "point")
        path = string_run(d)
        figs = self.build(path)
        # (60 rpm, 150 kN) of the point group's attributes: a star on both map panels and on
        # P(unstable), a line at 60 rpm on both Campbell panels and on the torque curves.
        stars = self.markers(figs["stability_map"])
        self.assertEqual(len(stars), 2)
        for s in stars:
            self.assertEqual((s.get_xdata()[0], s.get_ydata()[0]), (60.0, 150.0))
        self.assertEqual(len(self.markers(figs["p_unstable"])), 1)
        lines = self.markers(figs["campbell"])
        self.assertEqual(len(lines), 2)
        self.assertTrue(all(ln.get_xdata()[0] == 60.0 for ln in lines))
        self.assertEqual(len(self.markers(figs["torque_curve"])), 2)
        # Scalar datasets come first; summary.json when the file has neither.
        with h5py.File(path, "a") as f:
            put(f["string_stability/point"], "rpm", 90.0, "rev/min")
            put(f["string_stability/point"], "wob_N", 120e3, "N")
        s = self.markers(self.build(path)["stability_map"])[0]
        self.assertEqual((s.get_xdata()[0], s.get_ydata()[0]), (90.0, 120.0))
        with h5py.File(path, "a") as f:
            pt = f["string_stability/point"]
            del pt["rpm"], pt["wob_N"]
            del pt.attrs["rpm"], pt.attrs["wob_N"]
        self.assertEqual(self.markers(self.build(path, d)["stability_map"]), [])
        write_summary(d, "case_a.h5", string_stability={"point": {"rpm": 75.0, "wob_N": 80e3}})
        s = self.markers(self.build(path, d)["stability_map"])[0]
        self.assertEqual((s.get_xdata()[0], s.get_ydata()[0]), (75.0, 80.0))

    def test_growth_colours_survive_an_outlier(self):
        # The unstable points of a real map: median 2.7 1/s, one corner at 165 1/s.
        d = os.path.join(self.tmp, "outlier")
        path = string_run(d)
        with h5py.File(path, "a") as f:
            g = f["string_stability/map/max_growth_rate_1_s"]
            grow = g[()]
            pos = grow > 0
            grow[pos] = np.linspace(0.2, 5.2, int(pos.sum()))  # median 2.7
            grow[-1, 0] = 165.0
            g[...] = grow
        ax = self.build(path)["stability_map"].axes[0]
        mesh = [c for c in ax.collections if isinstance(c, matplotlib.collections.QuadMesh)][0]
        norm = mesh.norm
        vals = grow[np.isfinite(grow)]
        self.assertEqual(norm.vcenter, 0.0)
        self.assertAlmostEqual(norm.vmax, float(np.percentile(vals[vals > 0], plot_run.ROBUST_PERCENTILE)), 9)
        self.assertLess(norm.vmax, 6.0)  # not swamped by 165
        self.assertAlmostEqual(norm.vmin, -float(np.percentile(-vals[vals < 0], plot_run.ROBUST_PERCENTILE)), 9)
        # the median unstable point is mid-scale on the red side, not white
        self.assertGreater(float(norm(np.median(vals[vals > 0]))), 0.7)
        # one-signed: symmetric; nothing to cut: no arrows
        n, ext = plot_run.growth_norm(-np.linspace(0.1, 1.0, 10), q=100)
        self.assertEqual((n.vmin, n.vmax, ext), (-1.0, 1.0, "neither"))
        n, ext = plot_run.growth_norm(np.r_[-1.0, 0.5, 1.0, 1.5, 100.0])
        self.assertEqual(ext, "max")

    def test_unstable_modes_shown(self):
        """A mode unstable at the point beyond the first 30 modes: modes.png goes up to it,
        mode_shapes.png draws it (thick); one above the written modes is named."""
        d = os.path.join(self.tmp, "modes")
        path = string_run(d)
        with h5py.File(path, "a") as f:
            ft = f["string_modes/torsion/frequency_Hz"][()]
            md = f["string_stability/point/modes"]
            fr = md["frequency_Hz"][()]
            fr[3], fr[4] = ft[34], 99.0  # mode 35 of 40, and one above every written mode
            gr = md["growth_rate_1_s"][()]
            gr[3], gr[4] = 2.5, 1.5
            md["frequency_Hz"][...] = fr
            md["growth_rate_1_s"][...] = gr
        figs = self.build(path)
        ax = figs["modes"].axes[0]
        marks = [a for a in ax.get_children() if a.get_gid() == "unstable_mode"]
        self.assertEqual(len(marks), 3)  # mode 35, lines at 0.25 Hz (no such string mode) and 99 Hz
        self.assertIn(35.0, [float(m.get_xdata()[0]) for m in marks])
        self.assertIn("37 of 40", ax.get_title())  # up to the unstable mode and a margin
        shapes = [ln.get_label() for a in figs["mode_shapes"].axes for ln in a.get_lines()
                  if ln.get_gid() == "unstable_mode"]
        self.assertTrue(any(lab.startswith("mode 35:") for lab in shapes), shapes)
        self.assertIn("99 Hz not among the 40 written shapes", figs["mode_shapes"]._suptitle.get_text())

    def test_titles_say_the_case(self):
        d, _ = self.plotted("titles", string_run, title=None)  # no title: the case file's name
        path = os.path.join(d, "case_a.h5")
        with h5py.File(path, "r") as f:
            self.assertEqual(runfiles.case_title(f, d), "case_a.toml")
        string_run(os.path.join(self.tmp, "titled"))
        with h5py.File(os.path.join(self.tmp, "titled", "case_a.h5"), "r") as f:
            figs, _ = plot_run.build_figures(f)
        for name, fig in figs:
            runfiles.stamp(fig, TITLE)
            self.assertTrue(fig._suptitle.get_text().startswith(TITLE + "\n"), name)

    def test_units(self):
        d = os.path.join(self.tmp, "units")
        path = string_run(d)
        figs = self.build(path)
        # Speeds in rpm, never rev/min or rad/s; the torque curve's axis is the bit speed.
        for name, fig in figs.items():
            for ax in fig.axes:
                for text in (ax.get_xlabel(), ax.get_ylabel()):
                    self.assertNotIn("rev/min", text, name)
                    self.assertNotIn("rad/s", text.replace("N\u00b7m\u00b7s/rad", ""), name)
        self.assertEqual(figs["torque_curve"].axes[0].get_xlabel(), "bit speed [rpm]")
        spec = figs["spectrum"].axes[0]
        self.assertEqual(spec.get_ylabel(), "bit speed amplitude [rpm]")
        with h5py.File(path, "r") as f:
            a = f["string_time/spectrum/amplitude_rad_s"][()]
        self.assertAlmostEqual(float(np.max(spec.get_lines()[0].get_ydata())), float(a.max()) * 60 / (2 * math.pi), 9)
        # The field map says the dataset's unit (N), not "N per m".
        cut = dem_cut_run(os.path.join(self.tmp, "fields"), snapshots=False)

        class Capture:
            def save(self, fig, name):
                self.fig = fig

        cap = Capture()
        with h5py.File(cut, "r") as f:
            plot_dem_cut.plt = plt
            plot_dem_cut.plot_fields(f["dem_cut"], cap)
        titles = [ax.get_title() for ax in cap.fig.axes if ax.get_title()]
        self.assertEqual(titles[0], "mean normal force per contact [kN]")  # the dataset's N, shown in kN
        self.assertFalse(any("per m" in t for t in titles), titles)

    def test_cutter_in_the_cut_figures(self):
        """The cutter of the snapshots is drawn; for older snapshot files without it, the profile
        placed at the series' tip lands where the snapshots' cutter is."""
        d = os.path.join(self.tmp, "cutter")
        h5 = dem_cut_run(d)
        r, disp, p, broken, cutter = plot_cut_snapshots.last_and_first(d)
        self.assertEqual(cutter.shape, (5, 2))
        fig = plot_cut_snapshots.plot_runs([("cut", (r, disp, p, broken, cutter))], 0.3)
        self.assertEqual(len([a for a in fig.axes[0].get_children() if a.get_gid() == "cutter"]), 1)
        with h5py.File(os.path.join(d, "cut_dem_cut_snapshots.h5"), "r") as f, h5py.File(h5, "r") as g:
            snaps = plot_cut_snapshots.Snapshots(f)
            frames = [snaps.frame(k) for k in range(len(snaps.steps))]
            place = plot_cut_snapshots.cutter_from_series(g, frames[0]["t"])
            for fr in frames:
                np.testing.assert_allclose(place(fr["t"]), fr["cutter"], rtol=0, atol=1e-12)

    def test_animation_without_ffmpeg_is_a_gif(self):
        d = os.path.join(self.tmp, "gif")
        h5 = dem_cut_run(d)
        saved = matplotlib.rcParams["animation.ffmpeg_path"]
        matplotlib.rcParams["animation.ffmpeg_path"] = os.path.join(self.tmp, "no_ffmpeg_here")
        err = sys.stderr
        try:
            sys.stderr = captured = tempfile.TemporaryFile("w+")
            with h5py.File(h5, "r") as f:
                out = plot_cut_snapshots.animate(os.path.join(d, "cut_dem_cut_snapshots.h5"),
                                                 os.path.join(d, "plots", "cut"), f)
            captured.seek(0)
            message = captured.read()
        finally:
            sys.stderr = err
            matplotlib.rcParams["animation.ffmpeg_path"] = saved
        self.assertEqual(out, os.path.join(d, "plots", "cut.gif"))
        with open(out, "rb") as fh:
            self.assertEqual(fh.read(4), b"GIF8")
        self.assertIn("ffmpeg not found", message)

    def test_short_time_amplitude(self):
        """stft_amplitude: a 3 rpm sinusoid at 50 Hz reads 3 rpm there (Hann window, 1 %) on top of
        a ramp the per-window trend removal takes out."""
        fs, t = 1000.0, np.arange(4000) / 1000.0
        sine = 3.0 * np.sin(2 * math.pi * 50.0 * t)
        c, f, amp = plot_run.stft_amplitude(sine + 40.0 * t + 60.0, fs, 200, 50)
        self.assertEqual(len(c), 77)
        k = int(np.argmin(np.abs(f - 50.0)))
        np.testing.assert_allclose(amp[:, k], 3.0, rtol=0.01)
        _, _, pure = plot_run.stft_amplitude(sine, fs, 200, 50)
        np.testing.assert_allclose(amp, pure, rtol=0, atol=1e-9)  # the ramp leaks nothing


if __name__ == "__main__":
    unittest.main(verbosity=2)
