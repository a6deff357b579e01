// SPDX-License-Identifier: Apache-2.0
// acttok: the Hugging Face compatible encoder's per-thread cache of pre-tokenized pieces and their token ids.
#pragma once

#include "acttok/codec/hf/piece_hash.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok::hf {

namespace lazy {
/// Names one state of a codec whose pieces a piece_cache holds: a fresh value for every state change (`renew`), and
/// for a moved-from codec, whose state is gone. Copies share the value, since they encode alike.
template <class = void>
class piece_cache_owner {
 public:
  piece_cache_owner() = default;
  piece_cache_owner(const piece_cache_owner&) = default;
  piece_cache_owner& operator=(const piece_cache_owner&) = default;
  piece_cache_owner(piece_cache_owner&& o) noexcept : value_(o.value_) { o.renew(); }
  piece_cache_owner& operator=(piece_cache_owner&& o) noexcept {
    value_ = o.value_;
    o.renew();
    return *this;
  }
  ~piece_cache_owner() = default;

  void renew() noexcept { value_ = next(); }
  [[nodiscard]] std::uint64_t value() const noexcept { return value_; }
  /// Every owner compares equal: the value is not part of a codec's state.
  friend bool operator==(const piece_cache_owner&, const piece_cache_owner&) noexcept { return true; }

 private:
  static std::uint64_t next() noexcept {
    static std::atomic<std::uint64_t> counter{1};
    return counter.fetch_add(1, std::memory_order_relaxed);
  }
  std::uint64_t value_ = next();
};
}  // namespace lazy
using piece_cache_owner = lazy::piece_cache_owner<>;

/// The token ids of pre-tokenized pieces (their UTF-8 bytes), as the engine's BPE keeps them (models/bpe: a cache of
/// 10,000 words that stops growing when full): robot action strings repeat their pieces, and a hit skips the merges.
/// One per thread and codec state (`for_owner`), so encoding takes no lock; a thread that alternates between more
/// than `slots` codecs refills them. An open-addressing table over two arenas (piece bytes, ids): a lookup is a hash
/// of the bytes and one or two probes, a miss after the table is full costs no more. (A template only so that a
/// translation unit that does not encode compiles none of it.)
template <class = void>
class piece_cache {
 public:
  static constexpr std::size_t capacity = 10000;  ///< pieces per codec state, as the engine's
  static constexpr std::size_t max_piece_bytes = 256;
  static constexpr std::size_t slots = 4;  ///< codec states one thread keeps at once

  /// This thread's cache for `owner` (emptied when its slot last held another state).
  [[nodiscard]] static piece_cache& for_owner(const piece_cache_owner& owner) {
    thread_local std::array<piece_cache, slots> caches;
    thread_local std::size_t next_slot = 0;
    for (auto& c : caches)
      if (c.owner_ == owner.value()) return c;
    piece_cache& c = caches[next_slot];
    next_slot = (next_slot + 1) % slots;
    c.clear(owner.value());
    return c;
  }

  /// The ids of `piece`, valid until the next insert; nullopt when it is not cached.
  [[nodiscard]] std::optional<std::span<const token_id>> find(std::string_view piece) const {
    if (table_.empty()) return std::nullopt;
    const std::uint64_t h = piece_hash(piece);
    for (std::size_t i = h & mask; table_[i].hash != 0; i = (i + 1) & mask) {
      const entry& e = table_[i];
      if (e.hash == h && e.key_length == piece.size() &&
          std::memcmp(keys_.data() + e.key_at, piece.data(), piece.size()) == 0)
        return std::span<const token_id>(ids_.data() + e.ids_at, e.ids_length);
    }
    return std::nullopt;
  }

  /// Keeps `ids` for `piece` (not cached yet) while there is room and the piece is at most max_piece_bytes long.
  void insert(std::string_view piece, std::span<const token_id> ids) {
    if (size_ >= capacity || piece.size() > max_piece_bytes || ids.size() > max_piece_bytes) return;
    if (table_.empty()) table_.resize(mask + 1);
    const std::uint64_t h = piece_hash(piece);
    std::size_t i = h & mask;
    while (table_[i].hash != 0) i = (i + 1) & mask;
    table_[i] = {h, static_cast<std::uint32_t>(keys_.size()), static_cast<std::uint32_t>(ids_.size()),
                 static_cast<std::uint16_t>(piece.size()), static_cast<std::uint16_t>(ids.size())};
    keys_.append(piece);
    ids_.insert(ids_.end(), ids.begin(), ids.end());
    ++size_;
  }

 private:
  struct entry {
    std::uint64_t hash = 0;  // 0: empty (piece_hash is never 0)
    std::uint32_t key_at = 0, ids_at = 0;
    std::uint16_t key_length = 0, ids_length = 0;
  };
  static constexpr std::size_t mask = (std::size_t{1} << 15) - 1;  // 32,768 entries: at most a third full

  void clear(std::uint64_t owner) {
    owner_ = owner;
    if (size_ > 0) std::fill(table_.begin(), table_.end(), entry{});
    keys_.clear();
    ids_.clear();
    size_ = 0;
  }

  std::uint64_t owner_ = 0;  // no codec state has value 0
  std::vector<entry> table_;  // allocated at the first insert
  std::string keys_;
  std::vector<token_id> ids_;
  std::size_t size_ = 0;
};

}  // namespace acttok::hf
