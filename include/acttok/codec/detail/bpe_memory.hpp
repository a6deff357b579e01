// SPDX-License-Identifier: Apache-2.0
// acttok: memory tools of the BPE trainer (prefetch hints, huge-page advice, the allocator of its large arrays).
#pragma once

#include "acttok/core/types.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace acttok::detail {

/// Hint that `p` is read soon. The trainer's lists visit positions scattered over the word array, and the loads
/// are independent, so fetching a few iterations ahead overlaps the cache misses.
inline void prefetch(const void* p) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

/// Advises the 2 MiB-aligned part of [p, p + bytes) as transparent huge pages (Linux; elsewhere a no-op). The
/// trainer reads its node array and pair tables at random over hundreds of MB: with 4 KiB pages nearly every such
/// read misses the TLB, and faulting the memory in costs one fault per 4 KiB instead of one per 2 MiB.
inline void advise_huge_pages([[maybe_unused]] void* p, [[maybe_unused]] std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t{1} << 21;
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + huge - 1) & ~(huge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge - 1);
  if (end > begin) (void)::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

/// Allocator of the trainer's large arrays: blocks of 2 MiB or more are 2 MiB aligned and advised as huge pages.
template <class T>
struct bpe_big_allocator {
  using value_type = T;
  static constexpr std::size_t huge = std::size_t{1} << 21;
  bpe_big_allocator() = default;
  template <class U>
  bpe_big_allocator(const bpe_big_allocator<U>&) noexcept {}  // NOLINT: allocators convert implicitly
  [[nodiscard]] T* allocate(std::size_t n) {
    if (n > std::numeric_limits<std::size_t>::max() / sizeof(T) - huge) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < huge) return std::allocator<T>{}.allocate(n);
    const std::size_t rounded = (bytes + huge - 1) & ~(huge - 1);
    void* p = std::aligned_alloc(huge, rounded);
    if (p == nullptr) throw std::bad_alloc();
    advise_huge_pages(p, rounded);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < huge)
      std::allocator<T>{}.deallocate(p, n);
    else
      std::free(p);
  }
  template <class U>
  friend bool operator==(const bpe_big_allocator&, const bpe_big_allocator<U>&) noexcept {
    return true;
  }
};
template <class T>
using bpe_big_vector = std::vector<T, bpe_big_allocator<T>>;

}  // namespace acttok::detail
