// SPDX-License-Identifier: Apache-2.0
// acttok: BPE merge rules and the vocabulary as base-id expansions (which merge re-creates which token).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace acttok::detail {

/// One merge rule: the adjacent pair (left, right) becomes `result`. Its rank is its position in the merge list.
struct bpe_merge {
  token_id left;
  token_id right;
  token_id result;
  friend bool operator==(const bpe_merge&, const bpe_merge&) = default;
};

namespace lazy {
/// The vocabulary as expansions: token t stands for the base-id sequence expansion(t). Base ids [0, alphabet) expand
/// to themselves. Finds the token whose expansion is expansion(l) ++ expansion(r), which is how HF's trainer decides
/// that a merge re-creates an existing token (it looks the concatenated string up in `word_to_id`).
template <class = void>
class bpe_vocab {
 public:
  /// Upper bounds that keep a hostile merge list (each merge doubling a token) from exhausting memory.
  static constexpr std::size_t max_token_expansion = std::size_t{1} << 20;
  static constexpr std::size_t max_total_expansion = std::size_t{1} << 28;

  bpe_vocab() = default;
  explicit bpe_vocab(std::int32_t alphabet_size) {
    const auto n = static_cast<std::size_t>(alphabet_size);
    data_.resize(n);
    offsets_.resize(n + 1);
    hashes_.resize(n);
    powers_.assign(n, base_);
    for (std::size_t i = 0; i < n; ++i) {
      data_[i] = static_cast<token_id>(i);
      offsets_[i + 1] = i + 1;
      hashes_[i] = i + 1;  // never 0, so sequences of id 0 hash apart
    }
  }

  [[nodiscard]] std::int64_t size() const noexcept { return static_cast<std::int64_t>(hashes_.size()); }
  [[nodiscard]] std::size_t length(token_id t) const noexcept {
    const auto i = static_cast<std::size_t>(t);
    return offsets_[i + 1] - offsets_[i];
  }
  [[nodiscard]] std::span<const token_id> expansion(token_id t) const noexcept {
    const auto i = static_cast<std::size_t>(t);
    return {data_.data() + offsets_[i], offsets_[i + 1] - offsets_[i]};
  }

  /// The token whose expansion is expansion(l) ++ expansion(r), or -1.
  [[nodiscard]] token_id find_concat(token_id l, token_id r) const noexcept {
    if (table_.empty()) return -1;
    const std::uint64_t h = concat_hash(l, r);
    const std::size_t len = length(l) + length(r);
    for (std::size_t i = slot(h);; i = (i + 1) & (table_.size() - 1)) {
      const token_id t = table_[i];
      if (t < 0) return -1;
      if (hashes_[static_cast<std::size_t>(t)] == h && length(t) == len && equals_concat(t, l, r)) return t;
    }
  }

  /// Appends the token expansion(l) ++ expansion(r) as id size() and returns it. Precondition: find_concat is -1.
  /// @throws format_error  when the expansion would exceed the size limits (only a hostile merge list gets there)
  token_id add_concat(token_id l, token_id r) {
    const std::size_t len = length(l) + length(r);
    if (len > max_token_expansion || data_.size() + len > max_total_expansion)
      raise<format_error>("bpe_model: merge (", l, ", ", r, ") makes a token of ", len,
                          " base symbols; token expansions are limited to ", max_token_expansion, " symbols and ",
                          max_total_expansion, " in total");
    const auto id = static_cast<token_id>(hashes_.size());
    const std::uint64_t h = concat_hash(l, r);
    const std::uint64_t p = powers_[static_cast<std::size_t>(l)] * powers_[static_cast<std::size_t>(r)];
    // copy through indices: `data_` may reallocate while appending
    const std::size_t lb = offsets_[static_cast<std::size_t>(l)], rb = offsets_[static_cast<std::size_t>(r)];
    const std::size_t ll = length(l), rl = length(r);
    // geometric growth: an exact reserve would copy every expansion on every merge (quadratic in the vocab)
    if (data_.capacity() < data_.size() + len) data_.reserve(std::max(data_.size() + len, 2 * data_.capacity()));
    for (std::size_t i = 0; i < ll; ++i) data_.push_back(data_[lb + i]);
    for (std::size_t i = 0; i < rl; ++i) data_.push_back(data_[rb + i]);
    offsets_.push_back(data_.size());
    hashes_.push_back(h);
    powers_.push_back(p);
    ++merged_;
    if (2 * merged_ > table_.size())
      rebuild_table(table_.empty() ? 64 : 2 * table_.size());
    else
      insert_table(id);
    return id;
  }

 private:
  // Polynomial hash mod 2^64, so the hash of a concatenation is h(l)·B^len(r) + h(r): O(1) per merge. Collisions
  // only cost a comparison; equality is always verified on the expansions.
  static constexpr std::uint64_t base_ = 0x100000001B3ULL;

  [[nodiscard]] std::uint64_t concat_hash(token_id l, token_id r) const noexcept {
    return hashes_[static_cast<std::size_t>(l)] * powers_[static_cast<std::size_t>(r)] +
           hashes_[static_cast<std::size_t>(r)];
  }
  [[nodiscard]] std::size_t slot(std::uint64_t h) const noexcept {
    std::uint64_t x = h ^ (h >> 31);
    x *= 0x9E3779B97F4A7C15ULL;
    return static_cast<std::size_t>(x ^ (x >> 29)) & (table_.size() - 1);
  }
  [[nodiscard]] bool equals_concat(token_id t, token_id l, token_id r) const noexcept {
    const auto et = expansion(t), el = expansion(l), er = expansion(r);
    return std::equal(el.begin(), el.end(), et.begin()) &&
           std::equal(er.begin(), er.end(), et.begin() + static_cast<std::ptrdiff_t>(el.size()));
  }
  void insert_table(token_id t) {
    std::size_t i = slot(hashes_[static_cast<std::size_t>(t)]);
    while (table_[i] >= 0) i = (i + 1) & (table_.size() - 1);
    table_[i] = t;
  }
  void rebuild_table(std::size_t cap) {
    table_.assign(cap, -1);
    // only merged tokens are looked up: a concatenation is never a single base id
    const auto first = static_cast<token_id>(hashes_.size() - merged_);
    for (auto t = first; t < static_cast<token_id>(hashes_.size()); ++t) insert_table(t);
  }

  std::vector<token_id> data_;
  std::vector<std::size_t> offsets_{0};
  std::vector<std::uint64_t> hashes_;
  std::vector<std::uint64_t> powers_;
  std::vector<token_id> table_;
  std::size_t merged_ = 0;
};
}  // namespace lazy
using bpe_vocab = lazy::bpe_vocab<>;

}  // namespace acttok::detail
