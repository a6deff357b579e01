# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets, one executable per fuzz_<name>.cpp, under AddressSanitizer + UndefinedBehaviorSanitizer.
# Configure with clang: CXX=clang++ cmake -S . -B build-fuzz -DACTTOK_BUILD_FUZZERS=ON (see .ci/fuzz).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ACTTOK_BUILD_FUZZERS=ON needs clang (libFuzzer); configure with CXX=clang++ "
                      "(found ${CMAKE_CXX_COMPILER_ID})")
endif()

enable_language(C)  # FindHDF5 probes the C wrapper with a C program
find_package(HDF5 REQUIRED COMPONENTS C)

set(ACTTOK_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
# How the fuzz code is compiled, after the build type's flags: -O1 with line tables (file and line in sanitizer
# reports), libFuzzer's usual build; each compiles the registry instance about 10 % faster than -O2 and -g do.
# -UNDEBUG keeps ACTTOK_ASSERT and Eigen's bounds assertions live, so an internal invariant broken by hostile input
# is a finding even in an optimized build.
set(ACTTOK_FUZZ_CODEGEN -O1 -gline-tables-only -UNDEBUG)
# The targets that make or load paradigms by name share one instrumented instantiation of the registry (the
# explicit-instantiation mode, as the test programs use it); a target that never asks links none of it.
acttok_registry_instance(acttok_fuzz_registry_instance ${ACTTOK_FUZZ_FLAGS} ${ACTTOK_FUZZ_CODEGEN})

file(GLOB ACTTOK_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(ACTTOK_FUZZ_TARGETS "")
foreach(source IN LISTS ACTTOK_FUZZ_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE acttok::acttok acttok_fuzz_registry_instance)
  acttok_project_target(${name})
  target_compile_options(${name} PRIVATE ${ACTTOK_FUZZ_FLAGS} ${ACTTOK_FUZZ_CODEGEN})
  target_link_options(${name} PRIVATE ${ACTTOK_FUZZ_FLAGS})
  list(APPEND ACTTOK_FUZZ_TARGETS ${name})
  # Saved crashers stay fixed: each target replays its regression inputs once (-runs=0 runs the corpus only),
  # under the time and memory caps of .ci/fuzz so an input that is slow or allocates gigabytes fails too.
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    add_test(NAME fuzz_regressions.${name}
             COMMAND ${name} -runs=0 -timeout=3 -rss_limit_mb=2048 -malloc_limit_mb=1024
                     ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
endforeach()

target_link_libraries(fuzz_hdf5 PRIVATE HDF5::HDF5)
target_compile_definitions(fuzz_hdf5 PRIVATE ACTTOK_WITH_HDF5)

# Writes seed inputs (valid codes of the targets' fitted tokenizers, saved tokenizer files, HF directories, CSV
# files); tests/fuzz/generate_corpus.py runs it and adds NumPy / HDF5 seeds and the committed fixtures.
add_executable(acttok_fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/seeds.cpp)
target_link_libraries(acttok_fuzz_seeds PRIVATE acttok::acttok)
acttok_project_target(acttok_fuzz_seeds)
# Unoptimized: it runs once per build (well under a second at -O0) and compiles in 0.3x the time of -O2 -g.
target_compile_options(acttok_fuzz_seeds PRIVATE -O0 -g0)

add_custom_target(acttok_fuzzers DEPENDS ${ACTTOK_FUZZ_TARGETS} acttok_fuzz_seeds)
