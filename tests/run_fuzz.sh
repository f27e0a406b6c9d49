#!/usr/bin/env bash
# Runs one libFuzzer target for N seconds on a scratch copy of its seed corpus.
#   tests/run_fuzz.sh npy 600     # fuzz_npy: parse_npy + parse_npz
#   tests/run_fuzz.sh bvh 600     # fuzz_bvh: parse_bvh
#   tests/run_fuzz.sh audio 600   # fuzz_audio: decode_audio_bytes + compute_audio_features
# Builds build-fuzz/ with clang-14 (ASan + UBSan + libFuzzer) on first use. Crashing inputs land in
# fuzz-artifacts/<target>/; turn each into a regression test in tests/native/.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: tests/run_fuzz.sh npy|bvh|audio SECONDS}
seconds=${2:-60}
[[ -d tests/fuzz_corpus/$target ]] || { echo "no seed corpus tests/fuzz_corpus/$target" >&2; exit 2; }
if [[ ! -f build-fuzz/CMakeCache.txt ]]; then
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DFT_FUZZ=ON \
    -DFT_WITH_TORCH=OFF -DFT_BUILD_PYTHON=OFF -DFT_BUILD_TESTS=OFF
fi
cmake --build build-fuzz --target "fuzz_$target"
corpus=$(mktemp -d)
cp -r "tests/fuzz_corpus/$target/." "$corpus/"
mkdir -p "fuzz-artifacts/$target"
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp  # leaks inside libvorbis on damaged Ogg files
exec build-fuzz/fuzz/"fuzz_$target" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
  -artifact_prefix="fuzz-artifacts/$target/" -print_final_stats=1 "$corpus"
