# SPDX-License-Identifier: Apache-2.0
find_package(benchmark REQUIRED)
# One benchmark executable per bench_<area>.cpp, Release flags from the build type.
file(GLOB ACTTOK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(source IN LISTS ACTTOK_BENCH_SOURCES)
  get_filename_component(name ${source} NAME_WE)
  add_executable(acttok_${name} ${source})
  target_link_libraries(acttok_${name} PRIVATE acttok::acttok benchmark::benchmark_main)
  acttok_project_target(acttok_${name})
endforeach()
