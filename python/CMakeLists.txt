find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

file(GLOB FT_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bindings/*.cc)
pybind11_add_module(_native ${FT_BINDING_SOURCES})
target_link_libraries(_native PRIVATE freetalker_core)
target_include_directories(_native PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bindings)

# The engine (libtorch) is a second module, imported only when something generates, so `import freetalker`
# stays light (and torch-free inside Blender's UI code).
if(TARGET freetalker_engine)
  file(GLOB FT_ENGINE_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine_bindings/*.cc)
  pybind11_add_module(_engine ${FT_ENGINE_BINDING_SOURCES})
  target_link_libraries(_engine PRIVATE freetalker_engine)
  target_include_directories(_engine PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bindings)
  set_target_properties(_engine PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/freetalker)
endif()

# The importable package lives in <build>/python/freetalker: the pure-Python files are copied next to
# the compiled module on every build, so PYTHONPATH=<build>/python is all a user or test needs.
set(FT_PY_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/freetalker)
set_target_properties(_native PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FT_PY_PACKAGE_DIR})
file(GLOB FT_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/freetalker/*.py ${CMAKE_CURRENT_SOURCE_DIR}/freetalker/*.pyi)
add_custom_target(freetalker_python_package ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FT_PY_PACKAGE_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${FT_PY_FILES} ${FT_PY_PACKAGE_DIR}
  DEPENDS ${FT_PY_FILES}
  COMMENT "Copying the freetalker Python package next to _native")
add_dependencies(_native freetalker_python_package)
