// SPDX-License-Identifier: Apache-2.0
// Test support for the io tests: the formula the fixture generator used, and small file helpers.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

#include "../support/data.hpp"

namespace acttok::test {

/// value(e, t, d) of tests/fixtures/generate_io_fixtures.py, evaluated in the same order (so in the same bits).
inline double fixture_value(int e, int t, int d) { return (e + 1) * 0.5 + t * 0.25 - d * 0.125 + (t * t) * 1e-3; }

/// The whole content of a file.
inline std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A fresh scratch directory under the system temp directory, removed with the object.
struct scratch_dir {
  std::filesystem::path path;
  explicit scratch_dir(const std::string& tag)
      : path(std::filesystem::temp_directory_path() / ("acttok_io_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;
  ~scratch_dir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace acttok::test
