// SPDX-License-Identifier: Apache-2.0
// Test support: whole-file reads and writes, and scratch directories removed with their owner.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>

namespace acttok::test {

/// The whole content of a file.
inline std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Replaces a file's content with `bytes`.
inline void spit(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << bytes;
}

/// A fresh scratch directory under the system temp directory (named by `tag` and the process), removed with the
/// object.
struct scratch_dir {
  std::filesystem::path path;
  explicit scratch_dir(const std::string& tag)
      : path(std::filesystem::temp_directory_path() / ("acttok_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;
  ~scratch_dir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path / name; }
};

}  // namespace acttok::test
