#!/usr/bin/env bash
# The add-on's headless demo: a 12 s talk (wave, speech with gestures, bow) generated inside Blender.
#
#   assets/examples/run_addon_demo.sh [OUT_DIR] [extra cli.py options, e.g. --steps 1000 --engine EEVEE]
#
# Synthesises the speech with espeak-ng (nothing recorded is committed), copies addon_demo.json next
# to it, and runs `blender -b -P addon/freetalker_blender/cli.py`, which writes OUT_DIR/demo.blend,
# a Workbench preview OUT_DIR/demo.mp4 (640x360, speech muxed in) and OUT_DIR/demo.bvh.
# OUT_DIR defaults to build-addon/demo (git-ignored). It uses the bundled default model
# (assets/models/default.ftm; docs/MODEL.md says what it can and cannot do) unless --model names one.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
out="${1:-$repo/build-addon/demo}"
shift || true
blender="${BLENDER:-/usr/bin/blender}"
mkdir -p "$out"
out="$(cd "$out" && pwd)"

espeak-ng -s 150 -w "$out/addon_demo_speech.wav" \
  "Good morning everyone. Today I want to show you how a speaker moves while talking."
cp "$repo/assets/examples/addon_demo.json" "$out/addon_demo.json"

# The native module comes from the repository build unless FREETALKER_PYTHON says otherwise.
export FREETALKER_PYTHON="${FREETALKER_PYTHON:-$repo/${FT_BUILD_DIR:-build}/python}"
"$blender" -b --factory-startup -P "$repo/addon/freetalker_blender/cli.py" -- "$out/addon_demo.json" \
  --save "$out/demo.blend" --render "$out/demo.mp4" --engine WORKBENCH --resolution 640x360 \
  --bvh "$out/demo.bvh" "$@"
echo "demo: wrote $out/demo.blend, $out/demo.mp4 and $out/demo.bvh"
