#!/usr/bin/env bash
# Blender import test for the SMPL-X BVH writer.
#
#   tests/blender/run_blender_tests.sh [BUILD_DIR]       # BUILD_DIR defaults to ./build
#   BLENDER=/path/to/blender tests/blender/run_blender_tests.sh build-bvh
#
# How it works (no CLI needed yet):
#   1. The GoogleTest BvhSmplx.WritesFileForBlender writes a known SMPL-X clip (60 frames, 30 fps) to
#      $FT_BLENDER_BVH_OUT; without that variable the test skips, so the normal suite writes nothing.
#   2. Blender (headless, factory settings) imports that file with its own BVH importer and
#      tests/blender/test_bvh_import.py checks the 55 SMPL-X bones, their parents, the action's frame
#      range and the axis conventions. Any failure exits non-zero.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build}"
blender="${BLENDER:-/usr/bin/blender}"
tests="$build/tests/ft_native_tests"
frames=60

[[ -x "$tests" ]] || { echo "error: $tests not found; build the tests first (cmake --build $build)" >&2; exit 1; }
command -v "$blender" >/dev/null || { echo "error: Blender not found at $blender (set BLENDER)" >&2; exit 1; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
bvh="$work/smplx_wave.bvh"

FT_BLENDER_BVH_OUT="$bvh" "$tests" --gtest_filter=BvhSmplx.WritesFileForBlender --gtest_brief=1
[[ -s "$bvh" ]] || { echo "error: the GoogleTest did not write $bvh" >&2; exit 1; }

"$blender" -b --factory-startup --python-exit-code 1 -P "$repo/tests/blender/test_bvh_import.py" -- "$bvh" "$frames"
echo "Blender BVH import test passed"

# 3. The Python module inside Blender: import freetalker, encode/decode real BEAT2 motion, errors as ValueError.
shared="${FT_SHARED_DIR:-$repo/../shared}"
"$blender" -b --factory-startup --python-exit-code 1 -P "$repo/tests/blender/test_module_in_blender.py" -- "$build" "$shared"
echo "Blender module test passed"

# 4. The add-on (addon/freetalker_blender): pytest inside Blender through tests/blender/run.py — register
#    cycles, the SMPL-X rig, generate with the tiny model, cancel/error leave the scene unchanged, the
#    headless CLI (Workbench frame, movie with speech), BVH/npz/FBX exports, the zip install.
FT_BUILD_DIR="$(cd "$build" && pwd)" "$blender" -b --factory-startup --python-exit-code 1 \
  -P "$repo/tests/blender/run.py" -- "$repo/tests/blender/addon" -q
echo "Blender add-on tests passed"
