// SPDX-License-Identifier: Apache-2.0
// acttok: the GPT-2 split of the ByteLevel pre-tokenizer, as a hand-written scanner over code points.
#pragma once

#include "acttok/codec/hf/byte_level.hpp"
#include "acttok/codec/hf/unicode.hpp"

#include <cstddef>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace acttok::hf {

/// Splits `text` (code points) exactly as the tokenizers ByteLevel pre-tokenizer (use_regex=true) does with the
/// GPT-2 pattern `'s|'t|'re|'ve|'m|'ll|'d| ?\p{L}+| ?\p{N}+| ?[^\s\p{L}\p{N}]+|\s+(?!\S)|\s+` under Oniguruma:
/// at each position the first alternative that matches wins (not the longest), quantifiers are greedy, and
/// `\s+(?!\S)` backtracks one whitespace char when the run is followed by a non-space. Every code point is in
/// exactly one piece (one of the alternatives always matches), so pieces tile the text.
/// Calls `piece(first, last)` with half-open code point indices, in order.
/// @see Hugging Face tokenizers, pre_tokenizers/byte_level.rs (the regex); docs/hf-compatibility.md
template <class F>
void split_gpt2(std::span<const char32_t> text, F&& piece) {
  const std::size_t n = text.size();
  const auto cls = [&](std::size_t k) { return classify(text[k]); };
  // End of the run of class `c` starting at k (k itself is known to be of class c).
  const auto run_end = [&](std::size_t k, char_class c) {
    while (k < n && cls(k) == c) ++k;
    return k;
  };
  std::size_t i = 0;
  while (i < n) {
    const char32_t c0 = text[i];
    const char32_t c1 = i + 1 < n ? text[i + 1] : char32_t(0);
    std::size_t j = 0;
    if (c0 == U'\'' && i + 1 < n && (c1 == U's' || c1 == U't' || c1 == U'm' || c1 == U'd')) {
      j = i + 2;  // 's 't 'm 'd
    } else if (c0 == U'\'' && i + 2 < n &&
               ((c1 == U'r' && text[i + 2] == U'e') || (c1 == U'v' && text[i + 2] == U'e') ||
                (c1 == U'l' && text[i + 2] == U'l'))) {
      j = i + 3;  // 're 've 'll
    } else {
      const char_class k0 = cls(i);
      // ` ?X+`: a single U+0020 joins a following letter / number / other run; it is tried before the bare run.
      if (c0 == U' ' && i + 1 < n && cls(i + 1) != char_class::space) {
        j = run_end(i + 1, cls(i + 1));
      } else if (k0 != char_class::space) {
        j = run_end(i, k0);
      } else {
        const std::size_t e = run_end(i, char_class::space);
        // `\s+(?!\S)`: the whole run if it ends the text; else give back its last char (which is then followed by
        // a space, so the lookahead holds) unless that would leave nothing, in which case `\s+` takes the run.
        j = (e == n || e - i == 1) ? e : e - 1;
      }
    }
    piece(i, j);
    i = j;
  }
}

/// Pre-tokenizes `text` into byte-level piece strings (UTF-8 of the byte-level chars of each piece's UTF-8 bytes),
/// what the engine's `preTokenizeString` returns. Precondition: every code point is a scalar value.
template <class = void>
[[nodiscard]] inline std::vector<std::string> pre_tokenize(std::span<const char32_t> text) {
  std::vector<std::string> out;
  split_gpt2(text, [&](std::size_t first, std::size_t last) {
    std::string bytes;
    for (std::size_t k = first; k < last; ++k) append_utf8(text[k], bytes);
    out.push_back(byte_level_encode(bytes));
  });
  return out;
}

}  // namespace acttok::hf
