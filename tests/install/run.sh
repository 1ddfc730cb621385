#!/usr/bin/env bash
# Install the build tree into a scratch prefix, configure and build tests/install against it
# with find_package(drillsim), run the consumer. Args: BUILD_DIR SOURCE_DIR.
set -euo pipefail
build="$1"; src="$2"
work="$build/install-test"
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work.log" 2>&1 || { cat "$work.log"; exit 1; }
cmake -S "$src/tests/install" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
      -DCMAKE_BUILD_TYPE=Release > "$work.log" 2>&1 || { cat "$work.log"; exit 1; }
cmake --build "$work/consumer" > "$work.log" 2>&1 || { cat "$work.log"; exit 1; }
"$work/consumer/consumer"
