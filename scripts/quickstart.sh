#!/usr/bin/env bash
# Install, build Release, run cases/quickstart.toml (the DEM-derived chain on the shipped DEM
# force map: bit torque vs RPM -> stability map -> time run) and draw its plots into
# out/quickstart/plots.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/setup.sh" "$here/build" Release
"$here/build/bin/drillsim" run "$here/cases/quickstart.toml" --out "$here/out/quickstart"
/usr/bin/python3 "$here/analysis/plot_run.py" "$here/out/quickstart"
/usr/bin/python3 "$here/analysis/plot_coupling.py" "$here/out/quickstart"
