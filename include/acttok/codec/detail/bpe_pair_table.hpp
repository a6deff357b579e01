// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE engine's pair table (open-addressing hash map from a token pair to a 32-bit value).
#pragma once

#include "acttok/core/types.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

namespace acttok::detail {

/// Key of the ordered pair (left, right): left in the high half, so key order is (left, right) order.
[[nodiscard]] constexpr std::uint64_t bpe_pair_key(token_id left, token_id right) noexcept {
  return (std::uint64_t{static_cast<std::uint32_t>(left)} << 32) | std::uint64_t{static_cast<std::uint32_t>(right)};
}

namespace lazy {
/// Open-addressing hash map from a 64-bit pair key to a 32-bit value: linear probing, power-of-two capacity,
/// Fibonacci hashing. Pair lookups dominate both training and encoding; std::unordered_map costs a node per entry.
template <class = void>
class bpe_pair_table {
 public:
  static constexpr std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();

  [[nodiscard]] std::size_t size() const noexcept { return size_; }

  /// Makes room for `n` entries without rehashing.
  void reserve(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n) cap *= 2;
    if (cap > keys_.size()) rehash(cap);
  }

  /// The value stored for `key`, or npos.
  [[nodiscard]] std::uint32_t find(std::uint64_t key) const noexcept {
    if (keys_.empty()) return npos;
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == empty_key) return npos;
    }
  }

  /// The value stored for `key`; stores `value` first when the key is absent (`inserted` says which happened).
  std::uint32_t insert(std::uint64_t key, std::uint32_t value, bool& inserted) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.empty() ? 16 : 2 * keys_.size());
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) {
        inserted = false;
        return values_[i];
      }
      if (keys_[i] == empty_key) {
        keys_[i] = key;
        values_[i] = value;
        ++size_;
        inserted = true;
        return value;
      }
    }
  }

  /// Stores `value` for `key`, replacing an existing value (HF's HashMap `collect`: the later entry wins).
  void assign(std::uint64_t key, std::uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.empty() ? 16 : 2 * keys_.size());
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key || keys_[i] == empty_key) {
        if (keys_[i] == empty_key) ++size_;
        keys_[i] = key;
        values_[i] = value;
        return;
      }
    }
  }

 private:
  // The all-ones key is the pair (-1, -1), which never occurs: ids are >= 0.
  static constexpr std::uint64_t empty_key = std::numeric_limits<std::uint64_t>::max();

  [[nodiscard]] std::size_t slot(std::uint64_t key) const noexcept {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift_);
  }

  void rehash(std::size_t cap) {
    std::vector<std::uint64_t> old_keys(cap, empty_key);
    std::vector<std::uint32_t> old_values(cap);
    old_keys.swap(keys_);
    old_values.swap(values_);
    mask_ = cap - 1;
    shift_ = 64;
    for (std::size_t c = cap; c > 1; c >>= 1) --shift_;
    size_ = 0;
    for (std::size_t i = 0; i < old_keys.size(); ++i) {
      if (old_keys[i] == empty_key) continue;
      std::size_t j = slot(old_keys[i]);
      while (keys_[j] != empty_key) j = (j + 1) & mask_;
      keys_[j] = old_keys[i];
      values_[j] = old_values[i];
      ++size_;
    }
  }

  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
  std::size_t mask_ = 0;
  int shift_ = 64;
};
}  // namespace lazy
using bpe_pair_table = lazy::bpe_pair_table<>;

}  // namespace acttok::detail
