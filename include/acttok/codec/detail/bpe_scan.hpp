// SPDX-License-Identifier: Apache-2.0
// acttok: BPE merging of a short sequence by a vector scan for the lowest rank (the pieces Hugging Face text makes).
#pragma once

#include "acttok/core/detail/compiler.hpp"
#include "acttok/core/types.hpp"

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#if ACTTOK_SSE2
#include <emmintrin.h>
#endif

namespace acttok::detail {

/// Longest sequence `bpe_scan_merge` takes (its arrays live on the stack).
inline constexpr std::size_t bpe_scan_max_length = 64;
/// The rank a pair without a merge has in the scan (ranks are 16 bits there).
inline constexpr std::uint16_t bpe_scan_none = 0xFFFF;

#if ACTTOK_SSE2
/// Merges `base` (validated ids, 2 <= n <= bpe_scan_max_length) exactly as the position-indexed heap does: the lowest
/// rank first, the leftmost position on a tie (HF's `Word::merge_all`), the pair starting at each live position
/// holding its current rank. Here the ranks sit in one array by position (absorbed positions hold none, the live ones
/// are the bits of one word), so the pair to merge is a vector minimum over at most eight 8-lane words and the first
/// lane equal to it, and the neighbours of a position are a bit scan. For a few dozen symbols this beats lists and
/// heaps, whose every step is a dependent load (on Hugging Face FAST pieces it takes 15 % off the codec's encode);
/// the scan grows as n^2 / 8, and at 70 symbols the level lists are already faster.
/// `rank16(l, r)`: the pair's rank, or bpe_scan_none; `base_rank16`: the same for two base ids (the first pairs; a
/// model may have a faster table for them); `result(rank)`: the merged token. Appends to `out`.
template <class BaseRank16, class Rank16, class Result>
void bpe_scan_merge(std::span<const token_id> base, std::vector<token_id>& out, BaseRank16 base_rank16, Rank16 rank16,
                    Result result) {
  constexpr int lanes = 8;
  constexpr int size = static_cast<int>(bpe_scan_max_length);
  static_assert(size <= 64, "the live positions are the bits of one 64-bit word");
  token_id sym[size];
  // ranks biased by 0x8000, so that the signed 16-bit minimum of SSE2 orders them as unsigned; none pads
  alignas(16) std::int16_t rank[size];
  const auto biased = [](std::uint16_t r) { return static_cast<std::int16_t>(r ^ 0x8000U); };
  constexpr std::int16_t none = static_cast<std::int16_t>(bpe_scan_none ^ 0x8000U);
  const auto n = static_cast<int>(base.size());
  for (int i = 0; i < n; ++i) sym[i] = base[static_cast<std::size_t>(i)];
  for (int i = 0; i + 1 < n; ++i) rank[i] = biased(base_rank16(sym[i], sym[i + 1]));
  for (int i = n - 1; i < size; ++i) rank[i] = none;
  std::uint64_t live = n == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << n) - 1;
  const int words = (n - 1 + lanes - 1) / lanes;
  const auto load = [&](int w) { return _mm_load_si128(reinterpret_cast<const __m128i*>(rank + w * lanes)); };
  while (true) {
    __m128i low = load(0);
    for (int w = 1; w < words; ++w) low = _mm_min_epi16(low, load(w));
    low = _mm_min_epi16(low, _mm_shuffle_epi32(low, 0x4E));
    low = _mm_min_epi16(low, _mm_shuffle_epi32(low, 0xB1));
    low = _mm_min_epi16(low, _mm_srli_epi32(low, 16));
    const auto r = static_cast<std::int16_t>(_mm_cvtsi128_si32(low) & 0xFFFF);
    if (r == none) break;
    const __m128i wanted = _mm_set1_epi16(r);
    int i = 0;
    for (int w = 0;; ++w) {
      const auto mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi16(load(w), wanted)));
      if (mask != 0) {
        i = w * lanes + std::countr_zero(mask) / 2;
        break;
      }
    }
    // merge at i with its right neighbour j, which is absorbed; then the pairs (i, after j) and (before i, i)
    const std::uint64_t above_i = live & ~((std::uint64_t{2} << i) - 1);  // i < 63: it starts a pair
    const int j = std::countr_zero(above_i);
    live &= ~(std::uint64_t{1} << j);
    rank[j] = none;
    sym[i] = result(static_cast<std::uint16_t>(r) ^ 0x8000U);
    const std::uint64_t after = above_i & (above_i - 1);  // the live positions above j
    rank[i] = after != 0 ? biased(rank16(sym[i], sym[std::countr_zero(after)])) : none;
    const std::uint64_t below_i = live & ((std::uint64_t{1} << i) - 1);
    if (below_i != 0) {
      const int p = 63 - std::countl_zero(below_i);
      rank[p] = biased(rank16(sym[p], sym[i]));
    }
  }
  for (std::uint64_t m = live; m != 0; m &= m - 1) out.push_back(sym[std::countr_zero(m)]);
}
#endif

}  // namespace acttok::detail
