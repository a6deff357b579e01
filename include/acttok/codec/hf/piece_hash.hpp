// SPDX-License-Identifier: Apache-2.0
// acttok: the hash of a pre-tokenized piece's bytes, shared by the encoder's piece cache and the trainer's word count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace acttok::hf {

/// Eight bytes at a time, multiply and fold (pieces are short; any fixed mix of all bytes works). Never 0: the top bit
/// is set, so tables can mark an empty slot with 0; a probe index takes the low bits.
[[nodiscard]] inline std::uint64_t piece_hash(std::string_view s) noexcept {
  constexpr std::uint64_t k = 0x9E3779B97F4A7C15ULL;
  std::uint64_t h = s.size() * k;
  std::size_t i = 0;
  for (; i + 8 <= s.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, s.data() + i, 8);
    h = (h ^ w) * k;
    h ^= h >> 32;
  }
  if (i < s.size()) {
    std::uint64_t w = 0;
    std::memcpy(&w, s.data() + i, s.size() - i);
    h = (h ^ w) * k;
    h ^= h >> 32;
  }
  h *= k;
  return (h ^ (h >> 29)) | (std::uint64_t{1} << 63);
}

}  // namespace acttok::hf
