// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE trainer's data structures (node layouts, pair position lists, word sets, merge queue).
#pragma once

#include "acttok/codec/detail/bpe_memory.hpp"
#include "acttok/codec/detail/bpe_pair_table.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <span>
#include <stdexcept>
#include <utility>
#include <vector>

namespace acttok::detail {

/// Node layouts of the trainer's word array. All words live in one global array of nodes; a node holds its symbol
/// (or "absorbed") and a link: for a live node the next live position of its word (or none at the word's end); for
/// an absorbed node that ends a merged span, the span's first position (a back link that replaces a prev array).
/// Wide nodes (8 bytes) take any id and word length.
struct bpe_wide_nodes {
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  struct node {
    token_id sym;        // -1 once absorbed
    std::uint32_t link;  // absolute position
  };
  [[nodiscard]] static token_id sym(node n) noexcept { return n.sym; }
  [[nodiscard]] static std::uint32_t next(node n, std::uint32_t) noexcept { return n.link; }
  [[nodiscard]] static std::uint32_t back(node n, std::uint32_t) noexcept { return n.link; }
  [[nodiscard]] static node live(token_id s, std::uint32_t, std::uint32_t next) noexcept { return {s, next}; }
  static void absorb(node& n) noexcept { n.sym = -1; }
  static void set_back(node& n, std::uint32_t, std::uint32_t start) noexcept { n.link = start; }
};

/// Narrow nodes (4 bytes, half the memory of the largest structure): ids below 65535 and words of at most 65536
/// symbols, since links are distances within a word (0 = none; a live node's successor is never itself).
struct bpe_narrow_nodes {
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint16_t dead = 0xFFFF;
  static constexpr std::int64_t max_ids = 0xFFFF;        // ids [0, 65535)
  static constexpr std::size_t max_word_length = 65536;  // distances up to 65535
  struct node {
    std::uint16_t sym;
    std::uint16_t link;
  };
  [[nodiscard]] static token_id sym(node n) noexcept { return n.sym == dead ? -1 : static_cast<token_id>(n.sym); }
  [[nodiscard]] static std::uint32_t next(node n, std::uint32_t g) noexcept { return n.link == 0 ? none : g + n.link; }
  [[nodiscard]] static std::uint32_t back(node n, std::uint32_t g) noexcept { return g - n.link; }
  [[nodiscard]] static node live(token_id s, std::uint32_t g, std::uint32_t next) noexcept {
    return {static_cast<std::uint16_t>(s), static_cast<std::uint16_t>(next == none ? 0 : next - g)};
  }
  static void absorb(node& n) noexcept { n.sym = dead; }
  static void set_back(node& n, std::uint32_t at, std::uint32_t start) noexcept {
    n.link = static_cast<std::uint16_t>(at - start);
  }
};

namespace lazy {
/// Positions where a pair was formed. Up to two inline (most of the millions of pairs a long run creates occur
/// once or twice, and a heap block each would cost more than the pair); longer lists in a malloc'd block whose
/// first element is its capacity. Invariant: the list is inline exactly when size() <= 2.
template <class = void>
class bpe_pos_list {
 public:
  /// Free for the owner (the trainer keeps the pair's live adjacency count here: it fills what would be padding).
  std::uint32_t live = 0;

  bpe_pos_list() noexcept : inline_{0, 0} {}
  bpe_pos_list(const bpe_pos_list&) = delete;
  bpe_pos_list& operator=(const bpe_pos_list&) = delete;
  ~bpe_pos_list() {
    if (on_heap()) std::free(heap_);
  }

  [[nodiscard]] std::uint32_t size() const noexcept { return size_; }
  [[nodiscard]] std::uint32_t* data() noexcept { return on_heap() ? heap_ + 1 : inline_; }
  [[nodiscard]] const std::uint32_t* data() const noexcept { return on_heap() ? heap_ + 1 : inline_; }
  [[nodiscard]] std::span<const std::uint32_t> view() const noexcept { return {data(), size_}; }

  void push_back(std::uint32_t g) {
    if (size_ < inline_cap) {
      inline_[size_++] = g;
      return;
    }
    if (size_ == inline_cap) {
      std::uint32_t* block = allocate(nullptr, 4);
      block[1] = inline_[0];
      block[2] = inline_[1];
      heap_ = block;
    } else if (size_ == heap_[0]) {
      heap_ = allocate(heap_, heap_[0] + heap_[0] / 2);
    }
    heap_[1 + size_++] = g;
  }
  /// Sets the size to n (n <= size()), then releases spare capacity when it is most of the block.
  void truncate(std::uint32_t n) {
    if (on_heap() && n <= inline_cap) {
      std::uint32_t* block = heap_;
      for (std::uint32_t i = 0; i < n; ++i) inline_[i] = block[1 + i];
      std::free(block);
    } else if (on_heap() && heap_[0] > 2 * n + 16) {
      heap_ = allocate(heap_, n);
    }
    size_ = n;
  }
  /// Sizes an empty list to n positions; the caller writes them through data().
  void assign_size(std::uint32_t n) {
    if (n > inline_cap) heap_ = allocate(nullptr, n);
    size_ = n;
  }

 private:
  static constexpr std::uint32_t inline_cap = 2;

  [[nodiscard]] bool on_heap() const noexcept { return size_ > inline_cap; }
  static std::uint32_t* allocate(std::uint32_t* old, std::uint32_t cap) {
    const std::uint32_t old_cap = old != nullptr ? old[0] : 0;
    void* fresh = std::realloc(old, (std::size_t{cap} + 1) * sizeof(std::uint32_t));
    if (fresh == nullptr) {
      if (old != nullptr && cap < old_cap) return old;  // a failed shrink keeps the old block
      throw std::bad_alloc();
    }
    auto* block = static_cast<std::uint32_t*>(fresh);
    block[0] = cap;
    // the lists of frequent pairs hold millions of positions (malloc maps such blocks on their own)
    if (cap >= (std::uint32_t{1} << 20) && old_cap < cap) advise_huge_pages(block, (std::size_t{cap} + 1) * 4);
    return block;
  }

  std::uint32_t size_ = 0;
  union {
    std::uint32_t inline_[inline_cap];
    std::uint32_t* heap_;
  };
};
}  // namespace lazy
using bpe_pos_list = lazy::bpe_pos_list<>;

namespace lazy {
/// The word sets of queue entries (HF `Merge::pos`): ascending word ids as LEB128 gaps, all in one arena, compacted
/// when released sets are most of it. A set of one word (the usual case) is its handle alone, `single | w`, and
/// takes no storage.
template <class = void>
class bpe_word_sets {
 public:
  static constexpr std::uint32_t single = 0x80000000U;
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  /// Appends word w (> last, or the first when last is none) to a set under construction.
  static void append(std::vector<std::uint8_t>& bytes, std::uint32_t last, std::uint32_t w) {
    std::uint32_t gap = last == none ? w + 1 : w - last;  // >= 1
    while (gap >= 0x80) {
      bytes.push_back(static_cast<std::uint8_t>(gap | 0x80));
      gap >>= 7;
    }
    bytes.push_back(static_cast<std::uint8_t>(gap));
  }

  /// Stores a set of at least two words built with append; returns its handle.
  std::uint32_t add(const std::vector<std::uint8_t>& bytes) {
    std::uint32_t id;
    if (!free_.empty()) {
      id = free_.back();
      free_.pop_back();
    } else {
      if (offset_.size() >= single) throw std::length_error("bpe_word_sets: more than 2^31 word sets");
      id = static_cast<std::uint32_t>(offset_.size());
      offset_.push_back(0);
      length_.push_back(0);
    }
    offset_[id] = arena_.size();
    length_[id] = static_cast<std::uint32_t>(bytes.size());
    arena_.insert(arena_.end(), bytes.begin(), bytes.end());
    live_bytes_ += bytes.size();
    return id;
  }

  void release(std::uint32_t h) {
    if ((h & single) != 0) return;
    live_bytes_ -= length_[h];
    length_[h] = 0;
    free_.push_back(h);
    if (arena_.size() > 2 * live_bytes_ + (std::size_t{1} << 20)) compact();
  }

  /// Calls f(w) for every word of the set, ascending.
  template <class F>
  void for_each(std::uint32_t h, F&& f) const {
    if ((h & single) != 0) {
      f(h & ~single);
      return;
    }
    const std::uint8_t* p = arena_.data() + offset_[h];
    const std::uint8_t* end = p + length_[h];
    std::uint32_t w = none;  // none + 1 wraps to 0: the first gap is w + 1
    while (p != end) {
      std::uint32_t gap = 0;
      for (int shift = 0;; shift += 7) {
        const std::uint8_t b = *p++;
        gap |= std::uint32_t{b & 0x7FU} << shift;
        if ((b & 0x80U) == 0) break;
      }
      w += gap;
      f(w);
    }
  }

 private:
  void compact() {
    std::vector<std::uint8_t> fresh;
    fresh.reserve(live_bytes_);
    for (std::size_t id = 0; id < offset_.size(); ++id) {
      if (length_[id] == 0) continue;
      const auto from = arena_.begin() + static_cast<std::ptrdiff_t>(offset_[id]);
      offset_[id] = fresh.size();
      fresh.insert(fresh.end(), from, from + length_[id]);
    }
    arena_.swap(fresh);
  }

  std::vector<std::uint8_t> arena_;
  std::vector<std::uint64_t> offset_;
  std::vector<std::uint32_t> length_;  // 0 for a released id (a stored set has at least two words, two bytes)
  std::vector<std::uint32_t> free_;
  std::size_t live_bytes_ = 0;
};
}  // namespace lazy
using bpe_word_sets = lazy::bpe_word_sets<>;

namespace lazy {
/// The trainer's priority queue of HF `Merge` entries: a binary max-heap in fixed chunks (it grows to millions of
/// entries, most never popped; chunks never move, so growing costs no copy and no transient doubling).
template <class = void>
class bpe_merge_queue {
 public:
  struct entry {
    std::int64_t count;  // the count when queued (stale once the pair's count changes)
    std::uint64_t key;   // bpe_pair_key(left, right)
    std::uint32_t seq;   // push order, for entries equal in count and pair
    std::uint32_t set;   // bpe_word_sets handle
  };

  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }

  /// Queues an entry (its seq is assigned here).
  void push(std::int64_t count, std::uint64_t key, std::uint32_t set) {
    if (seq_ == std::numeric_limits<std::uint32_t>::max()) renumber();
    if (size_ == chunks_.size() * chunk) chunks_.push_back(std::make_unique<entry[]>(chunk));
    std::size_t i = size_++;
    const entry e{count, key, seq_++, set};
    // sift up
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!before(e, at(parent))) break;
      at(i) = at(parent);
      i = parent;
    }
    at(i) = e;
  }

  /// Removes and returns the entry that pops first.
  entry pop() noexcept {
    const entry top = at(0);
    const entry last = at(--size_);
    std::size_t i = 0;
    // sift the last entry down from the root
    while (true) {
      std::size_t c = 2 * i + 1;
      if (c >= size_) break;
      if (c + 1 < size_ && before(at(c + 1), at(c))) ++c;
      if (!before(at(c), last)) break;
      at(i) = at(c);
      i = c;
    }
    if (size_ > 0) at(i) = last;
    if (size_ + 2 * chunk <= chunks_.size() * chunk) chunks_.pop_back();  // keep one spare chunk
    return top;
  }

 private:
  static constexpr std::size_t chunk = std::size_t{1} << 15;

  /// HF's `Merge` order: higher count first, then the smaller pair (`other.pair.cmp(&self.pair)`); entries equal in
  /// both (the same pair queued twice with the same count) pop in an order that depends on HF's HashMap iteration
  /// and BinaryHeap internals, i.e. is not deterministic there; acttok pops the one pushed first.
  [[nodiscard]] static bool before(const entry& a, const entry& b) noexcept {
    if (a.count != b.count) return a.count > b.count;
    if (a.key != b.key) return a.key < b.key;
    return a.seq < b.seq;
  }
  entry& at(std::size_t i) noexcept { return chunks_[i / chunk][i % chunk]; }

  /// Reassigns seq 0..n-1 in push order when the counter runs out; relative order, hence heap order, is kept.
  void renumber() {
    std::vector<std::pair<std::uint32_t, std::size_t>> order(size_);
    for (std::size_t i = 0; i < size_; ++i) order[i] = {at(i).seq, i};
    std::sort(order.begin(), order.end());
    for (std::size_t r = 0; r < size_; ++r) at(order[r].second).seq = static_cast<std::uint32_t>(r);
    seq_ = static_cast<std::uint32_t>(size_);
  }

  std::vector<std::unique_ptr<entry[]>> chunks_;
  std::size_t size_ = 0;
  std::uint32_t seq_ = 0;
};
}  // namespace lazy
using bpe_merge_queue = lazy::bpe_merge_queue<>;

}  // namespace acttok::detail
