#!/usr/bin/python3
"""Speed against accuracy of the inline co-simulation with live DEM cutters (docs/COUPLING.md
section 10, docs/PERFORMANCE.md), from a study of scripts/cosim_accuracy.sh.

usage: /usr/bin/python3 analysis/cosim_accuracy_table.py STUDY_DIR [--skip-s S] [--paired]
                                                          [--map-against NAME] [--json FILE]

STUDY_DIR holds one directory per configuration (NAME/seedS: a cosim run, NAME/seedS.cpu: its
user, system and wall time from /usr/bin/time) and map/ (string_stability of the same string on
the map law). DEM forces scatter by +-50 % between coupling intervals, so one run is no
reference: each configuration is an ensemble over specimen seeds, and its errors are
differences of ensemble means with their standard errors.

Per run, over the coupling intervals that end after --skip-s (default 2e-3 s: the string's
response to the switch from the map's steady state to the DEM forces):
  tob        mean of the cutters' TOB (interval means) [kN m]
  rpm        mean bit speed (interval means, i.e. the bit's rotation over the window) [rpm]
  rpm_sd     standard deviation of the bit speed at the interval ends (point samples, so
             comparable across h) about its least-squares line over the window [rpm]: the
             string's response to the DEM force noise, without the drift of the mean
  doc        depth of cut per revolution the live cutters cut, sum_k W_k d_k/s_k / sum_k W_k
             (interval means; the axial result of constant-WOB drilling) [mm/rev]
  riding     share of the intervals in which that depth is below 0.25 mm/rev [%]: the cutters
             ride on crushed grains instead of cutting (docs/COUPLING.md section 10)
  energy     the run's energy-balance error (summary.json) [%]
  cost       wall s per simulated ms of the coupled loop (summary.json), and CPU s per simulated
             ms: the run's CPU time (user + system) x the loop's share of the run's wall time
Per configuration: the ensemble mean and its standard error sd/sqrt(n) (n seeds, sd with n-1).
Errors, one choice at a time from the base (the directory "base"): along h (K and the factor
as the base's) against the smallest h; along K against the largest K; along the DEM time-step
factor against the smallest factor (the base is on all three); anything else (another scheme)
against the base. Difference d = mean - mean_ref,
SE = sqrt(SE^2 + SE_ref^2) (--paired: the mean and SE of the per-seed differences over the
seeds both have), z = d / SE. The map row: the map law's TOB and bit speed (a steady state:
bit-speed sd 0) against --map-against (default: the largest K at the base's h and factor).
Prints two Markdown tables (values, errors). Exit codes: 0 ok, 2 no usable run in STUDY_DIR.
"""

import argparse
import json
import math
import os
import re
import sys
import tomllib

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.stderr.write("cosim_accuracy_table.py: needs numpy and h5py; run it with /usr/bin/python3\n")
    sys.exit(2)

from runfiles import columns, find_h5, text

RPM = 60.0 / (2.0 * math.pi)
METRICS = (("tob", "TOB [kN·m]"), ("rpm", "bit speed [rpm]"), ("rpm_sd", "bit-speed sd [rpm]"),
           ("doc", "depth [mm/rev]"), ("riding", "riding [%]"))
RIDING_MM = 0.25  # depth per revolution below which a cutter is taken to ride rather than cut
DEFAULT_FACTOR = 0.2  # dem.time_step_factor of dem.fidelity = "standard" (docs/CASES.md [dem])


def run_metrics(run_dir, skip_s=2e-3):
    """The metrics of one cosim run, or None when it is missing or not complete."""
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            summ = json.load(f)
    except (OSError, ValueError):
        return None
    if summ.get("status") != "complete" or "cosim" not in summ:
        return None
    c = summ["cosim"]
    h5 = find_h5(run_dir)
    if not h5:
        return None
    with h5py.File(h5, "r") as f:
        s = columns(f["cosim/series"])
        g = f["cosim/cutters"]
        depth = np.atleast_2d(g["mean_depth_m"][()])
        share = np.asarray(g["doc_share"][()], dtype=float)
        wobw = np.asarray(g["wob_weight_m"][()], dtype=float)
        over = text(f["case/overrides"][()]) if "case" in f and "overrides" in f["case"] else ""
        case = text(f["case/text"][()]) if "case" in f and "text" in f["case"] else ""
        desc = " ".join(text(x) for x in np.atleast_1d(g["describe"][()])) if "describe" in g else ""
    t = s["t_s"]
    keep = t > skip_s + 1e-12
    if np.count_nonzero(keep) < 3:
        return None
    doc_rev = (depth / share) @ wobw / wobw.sum()
    factor = case_value(case, over, "dem", "time_step_factor", DEFAULT_FACTOR)
    block = (case_value(case, over, "specimen", "width_m", float("nan")) * 1e3,
             case_value(case, over, "specimen", "height_m", float("nan")) * 1e3)
    grains = [int(x) for x in re.findall(r"(\d+) grains", desc)]
    dts = [float(x) for x in re.findall(r"dt ([0-9.eE+-]+) s", desc)]
    scheme = c.get("scheme", "hold")
    cpu = None
    try:
        with open(run_dir.rstrip("/") + ".cpu") as f:
            user, system, wall = (float(x) for x in f.read().split()[:3])
        loop_wall = c["wall_s_per_simulated_ms"] * c["simulated_s"] * 1e3
        cpu = (user + system) * min(1.0, loop_wall / wall) / (c["simulated_s"] * 1e3)
    except (OSError, ValueError, KeyError, ZeroDivisionError):
        pass
    return {
        "h": float(c["coupling_interval_s"]), "K": int(c["cutters"]), "factor": factor, "scheme": scheme,
        "block": block, "grains": float(np.mean(grains)) if grains else None,
        "dt_ns": float(np.mean(dts)) * 1e9 if dts else None,
        "tob": float(np.mean(s["tob_cutters_N_m"][keep])) / 1e3,
        "rpm": float(np.mean(s["omega_bit_mean_rad_s"][keep])) * RPM,
        "rpm_sd": detrended_sd(t[keep], s["omega_bit_rad_s"][keep]) * RPM,
        "doc": float(np.mean(doc_rev[keep])) * 1e3,
        "riding": float(np.mean(doc_rev[keep] < RIDING_MM * 1e-3)) * 100.0,
        "energy": float(c["energy_balance_rel_error"]) * 100.0,
        "wall_ms": float(c["wall_s_per_simulated_ms"]), "cpu_ms": cpu,
        "simulated_ms": float(c["simulated_s"]) * 1e3, "intervals": int(c["intervals"]),
    }


def detrended_sd(t, y):
    """Standard deviation of y about its least-squares line in t (n - 2 degrees of freedom)."""
    A = np.vstack([np.ones_like(t), t - t.mean()]).T
    r = y - A @ np.linalg.lstsq(A, y, rcond=None)[0]
    return float(math.sqrt(np.dot(r, r) / (len(y) - 2))) if len(y) > 2 else float("nan")


def case_value(case_text, overrides, table, key, default):
    """A real field of the run's case: its --set override (the last one), else the case text's
    [table] key, else default (the scene's default when the case does not give it)."""
    val = default
    try:
        val = float(tomllib.loads(case_text).get(table, {}).get(key, default))
    except (tomllib.TOMLDecodeError, TypeError, ValueError):
        pass
    for m in re.finditer(r"^\s*%s\.%s\s*=\s*([0-9.eE+-]+)\s*$" % (table, key), overrides, re.M):
        val = float(m.group(1))
    return val


def ensemble(values):
    """(mean, standard error of the mean, n) of a list of numbers (SE nan for n < 2)."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    n = v.size
    if n == 0:
        return float("nan"), float("nan"), 0
    se = float(np.std(v, ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
    return float(np.mean(v)), se, n


def difference(runs, ref_runs, key, paired=False):
    """(d, SE, z) of the ensemble mean of key in runs ({seed: metrics}) against ref_runs."""
    if paired:
        seeds = sorted(set(runs) & set(ref_runs))
        d, se, n = ensemble([runs[k][key] - ref_runs[k][key] for k in seeds])
    else:
        a, sa, _ = ensemble([r[key] for r in runs.values()])
        b, sb, _ = ensemble([r[key] for r in ref_runs.values()])
        d, se = a - b, math.sqrt(sa * sa + sb * sb)
    z = d / se if se > 0 else float("nan")
    return d, se, z


def load_study(study, skip_s=2e-3):
    """{NAME: {seed: metrics}} of every configuration directory with complete runs, and the list
    of the runs left out (missing, incomplete or failed)."""
    configs, left_out = {}, []
    for name in sorted(os.listdir(study)):
        d = os.path.join(study, name)
        if name == "map" or not os.path.isdir(d):
            continue
        for sd in sorted(os.listdir(d)):
            m = re.fullmatch(r"seed(\d+)", sd)
            if not m or not os.path.isdir(os.path.join(d, sd)):
                continue
            r = run_metrics(os.path.join(d, sd), skip_s)
            if r is None:
                left_out.append("%s/%s" % (name, sd))
            else:
                configs.setdefault(name, {})[int(m.group(1))] = r
    return configs, left_out


def params(runs):
    """(h, K, factor, scheme, block) of a configuration (its first run)."""
    r = next(iter(runs.values()))
    return r["h"], r["K"], r["factor"], r["scheme"], r["block"]


def _close(a, b):
    if isinstance(a, tuple):
        return all(_close(x, y) for x, y in zip(a, b))
    if not (np.isfinite(a) and np.isfinite(b)):
        return not (np.isfinite(a) or np.isfinite(b))
    return abs(a - b) <= 1e-3 * max(abs(a), abs(b))


# The axes, one choice at a time: (name, index in params(), the reference: min or max of key)
AXES = (("h", 0, min, lambda p: p[0]), ("K", 1, max, lambda p: p[1]),
        ("factor", 2, min, lambda p: p[2]), ("block", 4, max, lambda p: p[4][0] * p[4][1]))


def reference(configs):
    """The comparisons, one choice at a time: a list of (NAME, reference NAME, axis), the base's
    name, {axis: reference NAME} and the configurations in table order (axis by axis, coarse to
    fine). The base is the directory "base", else the configuration
    closest to h = 1e-4 s, K = 1, the default factor. Along each axis (the configurations equal
    to the base in every other choice) the reference is the smallest h, the largest K, the
    smallest DEM time-step factor, the largest block; every other member of the axis, the base
    included, is compared with it. A configuration on no axis (another scheme, two choices
    changed) is compared with the base."""
    if "base" in configs:
        base = "base"
    else:
        base = min(configs, key=lambda n: (abs(math.log(params(configs[n])[0] / 1e-4)), params(configs[n])[1],
                                           abs(params(configs[n])[2] - DEFAULT_FACTOR), n))
    bp = params(configs[base])
    axes, refs, pairs, order = {}, {}, [], []
    for axis, i, pick, key in AXES:
        members = []
        for n in sorted(configs):
            p = params(configs[n])
            if all(j == i or (p[j] == bp[j] if j in (1, 3) else _close(p[j], bp[j])) for j in range(5)):
                members.append(n)
        axes[axis] = members
        refs[axis] = pick(members, key=lambda n: key(params(configs[n])))
        ordered = sorted(members, key=lambda n: key(params(configs[n])), reverse=(pick is min))
        pairs += [(n, refs[axis], axis) for n in ordered if n != refs[axis]]
        order += [n for n in ordered if n not in order]
    on_axis = set().union(*axes.values())
    pairs += [(n, base, "other") for n in sorted(configs) if n not in on_axis]
    order += [n for n in sorted(configs) if n not in order]
    return pairs, base, refs, order


def fmt(m, se):
    """m +- se rounded to se's second significant digit."""
    if m is None or not np.isfinite(m):
        return "—"
    if not np.isfinite(se) or se <= 0:
        return "%.4g" % m
    dec = max(0, 1 - int(math.floor(math.log10(se))))
    return "%.*f ± %.*f" % (dec, m, dec, se)


def fmt_z(d, se, z):
    return "%s (%s)" % (fmt(d, se), "%+.1f" % z if np.isfinite(z) else "—")


def load_map(study):
    try:
        with open(os.path.join(study, "map", "summary.json")) as f:
            p = json.load(f)["string_stability"]["point"]
        return {"tob": p["tob_N_m"] / 1e3, "rpm": p["rpm"], "rpm_sd": 0.0}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def tables(configs, left_out, map_pt=None, paired=False, map_against=None, skip_s=2e-3):
    """The two Markdown tables (and a dict of every number) of a loaded study."""
    pairs, base, axis_refs, names = reference(configs)
    res = {"base": base, "skip_s": skip_s, "paired": paired, "configs": {}}
    lines = ["| configuration | h [s] | K | block [mm] (grains) | dt factor (dt [ns]) | seeds | wall s / sim. ms | "
             "CPU s / sim. ms | " + " | ".join(lab for _, lab in METRICS) + " | energy balance [%] |",
             "|" + " --- |" * (9 + len(METRICS))]
    for n in names:
        runs = configs[n]
        h, k, f, s, b = params(runs)
        row = {"h": h, "K": k, "factor": f, "scheme": s, "block_mm": b, "seeds": sorted(runs)}
        g, _, _ = ensemble([r["grains"] for r in runs.values()])
        dt, _, _ = ensemble([r["dt_ns"] for r in runs.values()])
        row["grains"], row["dt_ns"] = g, dt
        cells = ["`%s`%s" % (n, "" if s == "hold" else " (%s)" % s), "%.3g" % h, str(k),
                 "%g × %g (%s)" % (b[0], b[1], "%.0f" % g if np.isfinite(g) else "—"),
                 "%.2g (%s)" % (f, "%.2f" % dt if np.isfinite(dt) else "—"), str(len(runs))]
        for key in ("wall_ms", "cpu_ms"):
            m, se, _ = ensemble([r[key] for r in runs.values()])
            row[key] = (m, se)
            cells.append("%.1f" % m if np.isfinite(m) else "—")
        for key, _ in METRICS + (("energy", ""),):
            m, se, cnt = ensemble([r[key] for r in runs.values()])
            row[key] = (m, se)
            cells.append(fmt(m, se))
        res["configs"][n] = row
        lines.append("| " + " | ".join(cells) + " |")
    t1 = "\n".join(lines)
    lines = ["| configuration | against | " + " | ".join("Δ " + lab + " (z)" for _, lab in METRICS)
             + " | cost ratio |",
             "|" + " --- |" * (3 + len(METRICS))]
    res["errors"] = []
    for n, ref, axis in pairs:
        cells = ["`%s`" % n, "`%s`" % ref]
        err = {"config": n, "against": ref, "axis": axis}
        for key, _ in METRICS:
            d, se, z = difference(configs[n], configs[ref], key, paired)
            err[key] = (d, se, z)
            cells.append(fmt_z(d, se, z))
        c_n, c_r = res["configs"][n]["cpu_ms"][0], res["configs"][ref]["cpu_ms"][0]
        if not (np.isfinite(c_n) and np.isfinite(c_r)):
            c_n, c_r = res["configs"][n]["wall_ms"][0], res["configs"][ref]["wall_ms"][0]
        err["cost_ratio"] = c_n / c_r
        res["errors"].append(err)
        cells.append("%.2f" % (c_n / c_r))
        lines.append("| " + " | ".join(cells) + " |")
    if map_pt:
        against = map_against or axis_refs["K"]
        cells = ["map law", "`%s`" % against]
        res["map"] = dict(map_pt, against=against)
        for key, _ in METRICS:
            if key not in map_pt:
                cells.append("—")
                continue
            m, se, _ = ensemble([r[key] for r in configs[against].values()])
            d = map_pt[key] - m
            z = d / se if se > 0 else float("nan")
            res["map"]["d_" + key] = (d, se, z)
            cells.append(fmt_z(d, se, z))
        cells.append("—")
        lines.append("| " + " | ".join(cells) + " |")
    t2 = "\n".join(lines)
    notes = ["Window: intervals ending after %.3g s. %s differences; z = Δ / SE." %
             (skip_s, "Paired (per-seed)" if paired else "Unpaired")]
    if left_out:
        notes.append("Left out (missing, incomplete or failed): " + ", ".join(left_out) + ".")
    res["left_out"] = left_out
    return t1, t2, "\n".join(notes), res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("study")
    ap.add_argument("--skip-s", type=float, default=2e-3)
    ap.add_argument("--paired", action="store_true")
    ap.add_argument("--map-against", default=None)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    if not os.path.isdir(a.study):
        sys.stderr.write("cosim_accuracy_table.py: %s is not a directory\n" % a.study)
        return 2
    configs, left_out = load_study(a.study, a.skip_s)
    if not configs:
        sys.stderr.write("cosim_accuracy_table.py: no complete cosim run in %s/NAME/seedS\n" % a.study)
        return 2
    if a.map_against and a.map_against not in configs:
        sys.stderr.write("cosim_accuracy_table.py: --map-against %s: no such configuration\n" % a.map_against)
        return 2
    t1, t2, notes, res = tables(configs, left_out, load_map(a.study), a.paired, a.map_against, a.skip_s)
    print(t1)
    print()
    print(t2)
    print()
    print(notes)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
