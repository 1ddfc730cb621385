#!/usr/bin/env bash
# Run one or more dem_cut_series figure cases (cases/figures/*.toml) and draw their plots:
#   scripts/figure.sh cases/figures/fig09_doc_C.toml [more cases...]
# Outputs: out/figures/<case>/{<case>.h5, summary.json, plots/*.png}; specimens cached in
# out/specimens ($DRILLSIM_SPECIMEN_CACHE overrides). Builds Release first if
# build/bin/drillsim is missing (scripts/setup.sh). All cores: the cuts of a case run concurrently.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -eq 0 ]; then
  echo "usage: scripts/figure.sh CASE.toml [CASE.toml ...]   (see cases/figures/)" >&2
  exit 2
fi
[ -x "$here/build/bin/drillsim" ] || "$here/scripts/setup.sh" "$here/build" Release
# Figure cases share their specimens: one cache for all of them (docs/FILE_SAFETY.md).
export DRILLSIM_SPECIMEN_CACHE="${DRILLSIM_SPECIMEN_CACHE:-$here/out/specimens}"
for case in "$@"; do
  name="$(basename "$case" .toml)"
  out="$here/out/figures/$name"
  "$here/build/bin/drillsim" run "$case" --out "$out"
  /usr/bin/python3 "$here/analysis/plot_dem_cut_series.py" "$out"
done
