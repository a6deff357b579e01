// SPDX-License-Identifier: Apache-2.0
// acttok: orthonormal DCT-II along time (FAST's transform), with truncation and rendering at any length.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/transform/concepts.hpp"
#include "acttok/transform/detail/basis_cache.hpp"
#include "acttok/transform/detail/dct_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace acttok {

namespace policy {
/// Orthonormal DCT-II along the time axis of an action chunk (scipy.fft.dct(x, type=2, axis=0, norm="ortho")):
///   X_k = c_k Σ_n x_n cos(π k (2n+1) / 2N),  c_0 = √(1/N), c_k = √(2/N).
/// Full mode (default): an H×D chunk gives H×D coefficients; row k is frequency k.
/// Truncated mode `dct2{K, N}`: keeps the first K rows (the Fourier flow-matching code), expressed at the
/// reference length N, so a chunk of any length n gives coefficients of the same curve (scaled by √(N/n)).
/// `inverse(coeffs, n)` renders the cosine series at n samples and keeps the trajectory's amplitude: the same
/// coefficients rendered at 2H give the same curve sampled twice as densely (orthonormal coefficients scale with
/// √length, so rendering uses the reference length's c_k).
/// Bases are built once per length and cached (thread-safe); products run in the input's precision.
/// Speed: the full transform and its inverse run on the even/odd folded basis (detail::dct_plan: 938 instead of
/// 2500 multiplies per column at H = 50), in registers, with AVX2 or AVX-512 picked at run time on x86-64; the
/// batch forms run many chunks per call without allocating per chunk. Results agree with the plain product
/// (`basis(H) * chunk`) to rounding (a few ulps), not bit for bit, and may differ in the last bits between CPUs.
/// @see Pertsch et al. 2025 (FAST), DCT step; Fourier flow matching eqs. 1–2.
template <class Tag = void>
class dct2 {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using matrix_f = lazy_t<Tag, acttok::matrix_f>;
  using json = lazy_t<Tag, acttok::json>;

 public:
  static constexpr std::string_view kind = "dct2";

  /// Full DCT: as many coefficients as timesteps.
  dct2() = default;

  /// Truncated DCT: the first `keep` coefficients per dimension, amplitude referred to chunks of `reference_length`.
  /// @throws invalid_input unless 1 <= keep and 1 <= reference_length
  dct2(index keep, index reference_length) : keep_(keep), reference_length_(reference_length) {
    if (keep < 1) detail::raise<invalid_input>("dct2: keep is ", keep, ", expected at least 1");
    if (reference_length < 1)
      detail::raise<invalid_input>("dct2: reference_length is ", reference_length, ", expected at least 1");
  }

  /// H×D chunk → R×D coefficients (R = H, or K when truncated). @throws invalid_input if the chunk has no rows.
  [[nodiscard]] matrix_f forward(const Eigen::Ref<const matrix_f>& chunk) const { return forward_impl<float>(chunk); }
  [[nodiscard]] matrix_d forward(const Eigen::Ref<const matrix_d>& chunk) const { return forward_impl<double>(chunk); }

  /// R×D coefficients → n×D chunk. @throws invalid_input if n < 1, or R differs from K when truncated.
  [[nodiscard]] matrix_f inverse(const Eigen::Ref<const matrix_f>& coeffs, index n) const {
    return inverse_impl<float>(coeffs, n);
  }
  [[nodiscard]] matrix_d inverse(const Eigen::Ref<const matrix_d>& coeffs, index n) const {
    return inverse_impl<double>(coeffs, n);
  }

  /// Forward transform of many chunks of the same length h in one call (the layout of a C-order [count, h, D]
  /// array, as scipy.fft.dct(x, axis=1) takes it): `stacked` is (count·h)×D, chunk c in rows [c·h, (c+1)·h).
  /// Chunk c of the result, rows [c·R, (c+1)·R) of the (count·R)×D output, equals forward() of chunk c exactly.
  /// @throws invalid_input if h < 1 or the row count is not a multiple of h
  [[nodiscard]] matrix_f forward_batch(const Eigen::Ref<const matrix_f>& stacked, index h) const {
    return forward_batch_impl<float>(stacked, h);
  }
  [[nodiscard]] matrix_d forward_batch(const Eigen::Ref<const matrix_d>& stacked, index h) const {
    return forward_batch_impl<double>(stacked, h);
  }

  /// Inverse of many codes of r coefficient rows each, rendered at n rows: (count·r)×D → (count·n)×D; block c
  /// equals inverse() of block c exactly.
  /// @throws invalid_input if r < 1, the row count is not a multiple of r, or inverse() would throw
  [[nodiscard]] matrix_f inverse_batch(const Eigen::Ref<const matrix_f>& stacked, index r, index n) const {
    return inverse_batch_impl<float>(stacked, r, n);
  }
  [[nodiscard]] matrix_d inverse_batch(const Eigen::Ref<const matrix_d>& stacked, index r, index n) const {
    return inverse_batch_impl<double>(stacked, r, n);
  }

  /// Coefficient rows for an n-row chunk.
  [[nodiscard]] index rows_for(index n) const noexcept { return truncated() ? keep_ : n; }
  /// Chunk length implied by R coefficient rows: R in full mode; 0 (unknown, any rate) when truncated.
  [[nodiscard]] index natural_length(index rows) const noexcept { return truncated() ? 0 : rows; }

  [[nodiscard]] bool truncated() const noexcept { return keep_ > 0; }
  [[nodiscard]] index keep() const noexcept { return keep_; }
  [[nodiscard]] index reference_length() const noexcept { return reference_length_; }

  /// Plans of lengths up to this are cached for the program's life (all of them together take ~25 MB; a plan of
  /// length n holds ~n²/2.7 values). Longer ones — in practice a hostile code that decodes to hundreds of rows — get
  /// a plan for the one call, so memory stays bounded whatever lengths a model sends (caching every length once
  /// grew a fuzzed decoder past 2 GB).
  static constexpr index max_cached_plan_length = 256;

  /// The n×n orthonormal DCT-II matrix in precision S (row k = frequency k), cached per n.
  /// @throws invalid_input if n < 1
  template <Real S>
  [[nodiscard]] static const matrix<S>& basis(index n) {
    if (n < 1) detail::raise<invalid_input>("dct2::basis: length ", n, ", expected at least 1");
    static detail::basis_cache<matrix<S>, build_basis<S>> cache;
    return cache.get(n);
  }

  [[nodiscard]] json to_json() const {
    return {{"kind", kind}, {"keep", keep_}, {"reference_length", reference_length_}};
  }
  [[nodiscard]] static dct2 from_json(const json& j) {
    const auto keep = detail::get_field<index>(j, "dct2::from_json", "keep");
    const auto ref = detail::get_field<index>(j, "dct2::from_json", "reference_length");
    if (keep == 0 && ref == 0) return {};
    try {
      return dct2(keep, ref);
    } catch (const invalid_input& e) {
      detail::raise<format_error>("dct2::from_json: ", e.what());
    }
  }

  friend bool operator==(const dct2&, const dct2&) = default;

 private:
  template <Real S>
  struct build_basis {
    matrix<S> operator()(index n) const {
      matrix<S> b(n, n);
      for (index k = 0; k < n; ++k)
        for (index i = 0; i < n; ++i) b(k, i) = static_cast<S>(detail::dct_basis_entry(n, k, i));
      return b;
    }
  };

  template <Real S>
  struct build_plan {
    detail::dct_plan<S> operator()(index n) const { return detail::dct_plan<S>(n); }
  };

  /// The folded factorization of the n-point transform, cached per n like the basis.
  template <Real S>
  [[nodiscard]] static const detail::dct_plan<S>& plan(index n) {
    static detail::basis_cache<detail::dct_plan<S>, build_plan<S>> cache;
    return cache.get(n);
  }

  /// The plan for one call: the cached one, or one owned for the call's duration past max_cached_plan_length.
  template <Real S>
  class plan_for_call {
   public:
    explicit plan_for_call(index n) : cached_(n <= max_cached_plan_length ? &plan<S>(n) : nullptr) {
      if (cached_ == nullptr) owned_.emplace(n);
    }
    [[nodiscard]] const detail::dct_plan<S>* get() const noexcept { return cached_ != nullptr ? cached_ : &*owned_; }

   private:
    const detail::dct_plan<S>* cached_;
    std::optional<detail::dct_plan<S>> owned_;
  };

  // Runs the full forward transform of `count` chunks of n rows from `in` (row stride in_ld) into `out` (row
  // stride out_ld), keeping the first `rows` coefficient rows of each.
  template <Real S>
  static void forward_rows(const S* in, index in_ld, index n, index d, index count, S* out, index out_ld, index rows) {
    if (count == 0 || d == 0) return;
    const plan_for_call<S> p(n);
    detail::dct_forward<S>({p.get(), in, in_ld, n * in_ld, out, out_ld, rows * out_ld, d, count, rows});
  }

  // A truncated plan's coefficients: the first min(K, n) rows of the full transform (rows at or above n are not
  // determined by n samples: zero, the minimum-norm choice), referred to the reference length.
  template <Real S>
  void truncate_into(const S* in, index in_ld, index n, index d, S* out, index out_ld) const {
    const index rows = std::min(keep_, n);
    forward_rows<S>(in, in_ld, n, d, 1, out, out_ld, rows);
    for (index k = rows; k < keep_; ++k)
      for (index c = 0; c < d; ++c) out[k * out_ld + c] = S(0);
    if (n != reference_length_) {
      const auto g = static_cast<S>(std::sqrt(static_cast<double>(reference_length_) / static_cast<double>(n)));
      for (index k = 0; k < rows; ++k)
        for (index c = 0; c < d; ++c) out[k * out_ld + c] *= g;
    }
  }

  template <Real S>
  [[nodiscard]] matrix<S> forward_impl(const Eigen::Ref<const matrix<S>>& chunk) const {
    const index n = chunk.rows(), d = chunk.cols();
    if (n < 1) detail::raise<invalid_input>("dct2::forward: chunk has 0 rows, expected at least 1");
    matrix<S> out(rows_for(n), d);
    if (!truncated()) forward_rows<S>(chunk.data(), chunk.outerStride(), n, d, 1, out.data(), d, n);
    else truncate_into<S>(chunk.data(), chunk.outerStride(), n, d, out.data(), d);
    return out;
  }

  template <Real S>
  [[nodiscard]] matrix<S> forward_batch_impl(const Eigen::Ref<const matrix<S>>& stacked, index h) const {
    if (h < 1) detail::raise<invalid_input>("dct2::forward_batch: chunk length ", h, ", expected at least 1");
    if (stacked.rows() % h != 0)
      detail::raise<invalid_input>("dct2::forward_batch: ", stacked.rows(), " rows are not a whole number of chunks of ",
                                   h, " rows");
    const index count = stacked.rows() / h, d = stacked.cols(), r = rows_for(h);
    matrix<S> out(count * r, d);
    if (!truncated()) {
      forward_rows<S>(stacked.data(), stacked.outerStride(), h, d, count, out.data(), d, h);
    } else {
      for (index c = 0; c < count; ++c)
        truncate_into<S>(stacked.data() + c * h * stacked.outerStride(), stacked.outerStride(), h, d,
                         out.data() + c * r * d, d);
    }
    return out;
  }

  template <Real S>
  [[nodiscard]] matrix<S> inverse_impl(const Eigen::Ref<const matrix<S>>& coeffs, index n) const {
    const index r = coeffs.rows();
    if (n < 1) detail::raise<invalid_input>("dct2::inverse: output length ", n, ", expected at least 1");
    if (r < 1) detail::raise<invalid_input>("dct2::inverse: coefficients have 0 rows, expected at least 1");
    if (truncated() && r != keep_)
      detail::raise<invalid_input>("dct2::inverse: coefficients have ", r, " rows, expected ", keep_,
                                   " (the kept coefficients)");
    if (!truncated() && n == r) {  // the orthonormal inverse, on the folded basis
      matrix<S> out(n, coeffs.cols());
      if (coeffs.cols() > 0)
        detail::dct_inverse<S>({plan_for_call<S>(n).get(), coeffs.data(), coeffs.outerStride(), 0, out.data(),
                                coeffs.cols(), 0, coeffs.cols(), 1, n});
      return out;
    }
    matrix<S> out(n, coeffs.cols());
    synthesize_into<S>(synthesis<S>(r, n), coeffs, out);
    return out;
  }

  template <Real S>
  [[nodiscard]] matrix<S> inverse_batch_impl(const Eigen::Ref<const matrix<S>>& stacked, index r, index n) const {
    if (r < 1) detail::raise<invalid_input>("dct2::inverse_batch: code length ", r, " rows, expected at least 1");
    if (stacked.rows() % r != 0)
      detail::raise<invalid_input>("dct2::inverse_batch: ", stacked.rows(), " rows are not a whole number of codes of ",
                                   r, " rows");
    if (n < 1) detail::raise<invalid_input>("dct2::inverse_batch: output length ", n, ", expected at least 1");
    if (truncated() && r != keep_)
      detail::raise<invalid_input>("dct2::inverse_batch: codes have ", r, " rows, expected ", keep_,
                                   " (the kept coefficients)");
    const index count = stacked.rows() / r, d = stacked.cols();
    matrix<S> out(count * n, d);
    if (count == 0 || d == 0) return out;
    if (!truncated() && n == r) {
      detail::dct_inverse<S>({plan_for_call<S>(n).get(), stacked.data(), stacked.outerStride(),
                              r * stacked.outerStride(), out.data(), d, n * d, d, count, n});
      return out;
    }
    const matrix<S> synth = synthesis<S>(r, n);
    for (index c = 0; c < count; ++c) synthesize_into<S>(synth, stacked.middleRows(c * r, r), out.middleRows(c * n, n));
    return out;
  }

  // out = synth · coeffs, each sum in the order of k. A plain loop: the matrices are small, and Eigen's general
  // matrix product would add about a second and a half of compile time to every program that decodes.
  template <Real S>
  static void synthesize_into(const matrix<S>& synth, const Eigen::Ref<const matrix<S>>& coeffs,
                              Eigen::Ref<matrix<S>> out) {
    const index d = coeffs.cols();
    for (index i = 0; i < synth.rows(); ++i) {
      S* row = out.row(i).data();
      std::fill(row, row + d, S(0));
      for (index k = 0; k < synth.cols(); ++k) {
        const S w = synth(i, k);
        const S* c = coeffs.row(k).data();
        for (index j = 0; j < d; ++j) row[j] += w * c[j];
      }
    }
  }

  // The n×r matrix rendering r cosine coefficients at n samples with the reference length's normalisation
  // (amplitude-consistent: the same coefficients at 2n give the same curve sampled twice as densely).
  template <Real S>
  [[nodiscard]] matrix<S> synthesis(index r, index n) const {
    const index ref = truncated() ? reference_length_ : r;
    const double nd = static_cast<double>(n), refd = static_cast<double>(ref);
    matrix<S> synth(n, r);
    for (index k = 0; k < r; ++k) {
      const double c = k == 0 ? std::sqrt(1.0 / refd) : std::sqrt(2.0 / refd);
      for (index i = 0; i < n; ++i)
        synth(i, k) = static_cast<S>(c * std::cos(std::numbers::pi * static_cast<double>(k) *
                                                  (2.0 * static_cast<double>(i) + 1.0) / (2.0 * nd)));
    }
    return synth;
  }

  index keep_ = 0;              // 0: full transform
  index reference_length_ = 0;  // amplitude reference of a truncated transform
};
}  // namespace policy
using dct2 = policy::dct2<>;

static_assert(Transform<dct2>);

}  // namespace acttok
