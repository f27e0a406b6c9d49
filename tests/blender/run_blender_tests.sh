#!/usr/bin/env bash
# The Blender lane: every Blender found here runs the same three checks, and one line per version says
# how it went (passed / failed / skipped, why skipped, seconds). Any failing Blender fails the lane.
#
#   tests/blender/run_blender_tests.sh [BUILD_DIR]       # BUILD_DIR defaults to ./build
#   BLENDER=/path/to/blender tests/blender/run_blender_tests.sh build
#
# The Blenders: the executable $BLENDER (default /usr/bin/blender, Debian's 3.4), and Blender as a Python
# module in each venv BUILD_DIR/blender-venvs/bpy-*/ (./setup.sh installs 4.2 LTS, 4.5 LTS and 5.0 from
# PyPI). The checks, in each:
#   1. Blender's own BVH importer reads a known SMPL-X clip written by the GoogleTest
#      BvhSmplx.WritesFileForBlender (to $FT_BLENDER_BVH_OUT; without it the test writes nothing):
#      tests/blender/test_bvh_import.py checks the 55 bones, parents, frame range and axes.
#   2. The Python module inside Blender: import freetalker, encode/decode real BEAT2 motion, errors as
#      ValueError (tests/blender/test_module_in_blender.py).
#   3. The add-on (addon/freetalker_blender): pytest inside Blender through tests/blender/run.py — register
#      cycles, the SMPL-X rig, generate with the tiny model, actions and slots, cancel/undo/errors leave the
#      scene as it was, the headless CLI (Workbench frame, movie with speech), exports, the zip, extension
#      and symlink installs. What a Blender lacks (a window, audio) is skipped with the reason.
set -uo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:-$repo/build}" && pwd)" || { echo "error: no build folder ${1:-$repo/build}" >&2; exit 1; }
tests="$build/tests/ft_native_tests"
shared="${FT_SHARED_DIR:-$repo/../shared}"
frames=60

[[ -x "$tests" ]] || { echo "error: $tests not found; build the tests first (cmake --build $build)" >&2; exit 1; }

# Each Blender as "kind path": exe = a Blender executable, bpy = a Python with Blender's bpy module.
blenders=()
executable="${BLENDER:-/usr/bin/blender}"
if command -v "$executable" >/dev/null; then
  blenders+=("exe $(command -v "$executable")")
else
  echo "note: no Blender executable at $executable (set BLENDER)"
fi
for python in "$build"/blender-venvs/bpy-*/bin/python; do
  [[ -x "$python" ]] && blenders+=("bpy $python")
done
((${#blenders[@]})) || { echo "error: no Blender to test (no $executable, no $build/blender-venvs)" >&2; exit 1; }
[[ -d "$build/blender-venvs" ]] || echo "note: no bpy venvs in $build/blender-venvs: ./setup.sh installs 4.2, 4.5 and 5.0"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
bvh="$work/smplx_wave.bvh"
FT_BLENDER_BVH_OUT="$bvh" "$tests" --gtest_filter=BvhSmplx.WritesFileForBlender --gtest_brief=1 >/dev/null
[[ -s "$bvh" ]] || { echo "error: the GoogleTest did not write $bvh" >&2; exit 1; }

# in_blender KIND PATH SCRIPT [ARGS…]: run SCRIPT headless in that Blender, ARGS after "--".
in_blender() {
  local kind=$1 path=$2 script=$3
  shift 3
  if [[ $kind == exe ]]; then
    "$path" -b --factory-startup --python-exit-code 1 -P "$script" -- "$@"
  else  # the module has no --factory-startup: user folders of its own keep the machine's settings out
    BLENDER_USER_RESOURCES="$work/user-$(basename "$(dirname "$(dirname "$path")")")" "$path" "$script" -- "$@"
  fi
}

lines=()
failed=0
for entry in "${blenders[@]}"; do
  read -r kind path <<<"$entry"
  echo "== Blender: $path ($kind)"
  start=$SECONDS
  problems=()
  in_blender "$kind" "$path" "$repo/tests/blender/test_bvh_import.py" "$bvh" "$frames" || problems+=("BVH import")
  in_blender "$kind" "$path" "$repo/tests/blender/test_module_in_blender.py" "$build" "$shared" || problems+=("module")
  summary="$work/summary.json"
  rm -f "$summary"
  FT_BUILD_DIR="$build" FT_BLENDER_SUMMARY="$summary" \
    in_blender "$kind" "$path" "$repo/tests/blender/run.py" "$repo/tests/blender/addon" -q -rs || problems+=("add-on")
  line=$(/usr/bin/python3 - "$summary" "$kind" "$path" "$((SECONDS - start))" "${problems[*]:-}" <<'EOF'
import json, sys
path, kind, where, seconds, problems = sys.argv[1:]
try:
    s = json.load(open(path))
except (OSError, ValueError):
    s = {"blender": where, "passed": 0, "failed": 0, "skipped": 0, "skips": ["(no add-on summary: pytest did not finish)"]}
what = "executable" if kind == "exe" else "bpy module"
status = "FAILED (" + problems + ")" if problems else "ok"
print(f"Blender {s['blender']} ({what}): {status}; add-on tests {s['passed']} passed, {s['failed']} failed, "
      f"{s['skipped']} skipped; {seconds} s")
for reason in s["skips"]:
    print(f"    skipped {reason}")
EOF
)
  ((${#problems[@]})) && failed=1
  lines+=("$line")
done

echo "== Blender lane: one line per Blender"
printf '%s\n' "${lines[@]}"
exit $failed
