#!/usr/bin/env bash
# Runs every test lane: native GoogleTest (ctest), Python (pytest), and Blender (Debian's 3.4 executable and
# the bpy 4.2 / 4.5 / 5.0 venvs ./setup.sh makes in the build folder; tests/blender/run_blender_tests.sh).
#   ./run_tests.sh              all lanes on the ./setup.sh build
#   ./run_tests.sh --sanitize   the native tests rebuilt with ASan + UBSan (build-asan/)
# Exit status is non-zero when any lane fails; a summary line per lane (with its seconds) is printed at the end.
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

[[ $BUILD_DIR == /* ]] || BUILD_DIR="$ROOT/$BUILD_DIR"
declare -A status seconds
echo "== native (ctest) =="
start=$SECONDS
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS"
status[native]=$? seconds[native]=$((SECONDS - start))

echo "== python (pytest) =="
start=$SECONDS
PYTHONPATH="$BUILD_DIR/python" FT_BUILD_DIR="$BUILD_DIR" /usr/bin/python3 -m pytest -q tests/python tests/addon_core
status[python]=$? seconds[python]=$((SECONDS - start))

echo "== blender (each Blender found: executable and bpy venvs) =="
start=$SECONDS
bash tests/blender/run_blender_tests.sh "$BUILD_DIR"
status[blender]=$? seconds[blender]=$((SECONDS - start))

failed=0
for lane in native python blender; do
  if [[ ${status[$lane]} -eq 0 ]]; then result=ok; else result=FAILED; failed=1; fi
  echo "lane $lane: $result (${seconds[$lane]} s)"
done
exit $failed
