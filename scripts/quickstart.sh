#!/usr/bin/env bash
# Install, build Release, run cases/quickstart.toml (the DEM-derived chain on the shipped
# steady-state DEM force map: bit torque vs RPM with its error -> stability map with
# P(unstable) -> time run) and cases/hfto_quick.toml (the analytic law: the 62 Hz BHA mode
# grows), draw their plots into OUT/plots and print both verdicts.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/setup.sh" "$here/build" Release
"$here/build/bin/drillsim" run "$here/cases/quickstart.toml" --out "$here/out/quickstart"
"$here/build/bin/drillsim" plot "$here/out/quickstart" > /dev/null
"$here/build/bin/drillsim" run "$here/cases/hfto_quick.toml" --out "$here/out/hfto_quick"
"$here/build/bin/drillsim" plot "$here/out/hfto_quick" > /dev/null
echo
/usr/bin/python3 "$here/analysis/verdict.py" "$here/out/quickstart" "$here/out/hfto_quick"
