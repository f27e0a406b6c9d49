find_package(GTest REQUIRED)
include(GoogleTest)

# Test folders mirror the stages (native/CMakeLists.txt): the torch-free ones in ft_native_tests.
set(FT_NATIVE_TEST_SOURCES)
foreach(stage ${FT_CORE_STAGES})
  file(GLOB stage_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/${stage}/*.cc)
  list(APPEND FT_NATIVE_TEST_SOURCES ${stage_tests})
endforeach()
add_executable(ft_native_tests ${FT_NATIVE_TEST_SOURCES})
# libsndfile writes the test signals; zlib writes gzip'd vocabularies.
target_link_libraries(ft_native_tests PRIVATE freetalker_core GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json
                      PkgConfig::SNDFILE ZLIB::ZLIB)
target_include_directories(ft_native_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native)
target_compile_definitions(ft_native_tests PRIVATE
  FT_SHARED_DIR="${FT_SHARED_DIR}"
  FT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  FT_ASSETS_DIR="${FT_ASSETS_DIR}")
gtest_discover_tests(ft_native_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Engine tests (libtorch) in their own binary so the core suite builds and runs without torch.
if(TARGET freetalker_engine)
  set(FT_ENGINE_TEST_SOURCES)
  foreach(stage ${FT_TORCH_STAGES})
    file(GLOB stage_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/native/${stage}/*.cc)
    list(APPEND FT_ENGINE_TEST_SOURCES ${stage_tests})
  endforeach()
  if(FT_ENGINE_TEST_SOURCES)
    add_executable(ft_engine_tests ${FT_ENGINE_TEST_SOURCES})
    target_link_libraries(ft_engine_tests PRIVATE freetalker_engine GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
    target_include_directories(ft_engine_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/native)
    target_compile_definitions(ft_engine_tests PRIVATE
      FT_SHARED_DIR="${FT_SHARED_DIR}"
      FT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      FT_ASSETS_DIR="${FT_ASSETS_DIR}")
    gtest_discover_tests(ft_engine_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 900)
  endif()
endif()
