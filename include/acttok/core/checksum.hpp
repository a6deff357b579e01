// SPDX-License-Identifier: Apache-2.0
// acttok: FNV-1a 64-bit checksum, to detect damaged saved files (not a security measure).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace acttok::detail {

[[nodiscard]] inline std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

/// "fnv1a64:<16 hex digits>"
[[nodiscard]] inline std::string checksum_text(std::string_view bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
  return buf;
}

}  // namespace acttok::detail
