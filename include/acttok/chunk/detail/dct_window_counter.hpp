// SPDX-License-Identifier: Apache-2.0
// acttok: the Stable-FAST window counter (exact non-zero counts of round(γ·DCT-II) of many windows; energy bounds).
#pragma once

#include "acttok/chunk/detail/dct_length_geometry.hpp"
#include "acttok/core/detail/compiler.hpp"
#include "acttok/core/detail/simd.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace acttok::detail {

namespace lazy {
/// Counts the non-zero symbols of round(γ · DCT-II(window)) for windows [t, t + h) of one (padded) episode, exactly
/// as `scale_round::count_nonzero(dct2::forward(window))` does, without copying windows one by one; and bounds the
/// count of every window [t, t + h'), h' ≤ h, from above in O(D) without computing coefficients.
///
/// Why a count is identical to the measure's: a coefficient computed here, X̃ (another summation order, the
/// same cached dct2 basis), and the measure's X are both within `err` of the exact coefficient (the standard
/// dot-product bound, basis rounding included). A symbol is non-zero iff |fl(γX)| > 0.5, so X̃ decides it whenever
/// |γX̃| is more than 2γ·err from 0.5; otherwise the window is reported unsure and the caller asks the measure.
/// The bounds rest on exact identities of the orthonormal DCT-II of a column x (see laplacian_eigenvalues):
///   Σ_k X_k² = Σ x²,   Σ_k μ_k X_k² = Σ (Δx)²,   Σ_k μ_k² X_k² = ‖Lx‖²,   μ_k increasing in k.
/// A non-zero symbol needs |X_k| > τ = 0.5/(γ(1 + u)) − err, so at most ⌊R/(w_{k0} τ²)⌋ rows k ≥ k0 are non-zero
/// when Σ_{k≥k0} w_k X_k² ≤ R (w = 1, μ or μ²). Energies come from prefix sums with margins covering their
/// rounding; rows already computed are subtracted from them (by a lower bound on each |X|), so a window stops as
/// soon as its remaining rows are provably zero (for smooth actions, after a few rows).
template <class = void>
class dct_window_counter {
 public:
  /// @param episode  N×D normalized episode
  /// @param rows     rows it may be asked about, ≥ N (the last start plus the longest window); rows ≥ N repeat row
  ///                 N − 1. They are prepared on first use (a window that stops early never pays for the rest).
  /// @param scale    γ of the scale_round quantizer
  dct_window_counter(const Eigen::Ref<const matrix_d>& episode, index rows, double scale) {
    reset(episode, rows, scale);
  }
  /// An empty counter, to be reset before use (a reused counter keeps its buffers: no allocation per episode).
  dct_window_counter() = default;

  /// Prepares the counter for another episode (as the constructor).
  void reset(const Eigen::Ref<const matrix_d>& episode, index rows, double scale) {
    d_ = episode.cols();
    n_ = episode.rows();
    rows_ = std::max(rows, n_);
    scale_ = scale;
    half_step_ = 0.5 / (scale * (1.0 + unit_roundoff));
    const index d = d_;
    const auto ds = static_cast<std::size_t>(d);
    padded_.resize(static_cast<std::size_t>(rows_ * d));
    for (index r = 0; r < n_; ++r) {
      const double* from = episode.data() + r * episode.outerStride();  // a row: D adjacent values
      std::copy(from, from + d, padded_.data() + r * d);
    }
    for (auto* v : {&ps_, &p0_, &p1_, &p2_}) {
      v->resize(static_cast<std::size_t>((rows_ + 1) * d));
      std::fill_n(v->data(), ds, 0.0);  // the sums before row 0
    }
    abs_sum_.assign(ds, 0.0);
    margin_.resize(4 * ds);
    // Padding repeats row N − 1, so the episode's rows hold every value's magnitude: max|x| (and every length's
    // rounding bounds, length_info) do not depend on how many rows get prepared.
    max_abs_ = episode.cwiseAbs().maxCoeff();
    prepared_ = 0;
    ++epoch_;
    if (lengths_.size() < static_cast<std::size_t>(rows_ + 1)) lengths_.resize(static_cast<std::size_t>(rows_ + 1));
    e0_.resize(ds);
    e1_.resize(ds);
    e2_.resize(ds);
    prepare_to(std::min(rows_, n_ + 2));
  }

  [[nodiscard]] index rows() const noexcept { return rows_; }
  [[nodiscard]] index dims() const noexcept { return d_; }

  /// The window [t, t + h) as a view of the padded episode (what the measure is called on when in doubt).
  [[nodiscard]] Eigen::Map<const matrix_d> view(index t, index h) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    prepare_to(t + h);
    return {padded_.data() + t * d_, h, d_};
  }

  /// An upper bound on the count of every window [t, t + h'), 1 ≤ h' ≤ h (never below the measure's count), so
  /// non-decreasing in h (preparing more rows only widens the rounding margins, so a later call never gives less); it
  /// stops once the bound reaches `limit` (and then returns a value ≥ limit).
  /// Per dimension: the mean row, plus at most j rows above it, where j rows need (in units of τ²) energy at
  /// least j in Σ_{k≥1} X_k² = Σx² − (Σx)²/h, at least Σ_{i≤j} μ_i in Σ μ_k X_k² = Σ(Δx)² and at least
  /// Σ_{i≤j} μ_i² in Σ μ_k² X_k² = ‖Lx‖² (the cheapest rows are the lowest, μ increasing), so the largest j
  /// meeting all three bounds the rest. Why it covers h' ≤ h: each energy only grows with the window, μ_i and τ
  /// only shrink as h grows. ‖Lx‖²'s end term is replaced by a bound monotone in h:
  /// (Δx)²_{t+h'−2} ≤ 2(Δx)²_t + 2(h'−2)·Σ(Δ²x)² (Cauchy–Schwarz), so ‖Lx‖² ≤ 3(Δx)²_t + (2h − 1)·Σ(Δ²x)².
  [[nodiscard]] index upper_bound(index t, index h, index limit = std::numeric_limits<index>::max()) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    if (h == 1) return d_;  // one coefficient per dimension
    prepare_to(t + h);
    const length_info& g = info(h);
    return simd_dispatch([&](auto isa) ACTTOK_INLINE_LAMBDA { return upper_bound_on(isa, g, t, h, limit); });
  }

  /// What count_batch knows of one window's count (the measure's): it lies in [lo, hi]. lo == hi: exact;
  /// hi < target: provably below the target (the exact value was not needed). `unsure`: a coefficient fell within
  /// rounding distance of a quantization boundary, only the measure itself can say (lo and hi are meaningless).
  struct batch_count {
    index lo = 0;
    index hi = 0;
    bool unsure = false;
  };

  /// Counts the windows [t, t + h) for every t in `starts` (one length, many starts) together: the windows'
  /// D columns side by side form one wide matrix, so every coefficient row is one vectorized product over all of
  /// them (lanes = start × dimension, whatever D is). Rows are computed in blocks from frequency 0 up, each block
  /// on the even/odd folded window; after a block, each window's decided non-zero symbols plus the energy bound on
  /// its remaining rows bracket its count. A window stops as soon as that bracket is below `target` (hi < target)
  /// or exact (no remaining row can be non-zero); the others go on with the next block, compacted. With
  /// target = 0 every count is exact (or unsure).
  ///
  /// Why it equals the measure: each coefficient here is a dot product of the cached dct2 basis with the folded
  /// window (⌈h/2⌉ terms, one rounding per folded sample): within (h/2 + 12)·u·√(2h)·max|x| of the exact
  /// coefficient, inside length_info::err like the measure's own, so |γX̃| decides the symbol outside
  /// [decide_lo, decide_hi] and marks the window unsure inside.
  void count_batch(index h, std::span<const index> starts, double target, std::span<batch_count> out) {
    ACTTOK_ASSERT(h >= 1 && out.size() >= starts.size());
    index last = 0;
    for (const index t : starts) last = std::max(last, t);
    if (!starts.empty()) prepare_to(last + h);
    // As many starts at a time as fill about 256 lanes (the scratch then stays in the L2 cache).
    const auto batch = static_cast<std::size_t>(std::max<index>(1, 256 / d_));
    for (std::size_t first = 0; first < starts.size(); first += batch) {
      const std::size_t size = std::min(batch, starts.size() - first);
      count_lanes(h, starts.subspan(first, size), target, out.subspan(first, size));
    }
  }

  static constexpr double unit_roundoff = std::numeric_limits<double>::epsilon() / 2;

 private:
  // count_batch for starts that fit in the lanes of one pass.
  void count_lanes(index h, std::span<const index> starts, double target, std::span<batch_count> out) {
    const length_info& g = info(h);
    const index nb = static_cast<index>(starts.size());
    if (nb == 0) return;
    const auto lanes = static_cast<std::size_t>(round_up_lanes(nb * d_));
    // ⌈h/2⌉ folded rows; as many coefficient rows of each parity for a window counted whole, else a block's.
    const auto rows = std::max(static_cast<std::size_t>((h + 1) / 2), static_cast<std::size_t>(max_block / 2));
    if (rows * lanes > fold_s_.size())
      for (auto* v : {&fold_s_, &fold_d_, &coef_e_, &coef_o_}) v->resize(rows * lanes);
    if (lanes > tail_.size()) {
      for (auto* v : {&r0_, &r1_, &r2_, &nonzero_, &possible_}) v->resize(lanes);
      tail_.resize(lanes);
    }
    if (starts.size() > active_.size()) active_.resize(starts.size());
    simd_dispatch([&](auto isa) ACTTOK_INLINE_LAMBDA { count_batch_on(isa, g, h, starts, target, out); });
  }

  // Prepares rows [prepared_, r) and a little beyond (geometric growth, capped at rows_): padding copies of row
  // N − 1, the prefix sums (one row per time so that a window's D values are adjacent) of x, x², (Δx)² and (Δ²x)²,
  // and the margins for the prepared extent. Differences take rows past the end as repeats of row N − 1 whatever
  // rows_ is, so a prefix sum never depends on how far the rows go (the terms a window reads lie inside it).
  void prepare_to(index r) {
    if (r <= prepared_) return;
    const index from = prepared_, to = std::min(rows_, std::max(r, prepared_ + prepared_ / 2 + 8));
    const index d = d_, n = n_;
    for (index i = std::max(from, n); i < to; ++i)
      std::copy(padded_.data() + (n - 1) * d, padded_.data() + n * d, padded_.data() + i * d);
    double* const abs_sum = abs_sum_.data();
    for (index i = from; i < to; ++i) {
      const double* __restrict x0 = padded_.data() + i * d;
      const auto at = static_cast<std::size_t>(i * d);
      const double* __restrict s0 = ps_.data() + at;
      const double* __restrict q0 = p0_.data() + at;
      const double* __restrict a0 = p1_.data() + at;
      const double* __restrict b0 = p2_.data() + at;
      double* __restrict s1 = ps_.data() + at + static_cast<std::size_t>(d);
      double* __restrict q1 = p0_.data() + at + static_cast<std::size_t>(d);
      double* __restrict a1 = p1_.data() + at + static_cast<std::size_t>(d);
      double* __restrict b1 = p2_.data() + at + static_cast<std::size_t>(d);
      if (i >= n - 1) {  // the last row and its repeats: both differences are 0, a loop without them
        ACTTOK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          const double x = x0[c];
          s1[c] = s0[c] + x;
          q1[c] = q0[c] + x * x;
          a1[c] = a0[c];
          b1[c] = b0[c];
          abs_sum[c] += std::abs(x);
        }
        continue;
      }
      const double* __restrict x1 = x0 + d;
      const double* __restrict x2 = i + 2 < n ? x1 + d : x1;
      ACTTOK_NO_ALIAS
      for (index c = 0; c < d; ++c) {
        const double x = x0[c];
        const double d1 = x1[c] - x;
        const double d2 = x2[c] - 2.0 * x1[c] + x;
        s1[c] = s0[c] + x;
        q1[c] = q0[c] + x * x;
        a1[c] = a0[c] + d1 * d1;
        b1[c] = b0[c] + d2 * d2;
        abs_sum[c] += std::abs(x);
      }
    }
    prepared_ = to;
    // Rounding of a window's energy: the prefix sums' (≤ rows·u·their total, twice for a difference) plus each
    // difference term's (≤ 64·u·max|x|² per term, added per window length as length_info::term); and of Σx. The
    // totals grow with the extent, so the margins cover every window inside it.
    const double f = 8.0 * static_cast<double>(to + 4) * unit_roundoff;
    const auto last = static_cast<std::size_t>(to * d), ds = static_cast<std::size_t>(d);
    for (std::size_t c = 0; c < ds; ++c) {
      margin_[c] = f * p0_[last + c];
      margin_[ds + c] = f * p1_[last + c];
      margin_[2 * ds + c] = f * p2_[last + c];
      margin_[3 * ds + c] = f * abs_sum[c];
    }
  }

  // What depends on the window length for this episode's max|x| (scalars; the geometry is shared).
  struct length_info {
    std::uint64_t epoch = 0;  // the reset it was built for
    const detail::dct_length_geometry* geometry = nullptr;
    double err = 0;        // bound on |computed − exact| for any coefficient of a window of this length
    double term = 0;       // rounding of one window energy's difference terms
    double decide_hi = 0;  // |γX̃| above: the measure's symbol is non-zero
    double decide_lo = 0;  // |γX̃| below: the measure's symbol is zero
    double iw0 = 0;        // slack/τ² (+∞ when τ is 0: nothing can be bounded)
    // slack/(μ_k τ²) and slack/(μ_k² τ²), k ≥ 1 (one more rounding than a table: inside the slack)
    [[nodiscard]] double w1(index k) const noexcept { return iw0 / geometry->mu[k]; }
    [[nodiscard]] double w2(index k) const noexcept { return iw0 / geometry->mu[k] / geometry->mu[k]; }
  };

  const length_info& info(index h) {
    length_info& g = lengths_[static_cast<std::size_t>(h)];
    if (g.epoch == epoch_) return g;
    const double u = unit_roundoff;
    g.geometry = &detail::dct_length_geometry::of(h);
    g.err = g.geometry->err_unit * max_abs_;
    g.term = g.geometry->term_unit * max_abs_ * max_abs_;
    const double tau = std::max(0.0, half_step_ - g.err);
    const double gap = 2.0 * scale_ * g.err;
    g.decide_hi = (0.5 + gap) * (1.0 + 8.0 * u);
    g.decide_lo = (0.5 - gap) * (1.0 - 8.0 * u);
    // The slack covers the relative rounding of μ, of the products and of the running residuals (all ≪ 1e-12).
    const double slack = 1.0 + 1e-12, tau2 = tau * tau;
    g.iw0 = tau2 > 0 ? slack / tau2 : std::numeric_limits<double>::infinity();
    g.epoch = epoch_;
    return g;
  }

  // Rows per block double from the first block up to this (even): few checks while most windows stop early, then
  // longer products for the windows that need most rows.
  static constexpr index max_block = 16;
  // Windows are counted whole (count_batch_impl) up to this many rows, or this many times the rows per dimension of
  // a window at the target if that is more.
  static constexpr index whole_window_rows = 16;
  static constexpr index whole_window_factor = 12;
  // Lanes are padded to a multiple of 8 doubles (one AVX-512 vector, two AVX2, four SSE2).
  static constexpr index lane_pad = 8;
  [[nodiscard]] static index round_up_lanes(index m) noexcept { return (m + lane_pad - 1) / lane_pad * lane_pad; }

// The kernels per instruction set (simd_dispatch), compiled only where called: the bodies below, inlined into a
  // caller built for that instruction set (their dimension loops are plain loops the compiler vectorizes at its
  // width), with count_batch_impl's lanes per vector and block rows to match.
  template <std::same_as<simd_baseline> Isa>
  ACTTOK_ALWAYS_INLINE index upper_bound_on(Isa, const length_info& g, index t, index h, index limit) {
    return upper_bound_impl(g, t, h, limit);
  }
  template <std::same_as<simd_baseline> Isa>
  ACTTOK_ALWAYS_INLINE void count_batch_on(Isa, const length_info& g, index h, std::span<const index> starts,
                                           double target, std::span<batch_count> out) {
    count_batch_impl<2, 16>(g, h, starts, target, out);
  }
#if ACTTOK_SIMD_DISPATCH
  template <std::same_as<simd_avx2> Isa>
  [[ACTTOK_TARGET_AVX2]] index upper_bound_on(Isa, const length_info& g, index t, index h, index limit) {
    return upper_bound_impl(g, t, h, limit);
  }
  template <std::same_as<simd_avx512> Isa>
  [[ACTTOK_TARGET_AVX512]] index upper_bound_on(Isa, const length_info& g, index t, index h, index limit) {
    return upper_bound_impl(g, t, h, limit);
  }
  template <std::same_as<simd_avx2> Isa>
  [[ACTTOK_TARGET_AVX2]] void count_batch_on(Isa, const length_info& g, index h, std::span<const index> starts,
                                             double target, std::span<batch_count> out) {
    count_batch_impl<4, 16>(g, h, starts, target, out);
  }
  template <std::same_as<simd_avx512> Isa>
  [[ACTTOK_TARGET_AVX512]] void count_batch_on(Isa, const length_info& g, index h, std::span<const index> starts,
                                               double target, std::span<batch_count> out) {
    count_batch_impl<8, 32>(g, h, starts, target, out);
  }
#endif

  // The body of upper_bound (compiled once per instruction set: its dimension loops are plain loops the compiler
  // vectorizes at that width).
  ACTTOK_ALWAYS_INLINE index upper_bound_impl(const length_info& g, index t, index h, index limit) {
    const detail::dct_length_geometry& geo = *g.geometry;
    const index d = d_;
    // 1/h rounded: one more relative rounding in (Σx)²/h, inside its (1 − 4u) (a vector division per dimension is
    // the slowest step here).
    const double u = unit_roundoff, inv_h = 1.0 / static_cast<double>(h), iw = g.iw0;
    const double* __restrict sa = ps_.data() + t * d;
    const double* __restrict sb = ps_.data() + (t + h) * d;
    const double* __restrict qa = p0_.data() + t * d;
    const double* __restrict qb = p0_.data() + (t + h) * d;
    const double* __restrict a1 = p1_.data() + t * d;
    const double* __restrict b1 = p1_.data() + (t + h - 1) * d;
    const double* __restrict a2 = p2_.data() + t * d;
    const double* __restrict b2 = p2_.data() + (t + std::max<index>(h - 2, 0)) * d;
    const double* __restrict x = padded_.data() + t * d;
    const double* __restrict m0 = margin_.data();
    const double* __restrict m1 = m0 + d;
    const double* __restrict m2 = m0 + 2 * d;
    const double* __restrict m3 = m0 + 3 * d;
    double* __restrict f0 = e0_.data();
    double* __restrict f1 = e1_.data();
    double* __restrict f2 = e2_.data();
    const double grow = static_cast<double>(2 * h - 1), term = g.term;
    ACTTOK_NO_ALIAS
    for (index c = 0; c < d; ++c) {
      // Σx² − (Σx)²/h from above: Σx² rounded up, |Σx| rounded down by its margin and the subtraction's rounding.
      // max(v, 0) as v/2 + |v|/2 (exact but for subnormals, never overflows): selects on selects would keep the loop
      // from vectorizing.
      const double sum = sb[c] - sa[c];
      const double below = std::abs(sum) * (1.0 - 2.0 * u) - 2.0 * m3[c];
      const double low = 0.5 * below + 0.5 * std::abs(below);
      const double q = qb[c] - qa[c], e1 = b1[c] - a1[c], e2 = b2[c] - a2[c];
      const double sq = (q > 0.0 ? q : 0.0) + m0[c] + term;
      const double rest = sq - low * low * inv_h * (1.0 - 4.0 * u);
      f0[c] = (0.5 * rest + 0.5 * std::abs(rest)) * (1.0 + 2.0 * u) * iw;
      const double first = x[d + c] - x[c];
      f1[c] = ((e1 > 0.0 ? e1 : 0.0) + m1[c] + term) * iw;
      f2[c] = (3.0 * first * first * (1.0 + 4.0 * u) + grow * ((e2 > 0.0 ? e2 : 0.0) + m2[c] + term)) * iw;
    }
    // Rows above the mean: j is possible while j ≤ e0, Σ_{i≤j} μ_i ≤ e1 and Σ_{i≤j} μ_i² ≤ e2, each side increasing in
    // j, so the possible j form a prefix 1 … j_c and Σ_c j_c is the number of (j, c) that pass, added up one j at a
    // time over all dimensions at once (a NaN energy, when τ is 0, fails no test: j_c = h − 1).
    index total = d;
    for (index j = 1; j < h && total < limit; ++j) {
      const double jd = static_cast<double>(j), c1 = geo.cum1[static_cast<std::size_t>(j)],
                   c2 = geo.cum2[static_cast<std::size_t>(j)];
      index grew = 0;
      for (index c = 0; c < d; ++c) grew += (!(jd > f0[c]) & !(c1 > f1[c]) & !(c2 > f2[c])) ? 1 : 0;
      if (grew == 0) break;  // no dimension passes j, so none passes a larger one
      total += grew;
    }
    return total;
  }

  // The body of count_batch for W-lane vectors and R vector registers (compiled once per instruction set; the
  // lane loops are plain loops the compiler vectorizes at that width).
  template <int W, int R>
  ACTTOK_ALWAYS_INLINE void count_batch_impl(const length_info& g, index h, std::span<const index> starts, double target,
                                            std::span<batch_count> out) {
    const index d = d_, nb = static_cast<index>(starts.size());
    const index hs = (h + 1) / 2, hd = h / 2;
    index lanes = round_up_lanes(nb * d);  // the row stride of every per-lane array
    double* const s = fold_s_.data();
    double* const df = fold_d_.data();
    double* const ce = coef_e_.data();
    double* const co = coef_o_.data();
    double* const r0 = r0_.data();
    double* const r1 = r1_.data();
    double* const r2 = r2_.data();
    double* const nz = nonzero_.data();
    double* const maybe = possible_.data();
    std::int32_t* const tail = tail_.data();
    index* const active = active_.data();
    const double* const x = padded_.data();
    const double term = g.term;
    const detail::dct_length_geometry& geo = *g.geometry;
    const double grow = 1.0 + 4.0 * unit_roundoff;
    // About the rows per dimension a window at the target has non-zero.
    const auto rows_at_target = static_cast<index>(std::ceil(target / static_cast<double>(2 * d)));
    // A window is computed whole, every row without the energies (no bracket, every count exact or unsure), where
    // its products cost less than the energies' set-up and updates and the rounds of decisions would save: when it
    // is short for its target, and always when D is below one lane vector (each start then has few lanes to share
    // its decisions and compaction). Measured on the shared datasets (bench_chunking): whole windows are faster for
    // D = 2 and 7 at every level, and for D = 26 up to 12 rows per dimension at the target; beyond, the early stop
    // pays (unitree level 4: windows of ~40 rows, ~4.4 non-zero rows per dimension).
    const bool whole = d < lane_pad || h <= std::max(whole_window_rows, whole_window_factor * rows_at_target);

    // Fold every window and, unless it is counted whole, set up its energies (one lane per start and dimension).
    // The buffers never overlap: restrict-qualified pointers, and ACTTOK_NO_ALIAS where GCC ignores them.
    const double* __restrict m0 = margin_.data();
    const double* __restrict m1 = m0 + d;
    const double* __restrict m2 = m0 + 2 * d;
    for (index b = 0; b < nb; ++b) {
      const index t = starts[static_cast<std::size_t>(b)];
      ACTTOK_ASSERT(t >= 0 && t + h <= rows_);
      for (index n = 0; n < hd; ++n) {
        const double* __restrict lo = x + (t + n) * d;
        const double* __restrict hi = x + (t + h - 1 - n) * d;
        double* __restrict sl = s + n * lanes + b * d;
        double* __restrict dl = df + n * lanes + b * d;
        ACTTOK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          sl[c] = lo[c] + hi[c];
          dl[c] = lo[c] - hi[c];
        }
      }
      if (h % 2 != 0) {
        const double* __restrict mid = x + (t + hd) * d;
        double* __restrict sl = s + hd * lanes + b * d;
        for (index c = 0; c < d; ++c) sl[c] = mid[c];
      }
      active[b] = b;
      if (whole) continue;
      double* __restrict e0 = r0 + b * d;
      double* __restrict e1 = r1 + b * d;
      double* __restrict e2 = r2 + b * d;
      const double* __restrict q_a = p0_.data() + t * d;
      const double* __restrict q_b = p0_.data() + (t + h) * d;
      for (index c = 0; c < d; ++c) e0[c] = std::max(q_b[c] - q_a[c], 0.0) + m0[c] + term;
      if (h >= 2) {
        const double* __restrict a1 = p1_.data() + t * d;
        const double* __restrict b1 = p1_.data() + (t + h - 1) * d;
        const double* __restrict a2 = p2_.data() + t * d;
        const double* __restrict b2 = p2_.data() + (t + h - 2) * d;
        const double* __restrict xf = x + t * d;
        const double* __restrict xe = x + (t + h - 2) * d;
        ACTTOK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          const double first = xf[d + c] - xf[c], end = xe[d + c] - xe[c];
          e1[c] = std::max(b1[c] - a1[c], 0.0) + m1[c] + term;
          e2[c] = (first * first + end * end) * grow + std::max(b2[c] - a2[c], 0.0) + m2[c] + term;
        }
      } else {
        for (index c = 0; c < d; ++c) e1[c] = e2[c] = 0.0;  // no row beyond the mean
      }
    }
    for (index l = nb * d; l < lanes; ++l) {  // padding lanes: zeros, never read back
      for (index n = 0; n < hs; ++n) s[n * lanes + l] = 0.0;
      for (index n = 0; n < hd; ++n) df[n * lanes + l] = 0.0;
      r0[l] = r1[l] = r2[l] = 0.0;
    }
    for (index l = 0; l < lanes; ++l) nz[l] = maybe[l] = 0.0;

    index na = nb;      // active starts, packed at lanes [0, na·d)
    index width = lanes;
    index k = 0;        // rows [0, k) are done for every active lane
    // The first block: about the rows per dimension of a window at the target, plus two (a block that stops most
    // windows saves a round of decisions; a longer one wastes products). The schedule changes only the brackets of
    // windows below the target, never an exact count. A block has an even number of rows (k stays even) unless it is
    // the last.
    index block = whole ? h : target > 0 ? std::clamp<index>(2 * rows_at_target + 2, 2, max_block) : 4;
    const double scale = scale_, err = g.err, hi_cut = g.decide_hi, lo_cut = g.decide_lo;
    while (true) {
      const index end = std::min(k + block, h);
      const index ne = (end - k + 1) / 2, no = (end - k) / 2;  // even rows k, k + 2, …; odd rows k + 1, …
      dct_product<double, W, R>(geo.even.data() + (k / 2) * hs, ne, hs, s, lanes, ce, lanes, width);
      if (no > 0) dct_product<double, W, R>(geo.odd.data() + (k / 2) * hd, no, hd, df, lanes, co, lanes, width);
      for (index kk = k; kk < end; ++kk) {
        const double* xk = ((kk - k) % 2 == 0 ? ce : co) + ((kk - k) / 2) * lanes;
        if (whole) decide_row<false>(xk, r0, r1, r2, nz, maybe, width, scale, err, hi_cut, lo_cut, geo.mu[kk]);
        else decide_row<true>(xk, r0, r1, r2, nz, maybe, width, scale, err, hi_cut, lo_cut, geo.mu[kk]);
      }
      k = end;
      if (k < h) {
        tail_bounds(r0, r1, r2, tail, width, g.iw0, g.w1(k), g.w2(k), static_cast<double>(h - k));
      } else {
        for (index l = 0; l < width; ++l) tail[l] = 0;
      }
      // Decide each active start; keep the undecided ones packed at the front.
      index kept = 0;
      for (index a = 0; a < na; ++a) {
        const index b = active[a];
        const index base = a * d;
        // Whole numbers: summed as integers, which vectorizes (a double sum keeps its order)
        std::int32_t sure = 0, possible = 0, rest = 0;
        for (index c = 0; c < d; ++c) {
          sure += static_cast<std::int32_t>(nz[base + c]);
          possible += static_cast<std::int32_t>(maybe[base + c]);
          rest += tail[base + c];
        }
        batch_count& o = out[static_cast<std::size_t>(b)];
        o.lo = sure;
        o.hi = o.lo + rest;
        o.unsure = possible > sure;  // a symbol between the cuts
        if (o.unsure || rest == 0 || static_cast<double>(o.hi) < target) continue;  // decided
        if (kept != a) move_lanes(a * d, kept * d, hs, hd, lanes);
        active[kept++] = b;
      }
      if (kept == 0) return;
      na = kept;
      width = round_up_lanes(na * d);
      block = std::min(2 * block, max_block);
    }
  }

  // One coefficient row of every lane: counts the symbols it decides non-zero and those that may be non-zero, and
  // (Energies) removes what the row certainly holds from the lane's three energies. Separate restrict-qualified
  // arrays and selects instead of branches, so that the loop vectorizes.
  template <bool Energies>
  ACTTOK_ALWAYS_INLINE static void decide_row(const double* __restrict xk, [[maybe_unused]] double* __restrict r0,
                                             [[maybe_unused]] double* __restrict r1,
                                             [[maybe_unused]] double* __restrict r2, double* __restrict nz,
                                             double* __restrict maybe, index width, double scale,
                                             [[maybe_unused]] double err, double hi_cut, double lo_cut,
                                             [[maybe_unused]] double mu) {
    for (index l = 0; l < width; ++l) {
      const double v = std::abs(scale * xk[l]);
      nz[l] += v > hi_cut ? 1.0 : 0.0;
      maybe[l] += v >= lo_cut ? 1.0 : 0.0;  // every non-zero one too: the undecided are maybe − nz
      if constexpr (Energies) {
        const double a = std::abs(xk[l]);
        const double lb = a > err ? a - err : 0.0;  // a lower bound on the exact |X|
        const double l2 = lb * lb;
        r0[l] -= l2;
        r1[l] -= mu * l2;
        r2[l] -= mu * mu * l2;
      }
    }
  }

  // At most how many rows from k on are non-zero, per lane: ⌊min(h − k, r0·w0, r1·w1, r2·w2)⌋, 0 when negative.
  ACTTOK_ALWAYS_INLINE static void tail_bounds(const double* __restrict r0, const double* __restrict r1,
                                              const double* __restrict r2, std::int32_t* __restrict tail, index width,
                                              double w0, double w1, double w2, double cap) {
    for (index l = 0; l < width; ++l) {
      // From the cap down: a NaN product (0 · ∞ when τ is 0) fails every comparison and leaves the cap.
      double v = cap;
      v = r0[l] * w0 < v ? r0[l] * w0 : v;
      v = r1[l] * w1 < v ? r1[l] * w1 : v;
      v = r2[l] * w2 < v ? r2[l] * w2 : v;
      v = v > 0.0 ? v : 0.0;
      tail[l] = static_cast<std::int32_t>(v);  // ⌊v⌋ for v ≥ 0
    }
  }

  // Moves the lanes [from, from + D) of every per-lane array to [to, to + D) (to < from).
  ACTTOK_ALWAYS_INLINE void move_lanes(index from, index to, index hs, index hd, index lanes) {
    const index d = d_;
    for (index n = 0; n < hs; ++n)
      for (index c = 0; c < d; ++c) fold_s_[static_cast<std::size_t>(n * lanes + to + c)] = fold_s_[static_cast<std::size_t>(n * lanes + from + c)];
    for (index n = 0; n < hd; ++n)
      for (index c = 0; c < d; ++c) fold_d_[static_cast<std::size_t>(n * lanes + to + c)] = fold_d_[static_cast<std::size_t>(n * lanes + from + c)];
    for (auto* v : {&r0_, &r1_, &r2_, &nonzero_, &possible_})
      for (index c = 0; c < d; ++c) (*v)[static_cast<std::size_t>(to + c)] = (*v)[static_cast<std::size_t>(from + c)];
  }

  index d_ = 0;
  index n_ = 0;         // the episode's rows
  index rows_ = 0;      // rows the counter may be asked about
  index prepared_ = 0;  // rows [0, prepared_) of padded_ and the prefix sums are ready
  double scale_ = 1.0;
  double half_step_ = 0.5;  // 0.5/(γ(1 + u)): |X| above it may round to a non-zero symbol
  double max_abs_ = 0;
  std::uint64_t epoch_ = 0;                // counts resets: a length_info of an earlier one is stale
  std::vector<double> padded_;             // rows_×D, row-major; rows past the episode repeat its last action
  std::vector<double> ps_, p0_, p1_, p2_;  // (rows_ + 1)×D prefix sums of x, x², (Δx)², (Δ²x)²
  std::vector<double> abs_sum_;            // Σ|x| over the prepared rows, per dimension
  std::vector<double> margin_;             // 4×D absolute margins of the three energies and of Σx
  std::vector<length_info> lengths_;  // by window length, built on first use in each episode
  std::vector<double> e0_, e1_, e2_;  // upper_bound's per-dimension scratch
  // count_batch's scratch: folded windows (row n, lane = start × D + dimension), a block of coefficient rows, the
  // per-lane residual energies, decided non-zero symbols, possibly non-zero ones and tail bounds; positions of active
  // starts.
  std::vector<double> fold_s_, fold_d_, coef_e_, coef_o_, r0_, r1_, r2_, nonzero_, possible_;
  std::vector<std::int32_t> tail_;
  std::vector<index> active_;
};
}  // namespace lazy
using dct_window_counter = lazy::dct_window_counter<>;

}  // namespace acttok::detail
