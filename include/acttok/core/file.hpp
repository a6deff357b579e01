// SPDX-License-Identifier: Apache-2.0
// acttok: whole-file reads and crash-safe writes (temporary file, fsync, rename over the target, fsync the directory).
#pragma once

#include "acttok/core/error.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#if __has_include(<unistd.h>) && __has_include(<fcntl.h>)
#include <fcntl.h>
#include <unistd.h>
#define ACTTOK_HAVE_POSIX_FILES 1
#else
#define ACTTOK_HAVE_POSIX_FILES 0
#endif

namespace acttok::detail {

/// Reads a whole JSON file of at most `max_bytes` (acttok::limits::json_bytes) (checked against the size the file system reports before reading, and
/// again while reading, for devices and pipes that report none).
/// @throws format_error naming the file if it cannot be opened or read, or is larger than `max_bytes`
template <class = void>
[[nodiscard]] inline std::string read_file(const std::filesystem::path& path, std::string_view where,
                                           std::uint64_t max_bytes = std::uint64_t{64} << 20) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(path, ec)) {
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (!ec && size > max_bytes)
      raise<format_error>(where, ": '", path.string(), "' has ", size, " bytes, more than the limit of ", max_bytes,
                          " (acttok::limits::json_bytes)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) raise<format_error>(where, ": cannot open '", path.string(), "': ", std::strerror(errno));
  std::string out;
  char block[1 << 16];
  while (in) {
    in.read(block, sizeof block);
    const auto got = static_cast<std::size_t>(in.gcount());
    if (out.size() + got > max_bytes)
      raise<format_error>(where, ": '", path.string(), "' holds more than the limit of ", max_bytes,
                          " bytes (acttok::limits::json_bytes)");
    out.append(block, got);
  }
  if (in.bad()) raise<format_error>(where, ": error reading '", path.string(), "'");
  return out;
}

/// Writes `bytes` to `path` so that neither a crash nor a power cut leaves a half-written file in its place: the
/// bytes go to a sibling temporary file, which is flushed to the disk (fsync) and only then renamed over `path`;
/// the directory is synced too so the rename itself is durable.
/// @throws error naming the file if any step fails (the original file, if any, is untouched; no temporary is left)
template <class = void>
inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes, std::string_view where) {
  auto tmp = path;
  tmp += ".partial";
  const auto fail = [&](std::string_view what, int err) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    raise<error>(where, ": ", what, " '", tmp.string(), "'", err != 0 ? ": " : "", err != 0 ? std::strerror(err) : "");
  };
#if ACTTOK_HAVE_POSIX_FILES
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) raise<error>(where, ": cannot create '", tmp.string(), "': ", std::strerror(errno));
  for (std::size_t done = 0; done < bytes.size();) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : 0;
      ::close(fd);
      fail("error writing", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("cannot flush", err);
  }
  if (::close(fd) != 0) fail("error closing", errno);
#else
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) raise<error>(where, ": cannot create '", tmp.string(), "': ", std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) fail("error writing", 0);
  }
#endif
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    raise<error>(where, ": cannot rename '", tmp.string(), "' to '", path.string(), "': ", ec.message());
  }
#if ACTTOK_HAVE_POSIX_FILES
  // Best effort: a directory that cannot be opened or synced (some file systems) leaves the rename in the cache.
  const auto parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (const int dir = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
#endif
}

}  // namespace acttok::detail
