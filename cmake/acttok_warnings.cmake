# SPDX-License-Identifier: Apache-2.0
# Warnings as errors and optional sanitizers, for the project's own targets only (never for consumers).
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
