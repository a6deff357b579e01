# SPDX-License-Identifier: Apache-2.0
# The peer-comparison driver, built by bench/peer/run as its own project (Release, the library's default flags).
cmake_minimum_required(VERSION 3.24)
project(acttok_peer LANGUAGES CXX)
set(ACTTOK_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(ACTTOK_BUILD_BENCHMARKS OFF CACHE BOOL "" FORCE)
set(ACTTOK_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
set(ACTTOK_INSTALL OFF CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. acttok)
add_executable(acttok_peer peer.cpp)
target_link_libraries(acttok_peer PRIVATE acttok::acttok)
target_compile_options(acttok_peer PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
                                           -Wold-style-cast -Werror)
