#!/usr/bin/python3
"""Markdown tables of dem_cut_series runs (the numbers of docs/RESULTS.md).

usage: /usr/bin/python3 analysis/series_table.py RUN_DIR [RUN_DIR ...]

For each run: one row per (group, rpm) with the depth of cut, Fn, Ft and Ft/Fn (mean +- standard
error; the mean over replicates when there are several), then one row per group with the
relative change from the lowest to the highest rpm, its standard error and the trend verdict of
each quantity (the depth's change as the fitted line's change in mm). Exit codes: 0 ok, 2 a run without a dem_cut_series group.
"""

import sys

import h5py
import numpy as np
from runfiles import columns as cols
from runfiles import find_h5
from runfiles import text as s


def label(tg):
    rm = s(tg.attrs.get("rate_model", "?"))
    f = float(tg.attrs.get("target_force_N_m", 0.0))
    lab = ("rate-independent" if rm == "none" else rm) + ", " + s(tg.attrs.get("variant", "?"))
    return lab + (", Fn = %.0f kN/m" % (f / 1e3) if f > 0 else ", constant DOC")


def one(run_dir):
    h5 = find_h5(run_dir)
    if not h5:
        sys.stderr.write("series_table.py: no HDF5 file in %s\n" % run_dir)
        return 2
    with h5py.File(h5, "r") as f:
        if "dem_cut_series" not in f:
            sys.stderr.write("series_table.py: %s has no /dem_cut_series\n" % h5)
            return 2
        g = f["dem_cut_series"]
        m = cols(g["means"])
        print("### %s\n" % (s(g.attrs.get("figure", "")) or run_dir))
        print("| group | rpm | n | depth [mm] | Fn [kN/m] | Ft [kN/m] | Ft/Fn |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        groups = sorted(g["trends"].keys())
        for k in range(len(m["rpm"])):
            gi = int(m["group"][k])
            print("| %s | %.0f | %d | %.2f ± %.2f | %.0f ± %.0f | %.0f ± %.0f | %.3f ± %.3f |" % (
                label(g["trends"][groups[gi]]), m["rpm"][k], m["n"][k], m["depth_m"][k] * 1e3,
                m["depth_se_m"][k] * 1e3, m["fn_N_m"][k] / 1e3, m["fn_se_N_m"][k] / 1e3, m["ft_N_m"][k] / 1e3,
                m["ft_se_N_m"][k] / 1e3, m["aggressiveness"][k], m["aggressiveness_se"][k]))
        print("\n| group | quantity | change lowest → highest rpm | z (slope/SE) | verdict |")
        print("|---|---|---:|---:|---|")
        for gname in groups:
            tg = g["trends"][gname]
            for q, name in (("fn_N_m", "Fn"), ("ft_N_m", "Ft"), ("aggressiveness", "Ft/Fn"), ("depth_m", "depth")):
                if q not in tg:
                    continue
                rc, rse, z = (float(tg[q][x][()]) for x in ("rel_change", "rel_change_se", "z"))
                if not np.isfinite(z):  # one speed: no line to fit
                    print("| %s | %s | — | — | n/a (one speed) |" % (label(tg), name))
                    continue
                if q == "depth_m":  # near-zero depths (ride-up) make a relative change meaningless: mm
                    gi = groups.index(gname)
                    r = m["rpm"][m["group"] == gi]
                    span = float(np.max(r) - np.min(r))
                    ch = "%+.2f mm ± %.2f mm" % (1e3 * float(tg[q]["slope_per_rpm"][()]) * span,
                                                 1e3 * float(tg[q]["slope_se_per_rpm"][()]) * span)
                else:
                    ch = "%+.0f %% ± %.0f %%" % (100 * rc, 100 * rse)
                print("| %s | %s | %s | %+.1f | %s |" % (label(tg), name, ch, z, s(tg[q]["verdict"][()])))
        p = cols(g["points"])
        if "stationary" in p:
            ok = np.isfinite(p["stationary"])
            if ok.any():
                zmax = np.nanmax(np.abs(np.concatenate([p["drift_fn_z"], p["drift_ft_z"]])))
                print("\nStationarity of the cuts: %d of %d stationary by their own drift test (largest |drift z| %.1f)"
                      % (int(np.sum(p["stationary"][ok])), int(ok.sum()), zmax))
        print()
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.stderr.write(__doc__)
        sys.exit(2)
    sys.exit(max(one(d) for d in sys.argv[1:]))
