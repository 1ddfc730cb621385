#!/usr/bin/env bash
# Studies of the default cut (docs/RESULTS.md): a dem_cut_series case run as the reference and
# again with one choice changed at a time (--set), each in the same specimens.
#   scripts/cut_study.sh STUDY [NAME ...]   (default: all variants; out: out/studies/STUDY/NAME)
# STUDY:
#   speed_accuracy  cases/studies/speed_accuracy.toml: three other specimens (seeds 10-12), dt
#                   factor, grain size, block length and height, cut length (~45 min on two cores)
#   pressure        the same cut at 6.9 MPa and at 0 (specimen relaxed at the same pressure; at 0
#                   the block glued to the rig, clamp_to_walls, and once without: p_0_free), the
#                   reference glued too, and the 20 mm cut at 0 (~25 min on two cores)
#   steady          30 mm cuts in the steady-state domain: reference, clamped walls, cuttings
#                   height 0.5 and 2 DOC; and the finite block with cuttings removal (~1 h on two cores)
# Then: /usr/bin/python3 analysis/speed_accuracy_table.py out/studies/STUDY
# DRILLSIM=path runs another build of drillsim (default build/bin/drillsim, built if missing).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
study="${1:-}"
case "$study" in
  speed_accuracy)
    variants=(
      "reference|"
      "reference_s10|specimen.seed=10"
      "dt_0.4|dem.time_step_factor=0.4"
      "dt_0.1|dem.time_step_factor=0.1"
      "dt_0.4_s10|dem.time_step_factor=0.4 specimen.seed=10"
      "dt_0.1_s10|dem.time_step_factor=0.1 specimen.seed=10"
      "grain_375um|rock.radius_m=3.75e-4 rock.radius_spread_m=9.375e-5 cut.allow_shallow_cut=true"
      "grain_225um|rock.radius_m=2.25e-4 rock.radius_spread_m=5.625e-5"
      "block_h12|specimen.height_m=0.012"
      "block_l28|specimen.width_m=0.028"
      "cut_20mm|specimen.width_m=0.028 cut.cut_length_m=0.02"
    ) ;;
  pressure)
    variants=(
      "reference|"
      "p_6.9MPa|cut.pressure_Pa=6.89e6 specimen.confining_pressure_Pa=6.89e6"
      "clamped|cut.clamp_to_walls=true"
      "p_0|cut.pressure_Pa=0 specimen.confining_pressure_Pa=0 cut.clamp_to_walls=true"
      "p_0_free|cut.pressure_Pa=0 specimen.confining_pressure_Pa=0"
      "p_0_h12|cut.pressure_Pa=0 specimen.confining_pressure_Pa=0 cut.clamp_to_walls=true specimen.height_m=0.012"
      "cut_20mm_p0|specimen.width_m=0.028 cut.cut_length_m=0.02 cut.pressure_Pa=0 specimen.confining_pressure_Pa=0 cut.clamp_to_walls=true"
    ) ;;
  steady)
    # 30 mm cuts in the steady-state domain (conveyor + cuttings removal, docs/STEADY_CUTTING.md),
    # the cuttings height and the clamped walls varied; finite_removal: the seed's finite block
    # (28 mm, 20 mm cut) with cuttings removal only, against speed_accuracy's cut_20mm (~1 h on two cores)
    c="cut.domain=\"conveyor\" cut.cuttings_removal=true cut.cut_length_m=0.03"
    variants=(
      "steady_ref|$c"
      "finite_removal|specimen.width_m=0.028 cut.cut_length_m=0.02 cut.cuttings_removal=true"
      "steady_clamped|$c cut.clamp_to_walls=true"
      "steady_h0.5|$c cut.cuttings_height_m=0.75e-3"
      "steady_h2|$c cut.cuttings_height_m=3e-3"
    ) ;;
  *) echo "usage: scripts/cut_study.sh speed_accuracy|pressure|steady [NAME ...]" >&2; exit 2 ;;
esac
shift
bin="${DRILLSIM:-$here/build/bin/drillsim}"
# The variants reuse the specimens of the reference: one cache for the study (docs/FILE_SAFETY.md).
export DRILLSIM_SPECIMEN_CACHE="${DRILLSIM_SPECIMEN_CACHE:-$here/out/specimens}"
[ -x "$bin" ] || "$here/scripts/setup.sh" "$here/build" Release
out="$here/out/studies/$study"
want=("$@")
for v in "${variants[@]}"; do
  name="${v%%|*}"; sets="${v#*|}"
  if [ ${#want[@]} -gt 0 ] && [[ ! " ${want[*]} " == *" $name "* ]]; then continue; fi
  args=()
  for s in $sets; do args+=(--set "$s"); done
  echo "== $study/$name ${sets}"
  "$bin" run "$here/cases/studies/speed_accuracy.toml" --out "$out/$name" --quiet ${args[@]+"${args[@]}"} \
    --set "cut_series.figure=\"$study: $name\""
done
