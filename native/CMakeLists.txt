file(GLOB FT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(freetalker_core STATIC ${FT_CORE_SOURCES})
target_include_directories(freetalker_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(freetalker_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE PkgConfig::LIBZIP
                      PkgConfig::SNDFILE PkgConfig::SOXR PkgConfig::AUBIO PkgConfig::FFTW3F PkgConfig::PCRE2 ZLIB::ZLIB)
target_compile_definitions(freetalker_core PRIVATE FT_DEFAULT_ASSETS_DIR="${FT_ASSETS_DIR}")
target_compile_options(freetalker_core PRIVATE -Wall -Wextra)

# The diffusion engine: everything that includes torch, kept in its own library so the core above stays
# torch-free (fast to build, sanitizer- and fuzzer-friendly). Each torch .cc costs ~15 s and ~1 GB.
file(GLOB FT_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/engine/*.cc)
if(FT_WITH_TORCH AND NOT FT_FUZZ AND FT_ENGINE_SOURCES)
  add_library(freetalker_engine STATIC ${FT_ENGINE_SOURCES})
  target_include_directories(freetalker_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                               PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(freetalker_engine PUBLIC freetalker_core ${TORCH_LIBRARIES} PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(freetalker_engine PRIVATE -Wall -Wextra)
  target_compile_definitions(freetalker_engine PUBLIC FT_HAVE_ENGINE=1)
endif()

if(NOT FT_FUZZ)
  file(GLOB FT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cc)
  add_executable(freetalker ${FT_CLI_SOURCES})
  target_link_libraries(freetalker PRIVATE freetalker_core CLI11::CLI11 nlohmann_json::nlohmann_json PkgConfig::PLPLOT)
  if(TARGET freetalker_engine)
    target_link_libraries(freetalker PRIVATE freetalker_engine)
  endif()
  set_target_properties(freetalker PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()

if(FT_FUZZ)
  file(GLOB FT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_*.cc)
  foreach(src ${FT_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE freetalker_core)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
endif()
