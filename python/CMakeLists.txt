# SPDX-License-Identifier: Apache-2.0
# The Python extension acttok._acttok: a thin nanobind layer over the headers (any_tokenizer and the metrics).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  # nanobind is a PyPI package: ask the interpreter where its CMake files are (pip install nanobind).
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                  OUTPUT_VARIABLE nanobind_ROOT RESULT_VARIABLE nanobind_found)
  if(NOT nanobind_found EQUAL 0)
    message(FATAL_ERROR "ACTTOK_BUILD_PYTHON needs nanobind for ${Python_EXECUTABLE}: pip install nanobind")
  endif()
endif()
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: nanobind builds for size (-Os) by default, which would slow the kernels in the headers.
nanobind_add_module(_acttok NB_STATIC NOMINSIZE src/module.cpp src/arrays.cpp src/tokenizer.cpp src/metrics.cpp
                    src/split_fit.cpp)
# Several sources use the run-time registry: the project's one instantiation of it (CMakeLists.txt at the top).
target_link_libraries(_acttok PRIVATE acttok::acttok acttok_registry_instance)
target_compile_features(_acttok PRIVATE cxx_std_20)

if(SKBUILD)
  install(TARGETS _acttok LIBRARY DESTINATION acttok)
else()
  # Developers: the build folder's python/ holds an importable package (PYTHONPATH=<build>/python).
  set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/acttok)
  set_target_properties(_acttok PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/acttok/*.py)
  foreach(source IN LISTS sources)
    get_filename_component(name ${source} NAME)
    configure_file(${source} ${package_dir}/${name} COPYONLY)
  endforeach()
endif()
