// SPDX-License-Identifier: Apache-2.0
// acttok: what the Hugging Face BPE trainer is fed — the pieces of every chunk string as counted words, and the
// initial alphabet.
#pragma once

#include "acttok/codec/detail/bpe_trainer.hpp"
#include "acttok/codec/hf/byte_level.hpp"
#include "acttok/codec/hf/piece_hash.hpp"
#include "acttok/codec/hf/pretokenizer.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace acttok::hf {

/// Distinct pieces and their counts: an open-addressing table over one arena of bytes, so that counting a piece
/// allocates nothing (a hash map of strings allocated a node, and for long pieces a string, per distinct piece).
/// (A template only so that a translation unit that does not train compiles none of it.)
template <class = void>
class piece_counter {
 public:
  void add(std::string_view piece) {
    if (2 * (size_ + 1) > table_.size()) grow();
    const std::uint64_t h = piece_hash(piece);
    std::size_t i = h & (table_.size() - 1);
    for (; table_[i].hash != 0; i = (i + 1) & (table_.size() - 1)) {
      entry& e = table_[i];
      if (e.hash == h && e.length == piece.size() &&
          std::memcmp(bytes_.data() + e.at, piece.data(), piece.size()) == 0) {
        ++e.count;
        return;
      }
    }
    table_[i] = {h, bytes_.size(), piece.size(), 1};
    bytes_.append(piece);
    ++size_;
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  /// Calls f(piece, count) for every distinct piece, in table order.
  template <class F>
  void for_each(F&& f) const {
    for (const entry& e : table_)
      if (e.hash != 0) f(std::string_view(bytes_).substr(e.at, e.length), e.count);
  }

 private:
  struct entry {
    std::uint64_t hash = 0;  // 0: empty (piece_hash is never 0)
    std::size_t at = 0, length = 0;
    std::uint64_t count = 0;
  };
  void grow() {
    std::vector<entry> old(table_.empty() ? 1024 : 2 * table_.size());
    old.swap(table_);
    for (const entry& e : old) {
      if (e.hash == 0) continue;
      std::size_t i = e.hash & (table_.size() - 1);
      while (table_[i].hash != 0) i = (i + 1) & (table_.size() - 1);
      table_[i] = e;
    }
  }
  std::vector<entry> table_;
  std::string bytes_;
  std::size_t size_ = 0;
};

/// The trainer's input: words over the alphabet's ids, and the alphabet (byte-level chars by code point).
struct training_words {
  std::vector<char32_t> alphabet;       ///< sorted by code point; id i is alphabet[i]
  std::vector<acttok::detail::bpe_word> words;  ///< each distinct piece once, with its count
};

/// BpeTrainer::feed and compute_alphabet: every text (a chunk string) is pre-tokenized (split_gpt2), each piece's
/// UTF-8 bytes counted as a word of byte-level chars; the alphabet is chr(0 … full_alphabet_span) when that is
/// given (FAST's initial alphabet) plus every byte-level char seen, sorted by code point. `text_of(q, out)` writes
/// the q-th text's code points into `out`. The words come in hash-table order, as the engine's trainer gets them
/// (from its HashMap): its merges depend on counts and sets only, not on the order of the words (a codec test pins
/// this).
template <class TextOf>
[[nodiscard]] training_words count_training_words(std::size_t texts, TextOf&& text_of,
                                                  std::optional<std::int64_t> full_alphabet_span) {
  piece_counter<> counts;
  std::array<bool, 256> seen{};
  std::vector<char32_t> text;
  std::string bytes;
  for (std::size_t q = 0; q < texts; ++q) {
    text.clear();
    text_of(q, text);
    split_gpt2(text, [&](std::size_t first, std::size_t last) {
      bytes.clear();
      for (std::size_t k = first; k < last; ++k) append_utf8(text[k], bytes);
      for (const char b : bytes) seen[std::uint8_t(b)] = true;
      counts.add(bytes);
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
  counts.for_each([&](std::string_view piece, std::uint64_t count) {
    acttok::detail::bpe_word w;
    w.count = count;
    w.symbols.reserve(piece.size());
    for (const char b : piece) w.symbols.push_back(base[std::uint8_t(b)]);
    out.words.push_back(std::move(w));
  });
  return out;
}

}  // namespace acttok::hf
