// SPDX-License-Identifier: Apache-2.0
// Test support: test cases that could not run what they are about say so, and the run then exits as skipped.
#pragma once

#include <doctest/doctest.h>

#include <atomic>
#include <string>

namespace acttok::test {

/// The exit code of a run in which every check passed but some test skipped what it needs (ctest's
/// SKIP_RETURN_CODE for the test entries that may skip; tests/CMakeLists.txt).
inline constexpr int skip_exit_code = 77;

/// How many skips this run has reported.
inline std::atomic<int>& skip_count() noexcept {
  static std::atomic<int> count{0};
  return count;
}

/// Reports that the current test case cannot run part of itself (e.g. a shared dataset is absent): it is printed,
/// and the run exits with skip_exit_code unless a check failed.
inline void skip(const std::string& why) {
  skip_count().fetch_add(1, std::memory_order_relaxed);
  MESSAGE("skipped: " << why);
}

/// The exit code of a run: doctest's on a failure, else skip_exit_code when something was skipped, else 0.
[[nodiscard]] inline int exit_code(int doctest_result) noexcept {
  if (doctest_result != 0) return doctest_result;
  return skip_count().load(std::memory_order_relaxed) > 0 ? skip_exit_code : 0;
}

}  // namespace acttok::test
