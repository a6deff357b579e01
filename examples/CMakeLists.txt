# SPDX-License-Identifier: Apache-2.0
add_executable(acttok_quickstart quickstart.cpp)
target_link_libraries(acttok_quickstart PRIVATE acttok::acttok)
acttok_project_target(acttok_quickstart)
