#!/usr/bin/env bash
# Install, build and run the whole test suite through CTest (plus the analysis self-tests).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/setup.sh" "$here/build" Release
ctest --test-dir "$here/build" --output-on-failure -j"$(nproc)"
/usr/bin/python3 "$here/analysis/test_plot.py"
/usr/bin/python3 "$here/analysis/test_plot_run.py"
/usr/bin/python3 "$here/analysis/test_plot_dem.py"
/usr/bin/python3 "$here/analysis/test_plot_cutter_test.py"
/usr/bin/python3 "$here/analysis/test_plot_coupling.py"
/usr/bin/python3 "$here/analysis/test_plot_dem_cut_series.py"
/usr/bin/python3 "$here/analysis/test_speed_accuracy_table.py"
/usr/bin/python3 "$here/analysis/test_plot_cut_snapshots.py"
/usr/bin/python3 "$here/analysis/test_steady_cut_table.py"
/usr/bin/python3 "$here/analysis/test_verdict.py"
/usr/bin/python3 "$here/analysis/test_cosim_hfto.py"
/usr/bin/python3 "$here/analysis/test_cosim_accuracy_table.py"
/usr/bin/python3 "$here/analysis/test_plot_calibrate.py"
