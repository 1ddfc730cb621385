#!/usr/bin/env bash
# Speed against accuracy of the inline co-simulation with live DEM cutters (docs/COUPLING.md §10,
# docs/PERFORMANCE.md): cases/cosim_quick.toml run as ensembles (several specimen seeds) per
# configuration of the coupling interval h, the live cutters K and the DEM fidelity (time-step
# factor; block size: the map's 18 x 6 mm block), one choice changed at a time from the base
# (h = 5e-5 s, K = 1, factor 0.2, 10 x 4 mm block), plus the map law's operating point on the
# same string (string_stability, for the map's TOB).
#   scripts/cosim_accuracy.sh OUT [NAME ...]    (default: every configuration below)
# Each run goes to OUT/NAME/seedS (its CPU time in OUT/NAME/seedS.cpu); nothing is written outside
# OUT. A finished run is skipped, an interrupted one continues from its checkpoint, so the script
# can be rerun to finish or extend a study. Then:
#   /usr/bin/python3 analysis/cosim_accuracy_table.py OUT
# Environment: SEEDS (default "1 2 3 4"), DURATION_S (simulated time per run, default 0.02),
# JOBS (concurrent runs, default 2; each on one thread), NICE (default 10),
# DRILLSIM (default build/bin/drillsim, built if missing).
# Cost: ~1.3-1.6 CPU s per simulated ms per live cutter (factor 0.2) plus set-up and warm-up, so
# the default study (40 runs) is ~42 CPU minutes, K = 7 a third of it (docs/COUPLING.md §10
# measured 49 CPU minutes with seeds 5-8 added for three h).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
# Specimens are cached inside each run's directory (OUT/NAME/seedS/specimens), never elsewhere.
unset DRILLSIM_SPECIMEN_CACHE
bin="${DRILLSIM:-$here/build/bin/drillsim}"
case_file="$here/cases/cosim_quick.toml"

if [ "${1:-}" = "--one" ]; then
  # internal: one run (called through xargs): OUT NAME SEED DURATION SETS...
  shift; out="$1"; name="$2"; seed="$3"; dur="$4"; shift 4
  dir="$out/$name/seed$seed"
  if [ -f "$dir/summary.json" ] && grep -q '"status": *"complete"' "$dir/summary.json" \
     && [ -f "$dir.cpu" ]; then
    echo "== $name seed $seed: done"; exit 0
  fi
  args=(--set "specimen.seed=$seed" --set "cosim.duration_s=$dur" --set "cosim.checkpoint_wall_s=120")
  for s in "$@"; do args+=(--set "$s"); done
  mkdir -p "$out/$name"
  echo "== $name seed $seed: $* (start $(date +%T))"
  rc=0
  /usr/bin/time -f "%U %S %e" -o "$dir.cpu.tmp" nice -n "${NICE:-10}" \
    "$bin" run "$case_file" --out "$dir" --threads 1 --quiet "${args[@]}" > "$dir.log" 2>&1 || rc=$?
  if [ "$rc" -eq 0 ]; then mv "$dir.cpu.tmp" "$dir.cpu"; else
    echo "== $name seed $seed: exit $rc (see $dir.log)" >&2; fi
  exit 0
fi

out="${1:-}"
if [ -z "$out" ] || [[ "$out" == -* ]]; then
  echo "usage: scripts/cosim_accuracy.sh OUT [NAME ...]" >&2; exit 2
fi
shift
mkdir -p "$out"
out="$(cd "$out" && pwd)"
[ -x "$bin" ] || "$here/scripts/setup.sh" "$here/build" Release
seeds="${SEEDS:-1 2 3 4}"
dur="${DURATION_S:-0.02}"
jobs="${JOBS:-2}"

# NAME|overrides. The base: h = 5e-5 s (h = 1e-4 s, cosim_quick's own, is past the accuracy
# limit the h axis shows, docs/COUPLING.md §10), K = 1, hold, dem.time_step_factor 0.2
# (dem.fidelity standard), the 10 x 4 mm block. Cheap first, K = 7 last.
b="cosim.coupling_interval_s=5e-5"
configs=(
  "base|$b"
  "h_2.5e-5|cosim.coupling_interval_s=2.5e-5"
  "h_1e-4|cosim.coupling_interval_s=1e-4"
  "h_2e-4|cosim.coupling_interval_s=2e-4"
  "h_4e-4|cosim.coupling_interval_s=4e-4"
  "dt_0.3|$b dem.time_step_factor=0.3"
  "dt_0.1|$b dem.time_step_factor=0.1"
  "block_18x6|$b specimen.width_m=0.018 specimen.height_m=0.006"
  "K_3|$b cosim.live_cutters=3"
  "K_7|$b cosim.live_cutters=7"
)
want=("$@")

# The map law on the same string at the same operating point: string_stability of a copy of the
# case without the inline tables (its TOB is the map's; a steady state has no bit-speed scatter).
if [ ${#want[@]} -eq 0 ] || [[ " ${want[*]} " == *" map "* ]]; then
  if [ ! -f "$out/map/summary.json" ]; then
    /usr/bin/python3 - "$case_file" "$out/map_case.toml" <<'EOF'
import re, sys, os
src, dst = sys.argv[1], sys.argv[2]
base = os.path.dirname(os.path.abspath(src))
lines, skip = [], False
for line in open(src):
    m = re.match(r"^\[+([^\]]+)\]+", line)
    if m:
        skip = m.group(1) in ("cosim", "rock", "specimen", "dem", "cut")
    if skip:
        continue
    line = line.replace('scene = "cosim"', 'scene = "string_stability"')
    line = re.sub(r'^(\s*(map_file|bit_file)\s*=\s*")([^"/][^"]*)"',
                  lambda g: g.group(1) + os.path.join(base, g.group(3)) + '"', line)
    lines.append(line)
open(dst, "w").write("".join(lines))
EOF
    echo "== map (string_stability of $out/map_case.toml)"
    nice -n "${NICE:-10}" "$bin" run "$out/map_case.toml" --out "$out/map" --threads 1 --quiet \
      > "$out/map.log" 2>&1 || echo "== map: failed (see $out/map.log)" >&2
  fi
fi

list="$out/jobs.txt"
: > "$list"
for c in "${configs[@]}"; do
  name="${c%%|*}"; sets="${c#*|}"
  if [ ${#want[@]} -gt 0 ] && [[ ! " ${want[*]} " == *" $name "* ]]; then continue; fi
  # (no trailing blank: xargs -L would join the next line)
  for s in $seeds; do echo "$out $name $s $dur${sets:+ $sets}" >> "$list"; done
done
# shellcheck disable=SC2016
xargs -P "$jobs" -L 1 "$0" --one < "$list"
echo "== done: /usr/bin/python3 $here/analysis/cosim_accuracy_table.py $out"
