#!/usr/bin/env bash
# One-command setup on Debian 12: installs every package FreeTalker needs, then configures and builds.
# Idempotent: packages already present are skipped and the CMake build is incremental.
set -euo pipefail
cd "$(dirname "$0")"

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev nlohmann-json3-dev libcli11-dev libfmt-dev libzip-dev zlib1g-dev
  libtorch-dev libopenblas0-openmp
  libsndfile1-dev libsoxr-dev libaubio-dev libfftw3-dev libpcre2-dev
  espeak-ng praat   # test speech and the reference pitch tracker the audio tests compare against
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3-matplotlib   # tools/render_contact_sheet.py (the choreographer contact sheet in docs/images/)
  libplplot-dev plplot-driver-cairo   # `freetalker eval` writes its PNG plots with PLplot's pngcairo device
  libgtest-dev
  clang-14 libclang-rt-14-dev
  blender
  xvfb   # a virtual display: tests/blender/addon/test_modal_ui.py runs the add-on's modal operator in a window
  python3-torch   # benchmarks/bench_sampler.py compares against a Python torch loop (never imported by Blender)
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all ${#PACKAGES[@]} packages present"
fi

BUILD_DIR=${FT_BUILD_DIR:-build}
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3
fi
cmake --build "$BUILD_DIR" -j"$(nproc)"
echo "setup: done (build in $BUILD_DIR/)"
