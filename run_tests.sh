#!/usr/bin/env bash
# Runs every test lane: native GoogleTest (ctest), Python (pytest), and Blender (blender -b).
#   ./run_tests.sh              all lanes on the ./setup.sh build
#   ./run_tests.sh --sanitize   the native tests rebuilt with ASan + UBSan (build-asan/)
# Exit status is non-zero when any lane fails; a summary line per lane is printed at the end.
set -uo pipefail
cd "$(dirname "$0")"
ROOT=$PWD
BUILD_DIR=${FT_BUILD_DIR:-build}
JOBS=$(nproc)

if [[ ${1:-} == "--sanitize" ]]; then
  set -e
  if [[ ! -f build-asan/CMakeCache.txt ]]; then
    cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFT_SANITIZE=ON -DFT_BUILD_PYTHON=OFF \
      -DFT_BUILD_BENCHMARKS=OFF -DFT_WITH_TORCH=OFF -DPython_EXECUTABLE=/usr/bin/python3
  fi
  cmake --build build-asan -j"$JOBS"
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  export LSAN_OPTIONS=suppressions=$ROOT/tests/lsan.supp  # leaks inside libvorbis on damaged files
  ctest --test-dir build-asan --output-on-failure -j"$JOBS"
  exit 0
fi

if [[ ! -x "$BUILD_DIR/tests/ft_native_tests" ]]; then
  echo "run_tests: no build in $BUILD_DIR/ — run ./setup.sh first" >&2
  exit 1
fi
cmake --build "$BUILD_DIR" -j"$JOBS" >/dev/null || { echo "run_tests: build failed" >&2; exit 1; }

declare -A status
echo "== native (ctest) =="
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"
status[native]=$?

echo "== python (pytest) =="
PYTHONPATH="$ROOT/$BUILD_DIR/python" FT_BUILD_DIR="$ROOT/$BUILD_DIR" /usr/bin/python3 -m pytest -q tests/python tests/addon_core
status[python]=$?

echo "== blender (blender -b) =="
bash tests/blender/run_blender_tests.sh "$ROOT/$BUILD_DIR"
status[blender]=$?

failed=0
for lane in native python blender; do
  if [[ ${status[$lane]} -eq 0 ]]; then echo "lane $lane: ok"; else echo "lane $lane: FAILED"; failed=1; fi
done
exit $failed
