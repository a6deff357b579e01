cmake_minimum_required(VERSION 3.23)
project(acttok_consumer_extern_templates LANGUAGES CXX)
add_subdirectory(${ACTTOK_DIR} acttok)
# Two translation units pick paradigms at run time and one uses their classes directly (acttok::fast, …); only
# instantiate.cpp and instantiate_part1.cpp compile them.
add_executable(consumer main.cpp fit_by_name.cpp paradigms_directly.cpp instantiate.cpp instantiate_part1.cpp)
target_link_libraries(consumer PRIVATE acttok::acttok)
target_compile_definitions(consumer PRIVATE ACTTOK_EXTERN_TEMPLATES)
