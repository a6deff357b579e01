// SPDX-License-Identifier: Apache-2.0
// acttok: BPE merging by a heap indexed by position, for any merge list (the reference path the others must equal).
#pragma once

#include "acttok/core/types.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace acttok::detail {

/// Per-thread arrays of bpe_heap_merge.
struct bpe_heap_scratch {
  std::vector<token_id> sym;
  std::vector<std::uint32_t> next, prev, slot;
  std::vector<std::uint64_t> heap;
};

/// Merges `base` (validated ids, n >= 2) exactly as HF's `Word::merge_all`: a min-heap of (rank, position), one key
/// per position (the rank of the pair that starts there now, updated in place when that pair changes), so every pop
/// is a merge (see bpe_model::encode for why this pops what HF pops). Linked arrays, O(n log n). `rank_of(l, r)`:
/// the pair's rank, or npos (uint32 max) when it has no merge; `result(rank)`: the merged token. Appends to `out`.
template <class RankOf, class Result>
void bpe_heap_merge(std::span<const token_id> base, std::vector<token_id>& out, RankOf rank_of, Result result) {
  constexpr std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();  // a pair without a merge
  constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();  // no neighbour, no heap slot
  const std::size_t n = base.size();
  // Per-thread scratch: encode runs once per chunk, and allocating the arrays each time costs more than the
  // merging itself on chunks of a few dozen symbols.
  thread_local bpe_heap_scratch scratch;
  std::vector<token_id>& sym = scratch.sym;
  std::vector<std::uint32_t>& next = scratch.next;
  std::vector<std::uint32_t>& prev = scratch.prev;
  std::vector<std::uint64_t>& heap = scratch.heap;  // keys rank << 32 | position: lowest rank, then leftmost
  std::vector<std::uint32_t>& slot = scratch.slot;  // position -> its index in heap, or none
  sym.assign(base.begin(), base.end());
  next.resize(n);
  prev.resize(n);
  slot.assign(n, none);
  heap.clear();
  for (std::size_t i = 0; i < n; ++i) {
    next[i] = i + 1 < n ? static_cast<std::uint32_t>(i + 1) : none;
    prev[i] = i > 0 ? static_cast<std::uint32_t>(i - 1) : none;
  }
  const auto place = [&](std::size_t i, std::uint64_t key) {
    heap[i] = key;
    slot[static_cast<std::size_t>(key & 0xFFFFFFFFU)] = static_cast<std::uint32_t>(i);
  };
  const auto sift_up = [&](std::size_t i) {
    const std::uint64_t key = heap[i];
    while (i > 0 && key < heap[(i - 1) / 2]) {
      place(i, heap[(i - 1) / 2]);
      i = (i - 1) / 2;
    }
    place(i, key);
  };
  const auto sift_down = [&](std::size_t i) {
    const std::uint64_t key = heap[i];
    const std::size_t size = heap.size();
    while (true) {
      std::size_t c = 2 * i + 1;
      if (c >= size) break;
      if (c + 1 < size && heap[c + 1] < heap[c]) ++c;
      if (heap[c] >= key) break;
      place(i, heap[c]);
      i = c;
    }
    place(i, key);
  };
  const auto erase = [&](std::uint32_t pos) {
    const std::uint32_t i = slot[pos];
    if (i == none) return;
    slot[pos] = none;
    const std::uint64_t last = heap.back();
    heap.pop_back();
    if (i == heap.size()) return;
    heap[i] = last;
    sift_up(i);
    sift_down(slot[static_cast<std::size_t>(last & 0xFFFFFFFFU)]);
  };
  // The pair starting at pos changed: give pos its new key, or drop it when no merge applies.
  const auto update = [&](std::uint32_t pos) {
    const std::uint32_t r = next[pos] == none ? npos : rank_of(sym[pos], sym[next[pos]]);
    if (r == npos) {
      erase(pos);
      return;
    }
    const std::uint64_t key = (std::uint64_t{r} << 32) | pos;
    std::uint32_t i = slot[pos];
    if (i == none) {
      i = static_cast<std::uint32_t>(heap.size());
      heap.push_back(key);
    }
    heap[i] = key;
    sift_up(i);
    sift_down(slot[pos]);
  };
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const std::uint32_t r = rank_of(sym[i], sym[i + 1]);
    if (r != npos) heap.push_back((std::uint64_t{r} << 32) | i);
  }
  // bottom-up heap construction, O(n)
  for (std::size_t i = 0; i < heap.size(); ++i)
    slot[static_cast<std::size_t>(heap[i] & 0xFFFFFFFFU)] = static_cast<std::uint32_t>(i);
  for (std::size_t i = heap.size() / 2; i-- > 0;) sift_down(i);
  while (!heap.empty()) {
    const std::uint64_t top = heap[0];
    const auto pos = static_cast<std::uint32_t>(top & 0xFFFFFFFFU);
    const std::uint32_t right = next[pos];
    sym[pos] = result(static_cast<std::uint32_t>(top >> 32));
    sym[right] = -1;
    erase(right);
    next[pos] = next[right];
    if (next[pos] != none) prev[next[pos]] = pos;
    update(pos);
    if (prev[pos] != none) update(prev[pos]);
  }
  for (std::uint32_t i = 0; i != none; i = next[i]) out.push_back(sym[i]);
}

}  // namespace acttok::detail
