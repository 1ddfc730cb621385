#!/usr/bin/env bash
# The test suite under AddressSanitizer + UndefinedBehaviorSanitizer (.ci/run calls it after
# scripts/test.sh): a RelWithDebInfo build with -DDRILLSIM_SANITIZE=ON in build-asan/ (no
# benchmarks), then every CTest test with leak detection on and the first error fatal.
# Measured on the 2-core CI machine: docs/PERFORMANCE.md ("Sanitizer build").
# Usage: scripts/test_sanitize.sh [BUILD_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build-asan}"
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDRILLSIM_SANITIZE=ON -DDRILLSIM_BUILD_BENCH=OFF
cmake --build "$build" -j"$(nproc)"
# exitcode=99: a sanitizer error is never mistaken for a run's own exit code (1, 2, 130, 143).
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:exitcode=99:strict_string_checks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$here/scripts/sanitizer/lsan.supp"
mpi_test="MPI ranks"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -E "$mpi_test"
# OpenMPI keeps allocations of its dlopen'ed components after MPI_Finalize (reported as leaks in
# unloaded modules that no suppression can name): the 2-rank test runs with ASan and UBSan but
# without leak detection.
ASAN_OPTIONS="${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0}" ctest --test-dir "$build" --output-on-failure -R "$mpi_test"
