// SPDX-License-Identifier: Apache-2.0
// acttok: what the Hugging Face BPE trainer is fed — the pieces of every chunk string as counted words, and the
// initial alphabet.
#pragma once

#include "acttok/codec/detail/bpe_trainer.hpp"
#include "acttok/codec/hf/byte_level.hpp"
#include "acttok/codec/hf/pretokenizer.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace acttok::hf {

/// The trainer's input: words over the alphabet's ids, and the alphabet (byte-level chars by code point).
struct training_words {
  std::vector<char32_t> alphabet;       ///< sorted by code point; id i is alphabet[i]
  std::vector<acttok::detail::bpe_word> words;  ///< each distinct piece once, with its count
};

/// BpeTrainer::feed and compute_alphabet: every text (a chunk string) is pre-tokenized (split_gpt2), each piece's
/// UTF-8 bytes counted as a word of byte-level chars; the alphabet is chr(0 … full_alphabet_span) when that is
/// given (FAST's initial alphabet) plus every byte-level char seen, sorted by code point. `text_of(q, out)` writes
/// the q-th text's code points into `out`. The words come in hash-map order, as the engine's trainer gets them: its
/// merges depend on counts and sets only, not on the order of the words (a codec test pins this).
template <class TextOf>
[[nodiscard]] training_words count_training_words(std::size_t texts, TextOf&& text_of,
                                                  std::optional<std::int64_t> full_alphabet_span) {
  std::unordered_map<std::string, std::uint64_t> counts;
  std::array<bool, 256> seen{};
  std::vector<char32_t> text;
  for (std::size_t q = 0; q < texts; ++q) {
    text.clear();
    text_of(q, text);
    split_gpt2(text, [&](std::size_t first, std::size_t last) {
      std::string bytes;
      for (std::size_t k = first; k < last; ++k) append_utf8(text[k], bytes);
      for (const char b : bytes) seen[std::uint8_t(b)] = true;
      ++counts[std::move(bytes)];
    });
  }

  training_words out;
  if (full_alphabet_span)
    for (std::int64_t c = 0; c <= *full_alphabet_span; ++c) out.alphabet.push_back(char32_t(c));
  for (unsigned b = 0; b < 256; ++b)
    if (seen[b]) out.alphabet.push_back(byte_to_char(std::uint8_t(b)));
  std::sort(out.alphabet.begin(), out.alphabet.end());
  out.alphabet.erase(std::unique(out.alphabet.begin(), out.alphabet.end()), out.alphabet.end());
  std::array<token_id, 256> base{};
  for (unsigned b = 0; b < 256; ++b) {
    const char32_t c = byte_to_char(std::uint8_t(b));
    const auto it = std::lower_bound(out.alphabet.begin(), out.alphabet.end(), c);
    base[b] = it != out.alphabet.end() && *it == c ? token_id(it - out.alphabet.begin()) : -1;
  }

  out.words.reserve(counts.size());
  for (const auto& [bytes, count] : counts) {
    acttok::detail::bpe_word w;
    w.count = count;
    w.symbols.reserve(bytes.size());
    for (const char b : bytes) w.symbols.push_back(base[std::uint8_t(b)]);
    out.words.push_back(std::move(w));
  }
  return out;
}

}  // namespace acttok::hf
