// SPDX-License-Identifier: Apache-2.0
// acttok: the character classes of the GPT-2 split regex (\p{L}, \p{N}, \s) as the tokenizers engine defines them.
#pragma once

#include "acttok/codec/hf/unicode_tables.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <iterator>

namespace acttok::hf {

/// Class of a code point for the GPT-2 regex: `other` is `[^\s\p{L}\p{N}]`.
enum class char_class : std::uint8_t { other = 0, letter = 1, number = 2, space = 3 };

namespace detail {

// Direct table for the first 0x800 code points (all of ASCII, Latin and the FAST+ coefficient range), so the
// common case is one load; the rest binary-search the generated runs.
inline constexpr std::uint32_t class_direct_limit = 0x800;

[[nodiscard]] constexpr std::array<std::uint8_t, class_direct_limit> make_direct_classes() noexcept {
  std::array<std::uint8_t, class_direct_limit> table{};
  std::size_t run = 0;
  constexpr std::size_t runs = std::size(unicode_runs);
  for (std::uint32_t cp = 0; cp < class_direct_limit; ++cp) {
    while (run + 1 < runs && unicode_runs[run + 1].first <= cp) ++run;
    table[cp] = unicode_runs[run].cls;
  }
  return table;
}

inline constexpr std::array<std::uint8_t, class_direct_limit> direct_classes = make_direct_classes();

}  // namespace detail

/// The class of `cp` under the tokenizers engine's Oniguruma definitions (Unicode 16 tables in tokenizers 0.23;
/// see unicode_tables.hpp for where they differ from Python's Unicode 14). Code points beyond U+10FFFF and
/// surrogates are `other`.
[[nodiscard]] inline char_class classify(char32_t cp) noexcept {
  const auto u = std::uint32_t(cp);
  if (u < detail::class_direct_limit) return char_class(detail::direct_classes[u]);
  if (u > 0x10FFFF) return char_class::other;
  const auto* end = std::end(detail::unicode_runs);
  const auto* it = std::upper_bound(std::begin(detail::unicode_runs), end, u,
                                    [](std::uint32_t v, const detail::unicode_run& r) { return v < r.first; });
  return char_class(std::prev(it)->cls);
}

}  // namespace acttok::hf
