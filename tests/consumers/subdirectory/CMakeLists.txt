cmake_minimum_required(VERSION 3.23)
project(acttok_consumer_subdirectory LANGUAGES CXX)
add_subdirectory(${ACTTOK_DIR} acttok)  # tests, benchmarks and examples stay off: not top level
if(TARGET acttok_test_main OR TARGET acttok_bench_main)
  message(FATAL_ERROR "acttok built its own tests inside a consumer project")
endif()
add_executable(consumer ../consumer.cpp)
target_link_libraries(consumer PRIVATE acttok::acttok)
