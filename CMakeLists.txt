# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.24)  # FILE_SET HEADERS; INTERFACE_HEADER_SETS_TO_VERIFY (3.24)
project(acttok VERSION 0.1.0 DESCRIPTION "Header-only C++20 robot action tokenizers" LANGUAGES CXX)

# scikit-build-core (pip install .) sets SKBUILD: then only the Python extension is built and installed.
if(SKBUILD)
  set(acttok_cpp_parts OFF)
else()
  set(acttok_cpp_parts ${PROJECT_IS_TOP_LEVEL})
endif()
option(ACTTOK_BUILD_TESTS "Build the tests" ${acttok_cpp_parts})
option(ACTTOK_BUILD_BENCHMARKS "Build the Google Benchmark suite" ${acttok_cpp_parts})
option(ACTTOK_BUILD_EXAMPLES "Build the examples and the acttok tool" ${acttok_cpp_parts})
option(ACTTOK_INSTALL "Generate install rules" ${acttok_cpp_parts})
option(ACTTOK_BUILD_PYTHON "Build the Python extension (needs nanobind: pip install nanobind)" OFF)
option(ACTTOK_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(ACTTOK_UNITY_TESTS "Compile each test area as one translation unit (faster clean builds)" ON)

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
endif()
if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3.10 REQUIRED)
endif()

file(GLOB_RECURSE ACTTOK_HEADERS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/include/acttok/*.hpp")
# Headers that need a library beyond Eigen and nlohmann/json (only programs that include them link it).
set(ACTTOK_OPTIONAL_HEADERS ${ACTTOK_HEADERS})
list(FILTER ACTTOK_OPTIONAL_HEADERS INCLUDE REGEX "/io/hdf5\\.hpp$")
list(FILTER ACTTOK_HEADERS EXCLUDE REGEX "/io/hdf5\\.hpp$")
add_library(acttok INTERFACE)
add_library(acttok::acttok ALIAS acttok)
target_sources(acttok INTERFACE FILE_SET HEADERS BASE_DIRS include FILES ${ACTTOK_HEADERS}
                               FILE_SET optional_headers TYPE HEADERS BASE_DIRS include FILES ${ACTTOK_OPTIONAL_HEADERS})
# CMAKE_VERIFY_INTERFACE_HEADER_SETS compiles each header on its own; the optional ones need their library.
set_property(TARGET acttok PROPERTY INTERFACE_HEADER_SETS_TO_VERIFY HEADERS)
target_compile_features(acttok INTERFACE cxx_std_20)
target_link_libraries(acttok INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)

if(ACTTOK_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(ACTTOK_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/acttok)
  install(TARGETS acttok EXPORT acttokTargets FILE_SET HEADERS FILE_SET optional_headers)
  install(EXPORT acttokTargets NAMESPACE acttok:: DESTINATION ${ACTTOK_CMAKE_DIR})
  # find_package(acttok): the two libraries the headers include, then the exported target.
  file(WRITE ${PROJECT_BINARY_DIR}/acttokConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(nlohmann_json 3.10)
include("${CMAKE_CURRENT_LIST_DIR}/acttokTargets.cmake")
check_required_components(acttok)
]=])
  configure_package_config_file(${PROJECT_BINARY_DIR}/acttokConfig.cmake.in ${PROJECT_BINARY_DIR}/acttokConfig.cmake
                                INSTALL_DESTINATION ${ACTTOK_CMAKE_DIR})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/acttokConfigVersion.cmake
                                   COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/acttokConfig.cmake ${PROJECT_BINARY_DIR}/acttokConfigVersion.cmake
          DESTINATION ${ACTTOK_CMAKE_DIR})
endif()

# The project's own programs: warnings as errors and optional sanitizers (never for consumers), the shared data.
set(ACTTOK_SANITIZE "" CACHE STRING "Sanitizers for tests, e.g. address,undefined or thread")
# Where the real datasets live; tests and benchmarks skip, saying so, when it does not exist.
set(ACTTOK_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Directory of the shared action datasets")
function(acttok_project_target target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
                                           -Wold-style-cast -Wno-missing-field-initializers -Werror)
  target_compile_definitions(${target} PRIVATE ACTTOK_SHARED_DATA_DIR="${ACTTOK_SHARED_DATA_DIR}")
  if(ACTTOK_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=${ACTTOK_SANITIZE} -fno-sanitize-recover=all
                                             -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=${ACTTOK_SANITIZE})
  endif()
endfunction()

# The run-time registry (any_tokenizer's paradigms) and the built-in tokenizer classes, compiled once for all the
# project's programs that make, load or use them (test areas, fuzz targets, the tool and studies, the Python module)
# by the library's own explicit-instantiation mode: a static library `target` of ACTTOK_REGISTRY_PARTS parts
# (tests/instantiate_paradigms.cpp once per part). More parts cost more compiler time in all (each parses the
# headers and compiles what its paradigms share) and shorten the wall time only where cores would otherwise wait; on
# two cores the other programs keep both busy, hence one part by default. Position-independent with hidden symbols,
# so the Python module links it too. Further arguments are compile options of the parts.
set(ACTTOK_REGISTRY_PARTS 1 CACHE STRING "Parts the programs' registry instantiation is compiled in")
if(NOT ACTTOK_REGISTRY_PARTS MATCHES "^[1-9][0-9]*$")
  message(FATAL_ERROR "ACTTOK_REGISTRY_PARTS is '${ACTTOK_REGISTRY_PARTS}', expected a whole number of at least 1")
endif()
function(acttok_registry_instance target)
  set(objects "")
  math(EXPR last_part "${ACTTOK_REGISTRY_PARTS} - 1")
  foreach(part RANGE ${last_part})
    set(object_library ${target}_part${part})
    add_library(${object_library} OBJECT ${PROJECT_SOURCE_DIR}/tests/instantiate_paradigms.cpp)
    target_link_libraries(${object_library} PRIVATE acttok::acttok)
    target_compile_definitions(${object_library} PRIVATE ACTTOK_EXTERN_TEMPLATES ACTTOK_REGISTRY_PART=${part}
                                                         ACTTOK_REGISTRY_PARTS=${ACTTOK_REGISTRY_PARTS})
    set_target_properties(${object_library} PROPERTIES POSITION_INDEPENDENT_CODE ON CXX_VISIBILITY_PRESET hidden
                                                       VISIBILITY_INLINES_HIDDEN ON)
    target_compile_options(${object_library} PRIVATE ${ARGN})
    if(NOT SKBUILD)  # pip install . builds with the user's compiler: no -Werror there
      acttok_project_target(${object_library})
    endif()
    list(APPEND objects $<TARGET_OBJECTS:${object_library}>)
  endforeach()
  add_library(${target} STATIC ${objects})
  set_target_properties(${target} PROPERTIES LINKER_LANGUAGE CXX)
  target_link_libraries(${target} PUBLIC acttok::acttok)
  target_compile_definitions(${target} PUBLIC ACTTOK_EXTERN_TEMPLATES)
endfunction()
if(ACTTOK_BUILD_TESTS OR ACTTOK_BUILD_EXAMPLES OR ACTTOK_BUILD_PYTHON)
  acttok_registry_instance(acttok_registry_instance)
endif()

if(ACTTOK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ACTTOK_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(ACTTOK_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(ACTTOK_BUILD_PYTHON)
  add_subdirectory(python)
endif()
