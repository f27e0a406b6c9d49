cmake_minimum_required(VERSION 3.20)
project(freetalker VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FT_BUILD_PYTHON "Build the pybind11 module freetalker._native" ON)
option(FT_BUILD_BENCHMARKS "Build benchmark programs" ON)
option(FT_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(FT_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# fuzz_model_file needs the torch engine: with this on, the FT_FUZZ build also builds freetalker_engine,
# our sources instrumented like the core and libtorch (a prebuilt system library) linked as it is.
option(FT_FUZZ_ENGINE "With FT_FUZZ and FT_WITH_TORCH: also build the engine and fuzz_model_file" OFF)
option(FT_WITH_TORCH "Find libtorch (the diffusion engine needs it)" ON)

if(FT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FT_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  # UBSan findings must stop the run like ASan's do, or libFuzzer never saves the input that caused them.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# Debian's libzip CMake config insists on the zipcmp tools (libzip-tools); pkg-config needs only the library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# Audio conditions (DESIGN §6): decoding, resampling, pitch/onsets, spectra. CLIP's BPE pre-tokeniser
# needs Unicode letter/number classes, which PCRE2 provides.
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(AUBIO REQUIRED IMPORTED_TARGET aubio)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
pkg_check_modules(PCRE2 REQUIRED IMPORTED_TARGET libpcre2-8)
pkg_check_modules(UTF8PROC REQUIRED IMPORTED_TARGET libutf8proc)   # WordPiece tokenizer: NFD, categories
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)   # `freetalker eval` plots (pngcairo)
find_package(ZLIB REQUIRED)
if(FT_WITH_TORCH)
  # Debian's libtorch-dev; the torch-free core below does not link it.
  find_package(Torch REQUIRED)
  # Sampling splits a batch over the cores in an OpenMP team (engine/threads.h); the same libgomp as torch's.
  find_package(OpenMP COMPONENTS CXX)
endif()

# Where the core looks for assets/ when no path is given (overridable at run time by FREETALKER_ASSETS).
set(FT_ASSETS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/assets")
set(FT_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "the shared/ folder with real data for tests")

# The pipeline's stages, one folder each under native/include/freetalker/, native/src/ and tests/native/
# (docs/ARCHITECTURE.md). Torch is allowed only in the last two, which build the engine library.
set(FT_CORE_STAGES base motion io conditions timeline data choreo eval)
set(FT_TORCH_STAGES engine train)
add_subdirectory(native)
if(FT_BUILD_PYTHON AND NOT FT_FUZZ)
  add_subdirectory(python)
endif()
if(FT_BUILD_TESTS AND NOT FT_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FT_BUILD_BENCHMARKS AND NOT FT_FUZZ AND NOT FT_SANITIZE)
  add_subdirectory(benchmarks)
endif()
