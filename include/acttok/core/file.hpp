// SPDX-License-Identifier: Apache-2.0
// acttok: whole-file reads and crash-safe writes (temporary file, flush, rename over the target).
#pragma once

#include "acttok/core/error.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

namespace acttok::detail {

/// Reads a whole file. @throws format_error naming the file if it cannot be opened or read
[[nodiscard]] inline std::string read_file(const std::filesystem::path& path, std::string_view where) {
  std::ifstream in(path, std::ios::binary);
  if (!in) raise<format_error>(where, ": cannot open '", path.string(), "': ", std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) raise<format_error>(where, ": error reading '", path.string(), "'");
  return std::move(buf).str();
}

/// Writes `bytes` to `path` so that a crash never leaves a half-written file in its place: the bytes go to a
/// sibling temporary file, which is renamed over `path` only after it was written and closed without error.
/// @throws error naming the file if any step fails (the original file, if any, is untouched)
inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, std::string_view where) {
  auto tmp = path;
  tmp += ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) raise<error>(where, ": cannot create '", tmp.string(), "': ", std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      raise<error>(where, ": error writing '", tmp.string(), "'");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    raise<error>(where, ": cannot rename '", tmp.string(), "' to '", path.string(), "': ", ec.message());
  }
}

}  // namespace acttok::detail
