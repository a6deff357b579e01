# SPDX-License-Identifier: Apache-2.0
find_package(doctest 2.4 REQUIRED)

add_library(acttok_test_main OBJECT main.cpp)
target_link_libraries(acttok_test_main PUBLIC acttok::acttok acttok_registry_instance doctest::doctest)
acttok_project_target(acttok_test_main)

# One test executable per area directory (tests/<area>/*_test.cpp), so a broken area does not block the others.
file(GLOB ACTTOK_TEST_AREAS LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(area IN LISTS ACTTOK_TEST_AREAS)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*_test.cpp)
  if(NOT sources)
    continue()
  endif()
  set(target acttok_test_${area})
  add_executable(${target} ${sources})
  # One translation unit per area: the library's headers are parsed and its templates instantiated once per area,
  # not once per file (so the helper functions of an area's files need distinct names).
  set_target_properties(${target} PROPERTIES UNITY_BUILD ${ACTTOK_UNITY_TESTS} UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(${target} PRIVATE acttok_test_main)
  target_compile_definitions(${target} PRIVATE ACTTOK_FIXTURE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
  acttok_project_target(${target})
  # Test cases that read the shared datasets (decorated `* acttok::test::needs_shared_data`) run as their own entry,
  # <area>.shared_data, which exits with 77 (skipped) when a dataset is absent and ACTTOK_DATA_DIR does not point
  # to them; the area's entry runs the rest.
  set(reads_shared_data FALSE)
  foreach(source IN LISTS sources)
    file(STRINGS ${source} marked REGEX "needs_shared_data")
    if(marked)
      set(reads_shared_data TRUE)
    endif()
  endforeach()
  if(reads_shared_data)
    add_test(NAME ${area} COMMAND ${target} --test-suite-exclude=shared_data)
    add_test(NAME ${area}.shared_data COMMAND ${target} --test-suite=shared_data)
    # COST: ctest -j starts the costly entries first, so the longest (the real-data cases, minutes under the
    # sanitizers) do not run alone at the end
    set_tests_properties(${area}.shared_data PROPERTIES SKIP_RETURN_CODE 77 COST 100)
  else()
    add_test(NAME ${area} COMMAND ${target})
  endif()
  set_tests_properties(${area} PROPERTIES SKIP_RETURN_CODE 77)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})  # extra dependencies of one area (e.g. HDF5 for io)
  endif()
endforeach()

# Compile-fail tests: each file must not compile, and the compiler must say why in words a user understands.
# The first line of each file is `// expect: <regex>`.
file(GLOB ACTTOK_COMPILE_FAIL CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/*.cpp)
foreach(source IN LISTS ACTTOK_COMPILE_FAIL)
  get_filename_component(name ${source} NAME_WE)
  file(STRINGS ${source} expect_line LIMIT_COUNT 1 REGEX "^// expect: ")
  string(REGEX REPLACE "^// expect: " "" expect "${expect_line}")
  add_executable(compile_fail_${name} EXCLUDE_FROM_ALL ${source})
  target_link_libraries(compile_fail_${name} PRIVATE acttok::acttok)
  add_test(NAME compile_fail.${name}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target compile_fail_${name})
  # RESOURCE_LOCK: two builds in one build folder at once would share Ninja's logs
  set_tests_properties(compile_fail.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${expect}"
                                                       RESOURCE_LOCK acttok_build_folder)
endforeach()

# Consumer projects: add_subdirectory, and install + find_package, each configured and built from scratch.
set(consumer_dir ${CMAKE_CURRENT_BINARY_DIR}/consumers)
add_test(NAME consumer.subdirectory
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumers/subdirectory
                 -DBINARY=${consumer_dir}/subdirectory -DACTTOK_DIR=${PROJECT_SOURCE_DIR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumers/build_consumer.cmake)
add_test(NAME consumer.install
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${consumer_dir}/prefix)
add_test(NAME consumer.find_package
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumers/installed
                 -DBINARY=${consumer_dir}/installed -DPREFIX=${consumer_dir}/prefix
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumers/build_consumer.cmake)
add_test(NAME consumer.extern_templates
         COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumers/extern_templates
                 -DBINARY=${consumer_dir}/extern_templates -DACTTOK_DIR=${PROJECT_SOURCE_DIR} -DEXTERN_TEMPLATES=ON
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumers/build_consumer.cmake)
set_tests_properties(consumer.subdirectory consumer.extern_templates PROPERTIES COST 100)  # each compiles a project
set_tests_properties(consumer.install PROPERTIES FIXTURES_SETUP acttok_installed)
set_tests_properties(consumer.find_package PROPERTIES FIXTURES_REQUIRED acttok_installed)

# libFuzzer targets (clang only): tests/fuzz/CMakeLists.txt.
if(ACTTOK_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The README's first program runs and reconstructs its chunk.
if(ACTTOK_BUILD_EXAMPLES)
  add_test(NAME example.quickstart COMMAND acttok_quickstart WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(example.quickstart PROPERTIES PASS_REGULAR_EXPRESSION "tokens for 70 values; max \\|error\\| 0\\.")
endif()

# The README's first programs are the committed example files, and every relative link in README.md and docs/
# resolves (tests/docs/check_docs.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs.links_and_examples
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_docs.py ${PROJECT_SOURCE_DIR})
else()
  message(STATUS "acttok: no Python 3 interpreter, so the docs check (tests/docs/check_docs.py) is not registered")
endif()
