// SPDX-License-Identifier: Apache-2.0
// acttok: the DCT-II kernels behind dct2 (even/odd folded basis, register-blocked products, runtime SIMD dispatch).
#pragma once

#include "acttok/core/detail/compiler.hpp"
#include "acttok/core/detail/simd.hpp"
#include "acttok/core/types.hpp"

#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

namespace acttok::detail {

// ---- the folded factorization ---------------------------------------------------------------------------------

/// Entry (k, i) of the n×n orthonormal DCT-II matrix, in double: c_k cos(π k (2i+1) / 2n). The angle's integer
/// multiple of π is reduced exactly (k(2i+1) mod 4n) before cos, for accuracy at large n.
[[nodiscard]] inline double dct_basis_entry(index n, index k, index i) {
  const double nd = static_cast<double>(n);
  const double c = k == 0 ? std::sqrt(1.0 / nd) : std::sqrt(2.0 / nd);
  const auto m = (k * (2 * i + 1)) % (4 * n);
  return c * std::cos(std::numbers::pi * static_cast<double>(m) / (2.0 * nd));
}

/// One dense block of the factorization: coefficient rows k_base + j·k_step (j < rows) from workspace rows
/// [v_row, v_row + cols).
template <class S>
struct dct_leaf {
  index rows = 0, cols = 0;
  index v_row = 0;
  index k_base = 0, k_step = 1;
  std::vector<S> fwd;  ///< rows×cols, row-major
  std::vector<S> inv;  ///< cols×rows, the transpose (the inverse runs the factorization backwards)
};

/// The even/odd folding of an n-point DCT-II. Row k of the basis is symmetric (k even) or antisymmetric (k odd)
/// under i ↦ n−1−i, so with s_i = x_i + x_{n−1−i} and d_i = x_i − x_{n−1−i} the even rows need only s (⌈n/2⌉
/// terms) and the odd rows only d (⌊n/2⌋ terms): half the multiplies. The even rows of an even-length DCT are
/// themselves a DCT of length n/2 (scaled by √½), so the fold repeats on s while the length stays even and at least
/// `min_fold_length`; each level leaves one dense block for its odd rows, and the last level one for its even rows.
/// For n = 50: 25² + 13² + 12² = 938 multiplies per column instead of 2500.
template <class S>
struct dct_plan {
  static constexpr index min_fold_length = 4;
  index n = 0;
  std::vector<index> folds;  ///< lengths folded in place, outermost first (folds[0] = n)
  std::vector<dct_leaf<S>> leaves;

  explicit dct_plan(index length) : n(length) {
    index len = n, level_step = 1;  // this level's DCT row r is coefficient row level_step·r
    for (;;) {
      folds.push_back(len);
      const index half = len / 2, upper = (len + 1) / 2;
      // Odd rows r = 2j+1 read the differences, stored reversed in workspace rows [upper, len): row upper + c holds
      // d_i with i = half − 1 − c, whose coefficient in basis row k is B(k, i).
      if (half > 0) add_leaf(half, half, upper, level_step, 2 * level_step, [&](index k, index c) {
        return dct_basis_entry(n, k, half - 1 - c);
      });
      if (len % 2 == 0 && half >= min_fold_length) {
        len = half;
        level_step *= 2;
        continue;
      }
      // Even rows r = 2j read the sums (and the middle sample when len is odd) in workspace rows [0, upper).
      add_leaf(upper, upper, 0, 0, 2 * level_step, [&](index k, index c) { return dct_basis_entry(n, k, c); });
      break;
    }
  }

 private:
  template <class F>
  void add_leaf(index rows, index cols, index v_row, index k_base, index k_step, F entry) {
    dct_leaf<S> leaf;
    leaf.rows = rows;
    leaf.cols = cols;
    leaf.v_row = v_row;
    leaf.k_base = k_base;
    leaf.k_step = k_step;
    leaf.fwd.resize(static_cast<std::size_t>(rows * cols));
    leaf.inv.resize(static_cast<std::size_t>(rows * cols));
    for (index j = 0; j < rows; ++j)
      for (index c = 0; c < cols; ++c) {
        const auto v = static_cast<S>(entry(k_base + j * k_step, c));
        leaf.fwd[static_cast<std::size_t>(j * cols + c)] = v;
        leaf.inv[static_cast<std::size_t>(c * rows + j)] = v;
      }
    leaves.push_back(std::move(leaf));
  }
};

/// What one batch call does: `count` chunks of `n` rows and `d` columns; chunk c's rows start at in + c·in_chunk
/// (row stride in_ld) and its result at out + c·out_chunk (row stride out_ld). Forward writes the first `out_rows`
/// coefficient rows; inverse reads all n coefficient rows.
template <class S>
struct dct_job {
  const dct_plan<S>* plan;
  const S* in;
  index in_ld, in_chunk;
  S* out;
  index out_ld, out_chunk;
  index d, count, out_rows;
};

// ---- the kernels, written once over a vector width --------------------------------------------------------------

#if defined(__GNUC__) || defined(__clang__)
template <class S, int Bytes>
struct simd_vec {
  typedef S type __attribute__((vector_size(Bytes)));  // NOLINT(modernize-use-using): attribute placement
  // The same vector at element alignment, allowed to alias S (GCC's own __m256d_u idiom): loads and stores through
  // it stay in registers, where memcpy into a local array made GCC keep the accumulators on the stack.
  typedef S unaligned __attribute__((vector_size(Bytes), aligned(alignof(S)), may_alias));  // NOLINT
};

/// Dense product on padded rows: out[j] = Σ_c m[j][c] · in[c] for RB rows j and NV vectors of W lanes, accumulated
/// in registers (RB·NV accumulators; every input vector is loaded once per RB rows).
template <class S, int W, int NV, int RB>
ACTTOK_ALWAYS_INLINE void dct_block(const S* m, index cols, const S* in, index in_stride, S* out, index out_stride) {
  using V = typename simd_vec<S, W * static_cast<int>(sizeof(S))>::type;
  using U = typename simd_vec<S, W * static_cast<int>(sizeof(S))>::unaligned;
  constexpr auto rb = static_cast<std::size_t>(RB), nv = static_cast<std::size_t>(NV);
  V acc[rb][nv];
  for (std::size_t r = 0; r < rb; ++r)
    for (std::size_t v = 0; v < nv; ++v) acc[r][v] = V{};
  for (index c = 0; c < cols; ++c) {
    V x[nv];
    for (std::size_t v = 0; v < nv; ++v) x[v] = *reinterpret_cast<const U*>(in + c * in_stride + static_cast<index>(v) * W);
    for (std::size_t r = 0; r < rb; ++r) {
      const S e = m[static_cast<index>(r) * cols + c];
      for (std::size_t v = 0; v < nv; ++v) acc[r][v] += e * x[v];
    }
  }
  for (std::size_t r = 0; r < rb; ++r)
    for (std::size_t v = 0; v < nv; ++v)
      *reinterpret_cast<U*>(out + static_cast<index>(r) * out_stride + static_cast<index>(v) * W) = acc[r][v];
}

// All rows in blocks of RB, then the remainder in blocks of RB/2, RB/4, …, 1.
template <class S, int W, int NV, int RB>
ACTTOK_ALWAYS_INLINE void dct_rows(const S* m, index rows, index cols, const S* in, index in_stride, S* out,
                                index out_stride, index j) {
  for (; j + RB <= rows; j += RB) dct_block<S, W, NV, RB>(m + j * cols, cols, in, in_stride, out + j * out_stride, out_stride);
  if constexpr (RB > 1) dct_rows<S, W, NV, RB / 2>(m, rows, cols, in, in_stride, out, out_stride, j);
}

// Rows per block for NV vectors per row: RB·NV accumulators plus NV inputs and one broadcast must fit in the
// instruction set's vector registers (16 for SSE2/AVX2, 32 for AVX-512), or the accumulators spill; at most 8.
template <int Registers, int NV>
inline constexpr int dct_row_block = (Registers - 1 - NV) / NV >= 8 ? 8 : ((Registers - 1 - NV) / NV >= 1 ? (Registers - 1 - NV) / NV : 1);

/// m (rows×cols) times workspace rows (`width` lanes, a multiple of W), in column blocks of up to 4 vectors.
template <class S, int W, int Registers>
ACTTOK_ALWAYS_INLINE void dct_product(const S* m, index rows, index cols, const S* in, index in_stride, S* out,
                                   index out_stride, index width) {
  index l = 0;
  for (; l + 4 * W <= width; l += 4 * W)
    dct_rows<S, W, 4, dct_row_block<Registers, 4>>(m, rows, cols, in + l, in_stride, out + l, out_stride, 0);
  switch ((width - l) / W) {
    case 3: dct_rows<S, W, 3, dct_row_block<Registers, 3>>(m, rows, cols, in + l, in_stride, out + l, out_stride, 0); break;
    case 2: dct_rows<S, W, 2, dct_row_block<Registers, 2>>(m, rows, cols, in + l, in_stride, out + l, out_stride, 0); break;
    case 1: dct_rows<S, W, 1, dct_row_block<Registers, 1>>(m, rows, cols, in + l, in_stride, out + l, out_stride, 0); break;
    default: break;
  }
}
#else
// Other compilers: the same factorization with plain loops.
template <class S, int W, int Registers>
inline void dct_product(const S* m, index rows, index cols, const S* in, index in_stride, S* out, index out_stride,
                        index width) {
  for (index j = 0; j < rows; ++j) {
    S* o = out + j * out_stride;
    for (index l = 0; l < width; ++l) o[l] = S(0);
    for (index c = 0; c < cols; ++c) {
      const S e = m[j * cols + c];
      const S* x = in + c * in_stride;
      for (index l = 0; l < width; ++l) o[l] += e * x[l];
    }
  }
}
#endif

/// Workspace of one thread: two blocks of n padded rows (folded samples, coefficients).
template <class S>
inline S* dct_workspace(std::size_t elements) {
  thread_local std::vector<S> buffer;
  if (buffer.size() < elements) buffer.resize(elements);
  return buffer.data();
}

/// Forward DCT-II of every chunk of the job (W lanes per vector, `Registers` vector registers).
template <class S, int W, int Registers>
ACTTOK_ALWAYS_INLINE void dct_forward_job(const dct_job<S>& job) {
  const dct_plan<S>& p = *job.plan;
  const index n = p.n, d = job.d, width = (d + W - 1) / W * W;
  S* v = dct_workspace<S>(static_cast<std::size_t>(2 * n * width));
  S* a = v + n * width;
  for (index chunk = 0; chunk < job.count; ++chunk) {
    const S* x = job.in + chunk * job.in_chunk;
    // Level 0 folds straight from the input and writes every lane, padding included (zeros stay zero below).
    const index half = n / 2;
    for (index i = 0; i < half; ++i) {
      const S* lo = x + i * job.in_ld;
      const S* hi = x + (n - 1 - i) * job.in_ld;
      S* s = v + i * width;
      S* t = v + (n - 1 - i) * width;
      for (index l = 0; l < d; ++l) {
        s[l] = lo[l] + hi[l];
        t[l] = lo[l] - hi[l];
      }
      for (index l = d; l < width; ++l) s[l] = t[l] = S(0);
    }
    if (n % 2 == 1) {
      const S* mid = x + half * job.in_ld;
      S* s = v + half * width;
      for (index l = 0; l < d; ++l) s[l] = mid[l];
      for (index l = d; l < width; ++l) s[l] = S(0);
    }
    // Deeper levels fold the sums in place.
    for (std::size_t f = 1; f < p.folds.size(); ++f) {
      const index len = p.folds[f];
      for (index i = 0; i < len / 2; ++i) {
        S* s = v + i * width;
        S* t = v + (len - 1 - i) * width;
        for (index l = 0; l < width; ++l) {
          const S lo = s[l], hi = t[l];
          s[l] = lo + hi;
          t[l] = lo - hi;
        }
      }
    }
    for (const auto& leaf : p.leaves)
      dct_product<S, W, Registers>(leaf.fwd.data(), leaf.rows, leaf.cols, v + leaf.v_row * width, width,
                                a + leaf.k_base * width, leaf.k_step * width, width);
    S* y = job.out + chunk * job.out_chunk;
    for (index k = 0; k < job.out_rows; ++k) std::memcpy(y + k * job.out_ld, a + k * width, sizeof(S) * static_cast<std::size_t>(d));
  }
}

/// Inverse (the transpose: coefficients → samples) of every chunk of the job.
template <class S, int W, int Registers>
ACTTOK_ALWAYS_INLINE void dct_inverse_job(const dct_job<S>& job) {
  const dct_plan<S>& p = *job.plan;
  const index n = p.n, d = job.d, width = (d + W - 1) / W * W;
  S* v = dct_workspace<S>(static_cast<std::size_t>(2 * n * width));
  S* a = v + n * width;
  for (index chunk = 0; chunk < job.count; ++chunk) {
    const S* c = job.in + chunk * job.in_chunk;
    for (index k = 0; k < n; ++k) {
      S* row = a + k * width;
      std::memcpy(row, c + k * job.in_ld, sizeof(S) * static_cast<std::size_t>(d));
      for (index l = d; l < width; ++l) row[l] = S(0);
    }
    for (const auto& leaf : p.leaves)
      dct_product<S, W, Registers>(leaf.inv.data(), leaf.cols, leaf.rows, a + leaf.k_base * width, leaf.k_step * width,
                                v + leaf.v_row * width, width, width);
    // The fold is its own transpose: unfold innermost first.
    for (std::size_t f = p.folds.size(); f-- > 1;) {
      const index len = p.folds[f];
      for (index i = 0; i < len / 2; ++i) {
        S* s = v + i * width;
        S* t = v + (len - 1 - i) * width;
        for (index l = 0; l < width; ++l) {
          const S lo = s[l], hi = t[l];
          s[l] = lo + hi;
          t[l] = lo - hi;
        }
      }
    }
    S* x = job.out + chunk * job.out_chunk;
    const index half = n / 2;
    for (index i = 0; i < half; ++i) {
      const S* s = v + i * width;
      const S* t = v + (n - 1 - i) * width;
      S* lo = x + i * job.out_ld;
      S* hi = x + (n - 1 - i) * job.out_ld;
      for (index l = 0; l < d; ++l) {
        lo[l] = s[l] + t[l];
        hi[l] = s[l] - t[l];
      }
    }
    if (n % 2 == 1) std::memcpy(x + half * job.out_ld, v + half * width, sizeof(S) * static_cast<std::size_t>(d));
  }
}

// ---- dispatch ---------------------------------------------------------------------------------------------------

// The kernels per instruction set (simd_dispatch), templates on the scalar so that they are compiled only where a
// transform calls them: lanes = vector bytes / sizeof(S) (16 bytes in the baseline build: SSE2 on x86-64, NEON
// elsewhere, scalar code where neither exists; 32 with AVX2, 64 with AVX-512), block rows to match.
template <class S>
inline void dct_forward_on(simd_baseline, const dct_job<S>& j) {
  dct_forward_job<S, 16 / sizeof(S), 16>(j);
}
template <class S>
inline void dct_inverse_on(simd_baseline, const dct_job<S>& j) {
  dct_inverse_job<S, 16 / sizeof(S), 16>(j);
}
#if ACTTOK_SIMD_DISPATCH
template <class S>
[[ACTTOK_TARGET_AVX2]] inline void dct_forward_on(simd_avx2, const dct_job<S>& j) {
  dct_forward_job<S, 32 / sizeof(S), 16>(j);
}
template <class S>
[[ACTTOK_TARGET_AVX2]] inline void dct_inverse_on(simd_avx2, const dct_job<S>& j) {
  dct_inverse_job<S, 32 / sizeof(S), 16>(j);
}
template <class S>
[[ACTTOK_TARGET_AVX512]] inline void dct_forward_on(simd_avx512, const dct_job<S>& j) {
  dct_forward_job<S, 64 / sizeof(S), 32>(j);
}
template <class S>
[[ACTTOK_TARGET_AVX512]] inline void dct_inverse_on(simd_avx512, const dct_job<S>& j) {
  dct_inverse_job<S, 64 / sizeof(S), 32>(j);
}
#endif

/// Runs a forward job on the active level's kernel.
template <class S>
void dct_forward(const dct_job<S>& job) {
  simd_dispatch([&](auto isa) ACTTOK_INLINE_LAMBDA { dct_forward_on(isa, job); });
}

/// Runs an inverse job on the active level's kernel.
template <class S>
void dct_inverse(const dct_job<S>& job) {
  simd_dispatch([&](auto isa) ACTTOK_INLINE_LAMBDA { dct_inverse_on(isa, job); });
}

}  // namespace acttok::detail

