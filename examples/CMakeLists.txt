# SPDX-License-Identifier: Apache-2.0
add_executable(acttok_quickstart quickstart.cpp)
target_link_libraries(acttok_quickstart PRIVATE acttok::acttok)
acttok_project_target(acttok_quickstart)

# The acttok command-line tool: compare paradigms on a dataset, fit / encode / decode / stats, Hugging Face files.
# It reads HDF5 (robomimic / LIBERO layout), so it links the HDF5 C library and defines ACTTOK_WITH_HDF5.
find_package(CLI11 CONFIG REQUIRED)
enable_language(C)  # FindHDF5 probes the C wrapper with a C test program
find_package(HDF5 REQUIRED COMPONENTS C)
file(GLOB ACTTOK_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/acttok/*.cpp)
# The library target is already called `acttok`, so the tool's target is acttok_tool with the output name acttok.
add_executable(acttok_tool ${ACTTOK_TOOL_SOURCES})
set_target_properties(acttok_tool PROPERTIES OUTPUT_NAME acttok)
# acttok_registry_instance: the paradigms behind any_tokenizer are compiled once for the project's programs (the
# explicit-instantiation mode, CMakeLists.txt at the top), not again by the tool.
target_link_libraries(acttok_tool PRIVATE acttok::acttok acttok_registry_instance CLI11::CLI11 HDF5::HDF5)
target_compile_definitions(acttok_tool PRIVATE ACTTOK_WITH_HDF5)
acttok_project_target(acttok_tool)
# The sources that run paradigms by name share the heaviest headers (any_tokenizer, the comparison engine);
# compiling them as one unit parses those once. The other sources compile on their own.
set_target_properties(acttok_tool PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(acttok/common.cpp acttok/compare.cpp acttok/commands.cpp
                            PROPERTIES UNITY_GROUP any_tokenizer)

# Real-time chunking study: splice smoothness per dataset, paradigm, delay and splice policy (docs/runtime.md).
add_executable(acttok_rtc_study rtc_study.cpp)
target_link_libraries(acttok_rtc_study PRIVATE acttok::acttok acttok_registry_instance)
acttok_project_target(acttok_rtc_study)

# Sweep on the shared datasets: the best setting per paradigm under an error budget (docs/compare.md).
add_executable(acttok_sweep_best sweep_best.cpp)
target_link_libraries(acttok_sweep_best PRIVATE acttok::acttok acttok_registry_instance)
acttok_project_target(acttok_sweep_best)
