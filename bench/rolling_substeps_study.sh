#!/usr/bin/env bash
# The rolling springs' time step: the default rolling sub-steps (dem.rolling_substeps = 0) against
# the single-rate scheme (= 1) on what the rock is used for: UCS, E and ν of the standard UCS
# specimen over 4 specimens (seeds 1-4), and the default 8 mm cut (cases/dem_cut.toml) over 3
# specimens (seeds 7-9). Prints one table row per run and the ensemble means with their standard
# errors (docs/PERFORMANCE.md, "The rolling springs' time step").
# Usage: bench/rolling_substeps_study.sh [BUILD_DIR] [OUT_DIR]   (Release build; ~15 min on one core)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
out="${2:-$here/out/rolling_substeps_study}"
bin="$build/bin/drillsim"
mkdir -p "$out"
for sub in 0 1; do
  for seed in 1 2 3 4; do
    "$bin" run "$here/cases/dem_ucs.toml" --quiet --threads 1 --out "$out/ucs_sub${sub}_seed${seed}" \
      --set dem.rolling_substeps=$sub --set specimen.seed=$seed
  done
  for seed in 7 8 9; do
    "$bin" run "$here/cases/dem_cut.toml" --quiet --threads 1 --out "$out/cut_sub${sub}_seed${seed}" \
      --set dem.rolling_substeps=$sub --set specimen.seed=$seed --set cut.domain=finite_block --set cut.cuttings_removal=false
  done
done
/usr/bin/python3 - "$out" <<'PY'
import json, math, sys, glob, os
out = sys.argv[1]
def load(p):
    return json.load(open(os.path.join(p, "summary.json")))
def stats(v):
    m = sum(v) / len(v)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
    return m, sd / math.sqrt(len(v))
rows = {}
print("run                      UCS_MPa  E_t_GPa   nu     steps    wall_s")
for sub in (0, 1):
    for seed in (1, 2, 3, 4):
        d = load(f"{out}/ucs_sub{sub}_seed{seed}")["dem_ucs"]
        rows.setdefault(("ucs", sub), []).append((d["ucs_Pa"] / 1e6, d["youngs_modulus_tangent_Pa"] / 1e9, d["poisson_ratio"], d["wall_time_s"]))
        print(f"ucs sub={sub} seed={seed}        {d['ucs_Pa']/1e6:7.1f} {d['youngs_modulus_tangent_Pa']/1e9:8.2f} {d['poisson_ratio']:6.3f} {d['steps']:9.0f} {d['wall_time_s']:8.1f}")
print("run                      Fn_kN_m  Ft_kN_m  (window SE)      steps    cut_wall_s")
for sub in (0, 1):
    for seed in (7, 8, 9):
        d = load(f"{out}/cut_sub{sub}_seed{seed}")["dem_cut"]
        rows.setdefault(("cut", sub), []).append((d["fn_mean_N_m"] / 1e3, d["ft_mean_N_m"] / 1e3, d["cut_wall_s"]))
        print(f"cut sub={sub} seed={seed}        {d['fn_mean_N_m']/1e3:7.0f} {d['ft_mean_N_m']/1e3:8.0f}  ({d['fn_mean_N_m_se']/1e3:.0f}, {d['ft_mean_N_m_se']/1e3:.0f}) {d['steps']:10.0f} {d['cut_wall_s']:8.1f}")
print()
print("ensemble means +- SE (specimen to specimen), sub-steps (0) against single rate (1); z = difference / combined SE")
for what, names in (("ucs", ("UCS_MPa", "E_t_GPa", "nu", "wall_s")), ("cut", ("Fn_kN_m", "Ft_kN_m", "cut_wall_s"))):
    for q, name in enumerate(names):
        a = stats([r[q] for r in rows[(what, 0)]])
        b = stats([r[q] for r in rows[(what, 1)]])
        z = (a[0] - b[0]) / math.hypot(a[1], b[1]) if a[1] > 0 or b[1] > 0 else float("nan")
        print(f"{what} {name:11s} sub-steps {a[0]:9.3f} +- {a[1]:7.3f}   single rate {b[0]:9.3f} +- {b[1]:7.3f}   ratio {a[0]/b[0]:6.3f}  z {z:+5.2f}")
PY
