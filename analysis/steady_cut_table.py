#!/usr/bin/python3
"""Tables of a long dem_cut run in the steady-state domain (docs/STEADY_CUTTING.md).

Prints, as Markdown:
  1. the run: travel, window, stationarity verdict (drift z of Fn and Ft), correlation length,
     domain bookkeeping (tiles, ribbons, cuttings, grain count, mass balance);
  2. means over consecutive stretches of the steady window (is the cut steady?);
  3. the error of one cut of steady length L: sd of the L-long block means / grand mean, for
     L from 1 mm to a fifth of the window, with the local slope d log(error) / d log(L)
     (-1/2 for independent blocks, i.e. beyond the correlation length);
  4. forces with the cutter face near tile joins against elsewhere (ribbon / generated joins);
  5. the cost along the travel: wall time and particle-steps per mm in consecutive stretches.
With --plot PNG: forces against travel (stretch means, joins marked), the grain count, and the
error against L on log axes with an L^-1/2 line.

Usage: /usr/bin/python3 analysis/steady_cut_table.py RUN_DIR [--stretch MM] [--plot PNG]
"""

import os
import sys

import h5py
import numpy as np
from runfiles import columns as cols
from runfiles import find_h5


def load(run_dir):
    h5 = find_h5(run_dir)
    if h5 is None:
        raise SystemExit("steady_cut_table: no drillsim HDF5 file in %s" % run_dir)
    with h5py.File(h5, "r") as f:
        if "dem_cut/series" not in f:
            raise SystemExit("steady_cut_table: %s has no /dem_cut/series (not a dem_cut run)" % h5)
        g = f["dem_cut"]
        r = {"series": cols(g["series"]), "h5": h5}
        r["w0"] = float(g["steady/window_start_m"][()])
        r["w1"] = float(g["steady/window_end_m"][()])
        for k in ("stationarity", "domain", "cuttings", "cost"):
            r[k] = {}
            if k in g:
                for n, d in g[k].items():
                    if isinstance(d, h5py.Dataset):
                        r[k][n] = d[()]
                    else:
                        r[k][n] = {m: e[()] for m, e in d.items()}
    return r


def window(r):
    c = r["series"]
    sel = (c["travel_m"] >= r["w0"]) & (c["travel_m"] <= r["w1"])
    return {k: v[sel] for k, v in c.items()}


def block_means(x, y, L, starts=False):
    """Means of y over consecutive L-long stretches of x (stretches with < 5 samples left out);
    with starts=True also the start of each stretch kept."""
    out, at = [], []
    nb = int((x[-1] - x[0]) // L)
    for b in range(nb):
        sel = (x >= x[0] + b * L) & (x < x[0] + (b + 1) * L)
        if sel.sum() >= 5:
            out.append(float(np.mean(y[sel])))
            at.append(x[0] + b * L)
    return (np.array(out), np.array(at)) if starts else np.array(out)


def error_vs_length(w, lengths):
    """[(L, blocks, err_fn, err_ft)] with err = sd(block means) / |grand mean| (>= 4 blocks)."""
    rows = []
    for L in lengths:
        fn = block_means(w["travel_m"], w["fn_N_m"], L)
        ft = block_means(w["travel_m"], w["ft_N_m"], L)
        if len(fn) < 4:
            continue
        rows.append((L, len(fn), np.std(fn, ddof=1) / abs(np.mean(fn)), np.std(ft, ddof=1) / abs(np.mean(ft))))
    return rows


def table_run(r):
    st, d, cu = r["stationarity"], r["domain"], r["cuttings"]
    c = r["series"]
    print("| quantity | value |")
    print("|---|---:|")
    print("| travel [mm] | %.1f |" % (c["travel_m"][-1] * 1e3))
    print("| steady window [mm] | %.1f - %.1f |" % (r["w0"] * 1e3, r["w1"] * 1e3))
    if st:
        print("| drift of Fn over the window | %+.1f %% (z %+.2f) |" % (100 * st["drift_fn_relative"], st["drift_fn_z"]))
        print("| drift of Ft over the window | %+.1f %% (z %+.2f) |" % (100 * st["drift_ft_relative"], st["drift_ft_z"]))
        print("| stationary (abs z <= 2) | %s |" % ("yes" if int(st["stationary"]) else "no"))
        print("| correlation length [mm] | %.2f |" % (st["correlation_length_m"] * 1e3))
    if d:
        print("| tiles / ribbons | %d / %d |" % (d["recycled_tiles"], d.get("ribbons", 0)))
        print("| grains start / end / max | %d / %d / %d |" % (d["particles_start"], d["particles_end"], d["particles_max"]))
        print("| mass balance [kg per m] | %.1e |" % d["mass_balance_kg"])
        if "bulk_bonds_per_m" in d:
            print("| bonds per mm across a line: bulk / generated joins | %.2f / %.2f |"
                  % (d["bulk_bonds_per_m"] / 1e3, d["join_bonds_per_m"] / 1e3))
    if cu:
        print("| cuttings removed: grains / clusters / kg per m | %d / %d / %.3f |"
              % (cu["removed_particles"], cu["removed_clusters"], cu["removed_mass_kg"]))


def table_stretches(w, L):
    fn, at = block_means(w["travel_m"], w["fn_N_m"], L, starts=True)
    ft = block_means(w["travel_m"], w["ft_N_m"], L)
    print("\nMeans over consecutive %.0f mm stretches of the steady window [kN/m]:\n" % (L * 1e3))
    print("| stretch | from [mm] | Fn | Ft | Ft/Fn |")
    print("|---:|---:|---:|---:|---:|")
    for k, (a, b) in enumerate(zip(fn, ft)):
        print("| %d | %.0f | %.0f | %.0f | %.2f |" % (k + 1, at[k] * 1e3, a / 1e3, b / 1e3, b / a))
    if len(fn) >= 2:
        print("| sd/mean | | %.1f %% | %.1f %% | |" % (100 * np.std(fn, ddof=1) / np.mean(fn), 100 * np.std(ft, ddof=1) / np.mean(ft)))


def table_error(rows):
    print("\nError of one cut of steady length L (sd of L-long block means / grand mean):\n")
    print("| L [mm] | blocks | error Fn | error Ft | slope Fn | slope Ft |")
    print("|---:|---:|---:|---:|---:|---:|")
    for k, (L, n, efn, eft) in enumerate(rows):
        if k == 0:
            sl = ("", "")
        else:
            L0, _, a0, b0 = rows[k - 1]
            sl = ("%.2f" % (np.log(efn / a0) / np.log(L / L0)), "%.2f" % (np.log(eft / b0) / np.log(L / L0)))
        print("| %g | %d | %.1f %% | %.1f %% | %s | %s |" % (L * 1e3, n, 100 * efn, 100 * eft, sl[0], sl[1]))


def table_joins(d):
    rows = [(k, d["joins_" + k]) for k in ("ribbon", "generated") if "joins_" + k in d]
    if not rows:
        return
    print("\nForces with the cutter face within a quarter tile of a join, against elsewhere [kN/m]:\n")
    print("| joins | crossed | Fn near | Fn away | z | Ft near | Ft away | z |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for k, j in rows:
        if not int(j.get("evaluated", 0)):
            print("| %s | %d | n/a | | | | | |" % (k, j["joins"]))
            continue
        print("| %s | %d | %.0f +- %.0f | %.0f +- %.0f | %+.2f | %.0f +- %.0f | %.0f +- %.0f | %+.2f |" % (
            k, j["joins"], j["fn_near_N_m"] / 1e3, j["fn_near_se_N_m"] / 1e3, j["fn_away_N_m"] / 1e3,
            j["fn_away_se_N_m"] / 1e3, j["z_fn"], j["ft_near_N_m"] / 1e3, j["ft_near_se_N_m"] / 1e3,
            j["ft_away_N_m"] / 1e3, j["ft_away_se_N_m"] / 1e3, j["z_ft"]))


def cost_rows(cost, L):
    x, wall, ps = cost.get("progress_travel_m"), cost.get("progress_wall_s"), cost.get("progress_particle_steps")
    if x is None or len(x) < 3:
        return []
    rows = []
    edges = np.arange(0.0, x[-1] + 1e-12, L)
    for a, b in zip(edges[:-1], edges[1:]):
        ia, ib = np.searchsorted(x, a), np.searchsorted(x, b)
        if ib >= len(x) or ib <= ia:
            continue
        dx = x[ib] - x[ia]
        rows.append((a, (wall[ib] - wall[ia]) / (dx * 1e3), (ps[ib] - ps[ia]) / (dx * 1e3),
                     float(np.mean(cost["progress_particles"][ia:ib + 1]))))
    return rows


def table_cost(rows):
    if not rows:
        return
    print("\nCost along the travel (wall time on this machine, particle-steps deterministic):\n")
    print("| from [mm] | wall per mm [s] | particle-steps per mm | grains |")
    print("|---:|---:|---:|---:|")
    for a, w, p, n in rows:
        print("| %.0f | %.2f | %.3g | %.0f |" % (a * 1e3, w, p, n))
    ps = np.array([p for _, _, p, _ in rows])
    wl = np.array([w for _, w, _, _ in rows])
    print("| spread (max/min - 1) | %.0f %% | %.0f %% | |" % (100 * (wl.max() / wl.min() - 1), 100 * (ps.max() / ps.min() - 1)))


def plot(r, w, rows, L, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    c = r["series"]
    fig, ax = plt.subplots(3, 1, figsize=(9, 9))
    x = c["travel_m"] * 1e3
    ax[0].plot(x, c["fn_N_m"] / 1e3, lw=0.3, color="C0", alpha=0.4)
    ax[0].plot(x, c["ft_N_m"] / 1e3, lw=0.3, color="C1", alpha=0.4)
    for q, col, lab in (("fn_N_m", "C0", "Fn"), ("ft_N_m", "C1", "Ft")):
        m = block_means(w["travel_m"], w[q], L)
        xs = (w["travel_m"][0] + (np.arange(len(m)) + 0.5) * L) * 1e3
        ax[0].plot(xs, m / 1e3, "o-", color=col, label="%s, %.0f mm means" % (lab, L * 1e3))
    d = r["domain"]
    if "tile_join_x_m" in d and len(d["tile_join_x_m"]):
        x0 = c["tip_x_m"][0] - c["travel_m"][0]
        gen = d.get("join_generated", np.zeros(len(d["tile_join_x_m"])))
        for xj, g in zip(d["tile_join_x_m"], gen):
            ax[0].axvline((xj - x0) * 1e3, color="k" if g else "0.8", lw=0.8 if g else 0.4)
    ax[0].axvspan(r["w0"] * 1e3, r["w1"] * 1e3, color="g", alpha=0.05, label="steady window")
    ax[0].set_xlabel("cutter travel [mm] (grey: tile joins, black: generated joins; tip position)")
    ax[0].set_ylabel("force [kN/m]")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[1].plot(x, c["particles"], lw=0.8)
    ax[1].set_xlabel("cutter travel [mm]")
    ax[1].set_ylabel("grains in the domain")
    if rows:
        Ls = np.array([q[0] for q in rows]) * 1e3
        ax[2].loglog(Ls, [100 * q[2] for q in rows], "o-", label="Fn")
        ax[2].loglog(Ls, [100 * q[3] for q in rows], "s-", label="Ft")
        ref = 100 * rows[0][2] * (Ls / Ls[0]) ** -0.5
        ax[2].loglog(Ls, ref, "k--", lw=0.8, label="L^-1/2")
        cl = r["stationarity"].get("correlation_length_m")
        if cl:
            ax[2].axvline(cl * 1e3, color="0.5", lw=0.8, label="correlation length")
        ax[2].set_xlabel("steady cut length L [mm]")
        ax[2].set_ylabel("error of one cut [%]")
        ax[2].legend(fontsize=8)
    fig.suptitle(os.path.basename(os.path.dirname(os.path.abspath(r["h5"]))) + ": steady-state domain")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(png)), exist_ok=True)
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv):
    args = list(argv)
    png, L = None, 10e-3
    if "--plot" in args:
        k = args.index("--plot")
        png = args[k + 1]
        del args[k:k + 2]
    if "--stretch" in args:
        k = args.index("--stretch")
        L = float(args[k + 1]) * 1e-3
        del args[k:k + 2]
    if len(args) != 1:
        print(__doc__)
        return 2
    r = load(args[0])
    w = window(r)
    table_run(r)
    table_stretches(w, L)
    span = w["travel_m"][-1] - w["travel_m"][0]
    lengths = [q for q in (1e-3, 2e-3, 5e-3, 10e-3, 20e-3, 50e-3, 100e-3) if q <= span / 4 + 1e-12]
    rows = error_vs_length(w, lengths)
    table_error(rows)
    table_joins(r["domain"])
    table_cost(cost_rows(r["cost"], L))
    if png:
        plot(r, w, rows, L, png)
        print("\nwrote %s" % png)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
