// SPDX-License-Identifier: Apache-2.0
// acttok: orthonormal DCT-II along time (FAST's transform), with truncation and rendering at any length.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/transform/concepts.hpp"
#include "acttok/transform/detail/basis_cache.hpp"

#include <cmath>
#include <numbers>

namespace acttok {

/// Orthonormal DCT-II along the time axis of an action chunk (scipy.fft.dct(x, type=2, axis=0, norm="ortho")):
///   X_k = c_k Σ_n x_n cos(π k (2n+1) / 2N),  c_0 = √(1/N), c_k = √(2/N).
/// Full mode (default): an H×D chunk gives H×D coefficients; row k is frequency k.
/// Truncated mode `dct2{K, N}`: keeps the first K rows (the Fourier flow-matching code), expressed at the
/// reference length N, so a chunk of any length n gives coefficients of the same curve (scaled by √(N/n)).
/// `inverse(coeffs, n)` renders the cosine series at n samples and keeps the trajectory's amplitude: the same
/// coefficients rendered at 2H give the same curve sampled twice as densely (orthonormal coefficients scale with
/// √length, so rendering uses the reference length's c_k).
/// Bases are built once per length and cached (thread-safe); products run in the input's precision.
/// @see Pertsch et al. 2025 (FAST), DCT step; Fourier flow matching eqs. 1–2.
class dct2 {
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

  /// Coefficient rows for an n-row chunk.
  [[nodiscard]] index rows_for(index n) const noexcept { return truncated() ? keep_ : n; }
  /// Chunk length implied by R coefficient rows: R in full mode; 0 (unknown, any rate) when truncated.
  [[nodiscard]] index natural_length(index rows) const noexcept { return truncated() ? 0 : rows; }

  [[nodiscard]] bool truncated() const noexcept { return keep_ > 0; }
  [[nodiscard]] index keep() const noexcept { return keep_; }
  [[nodiscard]] index reference_length() const noexcept { return reference_length_; }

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
      const double nd = static_cast<double>(n);
      for (index k = 0; k < n; ++k) {
        const double c = k == 0 ? std::sqrt(1.0 / nd) : std::sqrt(2.0 / nd);
        for (index i = 0; i < n; ++i) {
          // Reduce the angle's integer multiple of π exactly (k(2i+1) mod 4n) before cos, for accuracy at large n.
          const auto m = (k * (2 * i + 1)) % (4 * n);
          b(k, i) = static_cast<S>(c * std::cos(std::numbers::pi * static_cast<double>(m) / (2.0 * nd)));
        }
      }
      return b;
    }
  };

  template <Real S>
  [[nodiscard]] matrix<S> forward_impl(const Eigen::Ref<const matrix<S>>& chunk) const {
    const index n = chunk.rows();
    if (n < 1) detail::raise<invalid_input>("dct2::forward: chunk has 0 rows, expected at least 1");
    const matrix<S>& b = basis<S>(n);
    if (!truncated()) return b * chunk;
    // Frequencies at or above n are not determined by n samples: they are zero (minimum-norm).
    matrix<S> out = matrix<S>::Zero(keep_, chunk.cols());
    const index rows = std::min(keep_, n);
    out.topRows(rows).noalias() = b.topRows(rows) * chunk;
    if (n != reference_length_) out *= static_cast<S>(std::sqrt(static_cast<double>(reference_length_) / static_cast<double>(n)));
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
    if (!truncated() && n == r) return basis<S>(n).transpose() * coeffs;  // the orthonormal inverse
    // Render the cosine series at n samples with the reference length's normalisation (amplitude-consistent).
    const index ref = truncated() ? reference_length_ : r;
    const double nd = static_cast<double>(n), refd = static_cast<double>(ref);
    matrix<S> synth(n, r);
    for (index k = 0; k < r; ++k) {
      const double c = k == 0 ? std::sqrt(1.0 / refd) : std::sqrt(2.0 / refd);
      for (index i = 0; i < n; ++i)
        synth(i, k) = static_cast<S>(c * std::cos(std::numbers::pi * static_cast<double>(k) *
                                                  (2.0 * static_cast<double>(i) + 1.0) / (2.0 * nd)));
    }
    return synth * coeffs;
  }

  index keep_ = 0;              // 0: full transform
  index reference_length_ = 0;  // amplitude reference of a truncated transform
};

static_assert(Transform<dct2>);

}  // namespace acttok
