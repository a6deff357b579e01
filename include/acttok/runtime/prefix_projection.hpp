// SPDX-License-Identifier: Apache-2.0
// acttok: projection of a decoded chunk onto "its first d actions equal the frozen ones", least change in coefficients.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/transform/concepts.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace acttok {

/// The n×r synthesis matrix S of a linear transform at output length n (chunk = S · coefficients, per column):
/// the transform's own inverse applied to the r×r identity, so it is exactly what decode renders (DCT-II full or
/// truncated at any length, B-spline evaluation).
/// @throws invalid_input as T::inverse (n < 1, or rows the transform does not take)
template <Transform T>
[[nodiscard]] matrix_d synthesis_matrix(const T& transform, index coefficient_rows, index length) {
  return transform.inverse(matrix_d(matrix_d::Identity(coefficient_rows, coefficient_rows)), length);
}

/// Weights of coefficient row k, w_k = (1 + k)^s: with s > 0 the correction is the one of least weighted norm
/// Σ_k w_k² |Δc_k|², which shifts change from high to low frequencies (s = 2 for the DCT makes the correction of
/// a residual at the prefix a smooth, cubic-spline-like curve; s = 0 is the plain Euclidean norm).
/// @throws invalid_input if s is negative or not finite
[[nodiscard]] inline std::vector<double> frequency_weights(index rows, double s) {
  if (!(s >= 0.0) || !std::isfinite(s))
    detail::raise<invalid_input>("frequency_weights: exponent is ", s, ", expected a finite value >= 0");
  std::vector<double> w(static_cast<std::size_t>(rows));
  for (index k = 0; k < rows; ++k) w[static_cast<std::size_t>(k)] = std::pow(1.0 + static_cast<double>(k), s);
  return w;
}

namespace policy {
/// The affine subspace {c : A c = p} of coefficients whose rendered chunk starts with the frozen actions p
/// (A = the first d rows of the synthesis matrix S, n×r), and the projection onto it that changes the
/// coefficients least in the weighted norm ‖W Δc‖ (W = diag(w), default identity):
///   c' = c + W⁻¹ B⁺ (p − A c),   B = A W⁻¹,
/// which for W = I and A of full row rank is c + Aᵀ(AAᵀ)⁻¹(p − Ac). Each action dimension is a column, projected
/// on its own (the constraint and the norm separate by column).
/// Rank: when rank(A) = d (d ≤ r and the rows independent) the prefix is matched exactly (`exact()`); when d > r, or
/// the rows are dependent (a B-spline's first samples can see fewer than d control points), no coefficients match
/// every frozen action, and c' matches them in least squares (the B⁺ solution: least-squares prefix residual, and
/// among those the least weighted change). Singular values below max(d, r)·ε·σ_max count as zero.
/// Note: for the full orthonormal DCT with W = I, AAᵀ = I, and the least change in the coefficients is the least
/// change in time: the projection overwrites the d frozen rows and leaves the others as they were. A smooth
/// continuation needs frequency weights (frequency_weights) or a short basis (truncated DCT, B-splines).
template <class Tag = void>
class prefix_projection {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using vector_x = lazy_t<Tag, Eigen::VectorXd>;
  using matrix_x = lazy_t<Tag, Eigen::MatrixXd>;

 public:
  /// @param synthesis  n×r synthesis matrix (synthesis_matrix)
  /// @param frozen     d, the number of frozen leading actions, 0 <= d <= n
  /// @param weights    r positive finite weights, or empty for the Euclidean norm
  /// @throws invalid_input on d outside [0, n], a synthesis matrix without rows or columns or with non-finite
  ///         entries, or weights of the wrong size or not positive and finite
  prefix_projection(matrix_d synthesis, index frozen, const std::vector<double>& weights = {})
      : synthesis_(std::move(synthesis)), frozen_(frozen) {
    constexpr const char* where = "prefix_projection";
    const index n = synthesis_.rows(), r = synthesis_.cols();
    if (n < 1 || r < 1)
      detail::raise<invalid_input>(where, ": synthesis matrix is ", n, "x", r, ", expected at least 1x1");
    if (!synthesis_.allFinite()) detail::raise<invalid_input>(where, ": synthesis matrix has non-finite entries");
    if (frozen < 0 || frozen > n)
      detail::raise<invalid_input>(where, ": frozen prefix of ", frozen, " actions, expected [0, ", n,
                                   "] (the chunk length)");
    vector_x inv_w = vector_x::Ones(r);
    if (!weights.empty()) {
      if (static_cast<index>(weights.size()) != r)
        detail::raise<invalid_input>(where, ": ", weights.size(), " weights for ", r, " coefficient rows");
      for (index k = 0; k < r; ++k) {
        const double w = weights[static_cast<std::size_t>(k)];
        if (!(w > 0.0) || !std::isfinite(w))
          detail::raise<invalid_input>(where, ": weight ", k, " is ", w, ", expected a finite value > 0");
        inv_w[k] = 1.0 / w;
      }
    }
    correction_ = matrix_d::Zero(r, frozen);
    chunk_correction_ = matrix_d::Zero(n, frozen);
    if (frozen == 0) return;
    const matrix_d b = synthesis_.topRows(frozen) * inv_w.asDiagonal();
    const Eigen::JacobiSVD<matrix_x> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const vector_x& sigma = svd.singularValues();
    const double tol = static_cast<double>(std::max(frozen, r)) * std::numeric_limits<double>::epsilon() *
                       (sigma.size() > 0 ? sigma[0] : 0.0);
    matrix_x pinv = matrix_x::Zero(r, frozen);  // B⁺ = V Σ⁺ Uᵀ
    for (index i = 0; i < sigma.size(); ++i) {
      if (sigma[i] <= tol) continue;
      ++rank_;
      pinv += svd.matrixV().col(i) * (1.0 / sigma[i]) * svd.matrixU().col(i).transpose();
    }
    correction_ = inv_w.asDiagonal() * pinv;
    chunk_correction_ = synthesis_ * correction_;
  }

  /// Builds the projection for a transform's decoded chunks of `length` rows.
  /// @throws invalid_input as synthesis_matrix and the constructor
  template <Transform T>
  [[nodiscard]] static prefix_projection of(const T& transform, index length, index frozen,
                                            const std::vector<double>& weights = {}) {
    return prefix_projection(synthesis_matrix(transform, transform.rows_for(length), length), frozen, weights);
  }

  [[nodiscard]] index length() const noexcept { return synthesis_.rows(); }
  [[nodiscard]] index coefficient_rows() const noexcept { return synthesis_.cols(); }
  [[nodiscard]] index frozen() const noexcept { return frozen_; }
  /// rank of the constraint: the number of independent conditions the prefix puts on the coefficients.
  [[nodiscard]] index rank() const noexcept { return rank_; }
  /// Whether every frozen action can be matched exactly (rank = d).
  [[nodiscard]] bool exact() const noexcept { return rank_ == frozen_; }
  [[nodiscard]] const matrix_d& synthesis() const noexcept { return synthesis_; }
  /// A: the first d rows of the synthesis matrix (frozen actions = A · coefficients).
  [[nodiscard]] matrix_d constraint() const { return synthesis_.topRows(frozen_); }
  /// r×d: Δc = correction() · (p − A c).
  [[nodiscard]] const matrix_d& correction() const noexcept { return correction_; }

  /// c' = c + W⁻¹B⁺(p − Ac) for r×D coefficients and the d×D frozen actions (in the coefficients' space).
  /// @throws invalid_input on wrong shapes or non-finite values
  [[nodiscard]] matrix_d project_coefficients(const Eigen::Ref<const matrix_d>& coeffs,
                                              const Eigen::Ref<const matrix_d>& prefix) const {
    check(coeffs, coefficient_rows(), prefix, "prefix_projection::project_coefficients", "coefficient rows");
    if (frozen_ == 0) return coeffs;
    return coeffs + correction_ * (prefix - synthesis_.topRows(frozen_) * coeffs);
  }

  /// The chunk of the projected coefficients, from the decoded chunk X = S c alone: X + S W⁻¹B⁺(p − X[0:d]).
  /// Because the correction depends only on the prefix residual and acts per column, it also holds for chunks in
  /// raw action units after a per-dimension affine normalizer (quantile, mean/std): x_raw = a + b·x commutes.
  /// @throws invalid_input on wrong shapes or non-finite values
  [[nodiscard]] matrix_d project_chunk(const Eigen::Ref<const matrix_d>& chunk,
                                       const Eigen::Ref<const matrix_d>& prefix) const {
    check(chunk, length(), prefix, "prefix_projection::project_chunk", "rows (the chunk length)");
    if (frozen_ == 0) return chunk;
    return chunk + chunk_correction_ * (prefix - chunk.topRows(frozen_));
  }

 private:
  void check(const Eigen::Ref<const matrix_d>& x, index rows, const Eigen::Ref<const matrix_d>& prefix,
             const char* where, const char* what) const {
    if (x.rows() != rows) detail::raise<invalid_input>(where, ": input has ", x.rows(), " rows, expected ", rows, " ", what);
    if (prefix.rows() != frozen_ || prefix.cols() != x.cols())
      detail::raise<invalid_input>(where, ": prefix is ", prefix.rows(), "x", prefix.cols(), ", expected ", frozen_, "x",
                                   x.cols(), " (frozen actions x dimensions)");
    if (!x.allFinite() || !prefix.allFinite())
      detail::raise<invalid_input>(where, ": input or prefix has non-finite values");
  }

  matrix_d synthesis_;
  index frozen_ = 0;
  index rank_ = 0;
  matrix_d correction_;        // r×d
  matrix_d chunk_correction_;  // n×d = S · correction_
};
}  // namespace policy
using prefix_projection = policy::prefix_projection<>;

}  // namespace acttok
