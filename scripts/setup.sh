#!/usr/bin/env bash
# Install the Debian packages drillsim needs (only the missing ones), then configure and build.
# Usage: scripts/setup.sh [BUILD_DIR] [CMAKE_BUILD_TYPE]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
type="${2:-Release}"
pkgs=(build-essential cmake pkg-config libeigen3-dev libsundials-dev libhdf5-dev libboost-dev
      catch2 libspectra-dev libtomlplusplus-dev nlohmann-json3-dev libgsl-dev libnlopt-cxx-dev python3-numpy python3-h5py
      python3-matplotlib libopenmpi-dev openmpi-bin ffmpeg)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""; [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  echo "installing: ${missing[*]}"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi
cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE="$type"
cmake --build "$build" -j"$(nproc)"
