// SPDX-License-Identifier: Apache-2.0
// acttok: run-time choice of the instruction set the kernels run on (detection, a cap for tests, the dispatch).
#pragma once

#include "acttok/core/detail/compiler.hpp"

#include <atomic>
#include <concepts>
#include <type_traits>

namespace acttok::detail {

/// Instruction sets the kernels are compiled for.
enum class simd_level : int { baseline = 0, avx2 = 1, avx512 = 2 };

/// The tag a kernel overload takes to say which instruction set it is compiled for.
template <simd_level L>
using simd_tag = std::integral_constant<simd_level, L>;
using simd_baseline = simd_tag<simd_level::baseline>;
using simd_avx2 = simd_tag<simd_level::avx2>;
using simd_avx512 = simd_tag<simd_level::avx512>;

/// The widest level this CPU runs.
[[nodiscard]] inline simd_level detected_simd_level() noexcept {
#if ACTTOK_SIMD_DISPATCH
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return simd_level::avx512;
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return simd_level::avx2;
#endif
  return simd_level::baseline;
}

inline std::atomic<int>& simd_level_slot() noexcept {
  static std::atomic<int> level{static_cast<int>(detected_simd_level())};
  return level;
}

/// The level the kernels use now (the detected one unless lowered).
[[nodiscard]] inline simd_level active_simd_level() noexcept {
  return static_cast<simd_level>(simd_level_slot().load(std::memory_order_relaxed));
}

/// Selects the kernels (for tests and benchmarks), capped at what the CPU runs; returns the level in effect.
inline simd_level set_simd_level(simd_level wanted) noexcept {
  const simd_level level = static_cast<int>(wanted) < static_cast<int>(detected_simd_level()) ? wanted
                                                                                                : detected_simd_level();
  simd_level_slot().store(static_cast<int>(level), std::memory_order_relaxed);
  return level;
}

/// Runs `kernel(tag)` with the tag of the active level: a kernel is an overload set over simd_baseline, simd_avx2
/// and simd_avx512 whose wide members carry [[ACTTOK_TARGET_AVX2]] / [[ACTTOK_TARGET_AVX512]] and are templates
/// (constrained to their tag), so that a kernel is compiled only in a translation unit that calls it.
template <class Kernel>
ACTTOK_ALWAYS_INLINE decltype(auto) simd_dispatch(Kernel&& kernel) {
#if ACTTOK_SIMD_DISPATCH
  switch (active_simd_level()) {
    case simd_level::avx512: return kernel(simd_avx512{});
    case simd_level::avx2: return kernel(simd_avx2{});
    default: break;
  }
#endif
  return kernel(simd_baseline{});
}

}  // namespace acttok::detail
