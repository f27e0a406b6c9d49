#!/usr/bin/env bash
# Runs libFuzzer targets for N seconds each on a scratch copy of their seed corpora.
#   tests/run_fuzz.sh npy 600         # fuzz_npy: parse_npy + parse_npz
#   tests/run_fuzz.sh bvh 600         # fuzz_bvh: parse_bvh
#   tests/run_fuzz.sh audio 600       # fuzz_audio: decode_audio_bytes + compute_audio_features
#   tests/run_fuzz.sh timeline 600    # fuzz_timeline: parse_timeline_text, timeline_to_json, plan_timeline
#   tests/run_fuzz.sh smartbody 600   # fuzz_smartbody: .sk/.skm readers + smartbody_bvh
#   tests/run_fuzz.sh asf_amc 600     # fuzz_asf_amc: parse_asf + parse_amc + asf_amc_bvh
#   tests/run_fuzz.sh model_file 600  # fuzz_model_file: load_model (.ftm), which needs the torch engine
#   tests/run_fuzz.sh all 600         # every target above in turn, 600 s each; fails if any found something
# Builds build-fuzz/ (or $FT_FUZZ_BUILD) with clang-14 (ASan + UBSan + libFuzzer) on first use; model_file
# turns on FT_WITH_TORCH and FT_FUZZ_ENGINE there, which also builds the engine (minutes). Crashing inputs
# land in fuzz-artifacts/<target>/; turn each into a regression test in tests/native/. Extra arguments
# after SECONDS go to libFuzzer (e.g. -seed=1). tests/fuzz_corpus/<target>.dict, when present, is passed as -dict.
set -euo pipefail
cd "$(dirname "$0")/.."
targets=(npy bvh audio timeline smartbody asf_amc model_file)
target=${1:?usage: tests/run_fuzz.sh npy|bvh|audio|timeline|smartbody|asf_amc|model_file|all SECONDS [libFuzzer options]}
seconds=${2:-60}
shift $(($# < 2 ? $# : 2))
build=${FT_FUZZ_BUILD:-build-fuzz}

configure() {
  if [[ ! -f $build/CMakeCache.txt ]]; then
    cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DFT_FUZZ=ON \
      -DFT_WITH_TORCH=OFF -DFT_BUILD_PYTHON=OFF -DFT_BUILD_TESTS=OFF
  fi
  if [[ $1 == model_file ]] && ! grep -q '^FT_FUZZ_ENGINE:BOOL=ON' "$build/CMakeCache.txt"; then
    cmake -S . -B "$build" -DFT_WITH_TORCH=ON -DFT_FUZZ_ENGINE=ON
  fi
}

# Runs one target; its exit status is libFuzzer's (non-zero when it found a crash, leak or timeout).
run_one() {
  local name=$1
  shift
  [[ -d tests/fuzz_corpus/$name ]] || { echo "no seed corpus tests/fuzz_corpus/$name" >&2; return 2; }
  configure "$name"
  cmake --build "$build" --target "fuzz_$name"
  local corpus dict=()
  corpus=$(mktemp -d)
  cp -r "tests/fuzz_corpus/$name/." "$corpus/"
  rm -f "$corpus/SOURCES.md"  # provenance notes, not an input
  [[ -f tests/fuzz_corpus/$name.dict ]] && dict=(-dict="tests/fuzz_corpus/$name.dict")
  mkdir -p "fuzz-artifacts/$name"
  # The suppressions cover leaks inside libvorbis on damaged Ogg files.
  LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp \
    "$build/fuzz/fuzz_$name" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
    -artifact_prefix="fuzz-artifacts/$name/" -print_final_stats=1 "${dict[@]}" "$@" "$corpus"
}

if [[ $target != all ]]; then
  run_one "$target" "$@"
  exit
fi
failed=()
for name in "${targets[@]}"; do
  echo "=== fuzz_$name, $seconds s ==="
  run_one "$name" "$@" || failed+=("$name")
done
if ((${#failed[@]})); then
  echo "findings (see fuzz-artifacts/): ${failed[*]}" >&2
  exit 1
fi
