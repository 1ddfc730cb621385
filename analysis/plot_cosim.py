#!/usr/bin/python3
"""Plot a cosim run (inline DEM <-> drill-string co-simulation, docs/COUPLING.md section 10).

usage: /usr/bin/python3 analysis/plot_cosim.py RUN_DIR [--format png|pdf] [--show]

Writes into RUN_DIR/plots/:
  cosim_string.FMT   bit and top speed [rpm], the TOB the string saw (interval means, held or
                     extrapolated) next to the cutters' TOB, and WOB, per coupling interval;
  cosim_cutters.FMT  each live cutter's interval-mean Ft and Fn per unit length with their
                     in-interval spread (+- 1 sd), and its speed and depth of cut;
  cosim_energy.FMT   the cumulative work of the cutters in the DEM and of TOB and WOB in the
                     string, and their relative difference.
Exit codes: 0 ok, 1 a plot failed, 2 no h5 / bad usage.
"""

import sys

import numpy as np

try:
    import h5py  # noqa: F401 - checked here for the message below; runfiles opens the file
except ImportError:  # pragma: no cover
    sys.stderr.write("plot_cosim.py: h5py is not available; run it with /usr/bin/python3\n")
    sys.exit(2)

from runfiles import columns, draw_each, scene_group, scene_module_main, text

plt = None
RPM = 60.0 / (2 * np.pi)  # rad/s -> rpm


def note(msg):
    sys.stderr.write("plot_cosim.py: " + msg + "\n")


def plot_string(g, out):
    s = columns(g["series"])
    t = s["t_s"] * 1e3
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, s["omega_bit_rad_s"] * RPM, label="bit (end of interval)")
    ax[0].plot(t, s["omega_bit_mean_rad_s"] * RPM, "--", label="bit (interval mean, drives the cutters)")
    ax[0].plot(t, s["omega_top_rad_s"] * RPM, ":", label="top drive")
    ax[0].set_ylabel("speed [rpm]")
    ax[0].legend(fontsize=8)
    ax[1].step(t, s["tob_applied_N_m"] / 1e3, where="post", label="TOB applied to the string")
    ax[1].plot(t, s["tob_cutters_N_m"] / 1e3, "o", ms=3, label="TOB from the live cutters")
    ax[1].set_ylabel("torque on bit [kN m]")
    ax[1].legend(fontsize=8)
    ax[2].step(t, s["wob_applied_N"] / 1e3, where="post", label="WOB applied")
    ax[2].plot(t, s["wob_cutters_N"] / 1e3, "o", ms=3, label="WOB from the live cutters")
    ax[2].set_ylabel("WOB [kN]")
    ax[2].set_xlabel("time [ms]")
    ax[2].legend(fontsize=8)
    scheme = text(g["scheme"][()]) if "scheme" in g else "?"
    ax[0].set_title("Co-simulation: string and bit loads per coupling interval (%s)" % scheme)
    return out.save(fig, "cosim_string")


def plot_cutters(g, out):
    c = g["cutters"]
    ft, fn = c["ft_N_m"][()], c["fn_N_m"][()]
    ft_sd, fn_sd = c["ft_sd_N_m"][()], c["fn_sd_N_m"][()]
    t = columns(g["series"])["t_s"] * 1e3
    k = ft.shape[1]
    radius = c["radius_m"][()] if "radius_m" in c else np.full(k, np.nan)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for j in range(k):
        lab = "cutter %d (r = %.0f mm)" % (j + 1, 1e3 * radius[j])
        for a, m, sd in ((ax[0], ft[:, j], ft_sd[:, j]), (ax[1], fn[:, j], fn_sd[:, j])):
            a.plot(t, m / 1e3, "o-", ms=3, lw=0.8, color="C%d" % j, label=lab)
            a.fill_between(t, (m - sd) / 1e3, (m + sd) / 1e3, color="C%d" % j, alpha=0.2, lw=0)
        ax[2].plot(t, c["mean_depth_m"][()][:, j] * 1e3, color="C%d" % j, label=lab + ": depth")
    ax[0].set_ylabel("F_t [kN/m]")
    ax[1].set_ylabel("F_n [kN/m]")
    ax[2].set_ylabel("depth of cut [mm]")
    ax[2].set_xlabel("time [ms]")
    ax[0].legend(fontsize=8)
    ax[0].set_title("Live cutters: interval means, shaded +- 1 sd within the interval")
    return out.save(fig, "cosim_cutters")


def plot_energy(g, out):
    s = columns(g["series"])
    t = s["t_s"] * 1e3
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax[0].plot(t, s["work_cutters_J"], label="cutters in the DEM")
    ax[0].plot(t, s["work_string_J"], "--", label="TOB and WOB in the string")
    ax[0].set_ylabel("work [J]")
    ax[0].legend(fontsize=8)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = (s["work_string_J"] - s["work_cutters_J"]) / np.abs(s["work_cutters_J"])
    ax[1].plot(t, 100 * rel)
    ax[1].axhline(0, color="k", lw=0.6)
    ax[1].set_ylabel("(string - cutters) / cutters [%]")
    ax[1].set_xlabel("time [ms]")
    e = float(g["energy/balance_rel_error"][()]) if "energy/balance_rel_error" in g else float("nan")
    ax[0].set_title("Energy account: relative error at the end %.3g %%" % (100 * e))
    return out.save(fig, "cosim_energy")


def write_figures(h5, out, run_dir=None):
    """Draw the cosim figures of an open file into out (a runfiles.FigureDir); True when one failed."""
    global plt
    import matplotlib.pyplot as plt  # the caller has chosen the backend
    g = scene_group(h5, "cosim", note)
    if g is None:
        return False
    if "series" not in g:
        note("no /cosim/series: nothing to draw")
        return False
    steps = [("cosim_string", lambda: plot_string(g, out)), ("cosim_energy", lambda: plot_energy(g, out))]
    if "cutters" in g:
        steps.insert(1, ("cosim_cutters", lambda: plot_cutters(g, out)))
    return draw_each(steps, note)


def main(argv=None):
    return scene_module_main(argv, "plot a cosim run", "cosim", write_figures, note)


if __name__ == "__main__":
    sys.exit(main())
