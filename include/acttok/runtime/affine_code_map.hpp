// SPDX-License-Identifier: Apache-2.0
// acttok: the affine map from a continuous code (Fourier coefficients) to actions, its prefix block and pseudo-inverse.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/tokenizer.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <vector>

namespace acttok {

namespace policy {
/// What RTC-style guidance of a flow model in coefficient space needs: for a tokenizer whose decode is affine in
/// its continuous code z (fourier_flow: standardized truncated DCT coefficients → dequantize → synthesis →
/// per-dimension affine denormalization), the map
///   actions(z) = M z + b      (actions flattened row-major over [n, D], z as the code vector)
/// at one render length n, its frozen-prefix block M_p (the first d·D rows), the pseudo-inverse M_p⁺, and the
/// least-change projection z' = z + M_p⁺ (p − M_p z − b_p) onto "the first d actions equal p" (exact when
/// rank(M_p) = d·D, i.e. d ≤ K; least squares beyond). Guidance in the style of Black et al. 2025 (RTC) uses the
/// residual and its adjoint, M_pᵀ W (p − actions_p(z)), in place of a vector-Jacobian product through a network.
/// The map is read off decode itself (the zero code, then each unit code), so it is what decode renders; building
/// it checks that decode is affine on a further probe and refuses a tokenizer whose decode is not.
template <class Tag = void>
class affine_code_map {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using vector_x = lazy_t<Tag, Eigen::VectorXd>;
  using matrix_x = lazy_t<Tag, Eigen::MatrixXd>;

 public:
  /// @param tok     a fitted tokenizer with a continuous code (code values are doubles)
  /// @param length  render length n; @param frozen  d, 0 <= d <= n
  /// @throws invalid_input if the tokenizer is not fitted or its code is not continuous, d is outside [0, n], or
  ///         decode is not affine in the code (max deviation named)
  template <class Tok>
  [[nodiscard]] static affine_code_map of(const Tok& tok, index length, index frozen) {
    static_assert(std::same_as<typename Tok::code_value, double>,
                  "affine_code_map needs a continuous code (fourier_flow); token codes are not affine in their ids");
    constexpr const char* where = "affine_code_map::of";
    if (!tok.fitted()) detail::raise<invalid_input>(where, ": the tokenizer is not fitted");
    if (length < 1) detail::raise<invalid_input>(where, ": length is ", length, ", expected at least 1");
    if (frozen < 0 || frozen > length)
      detail::raise<invalid_input>(where, ": frozen prefix of ", frozen, " actions, expected [0, ", length, "]");
    const index d = tok.dims();
    const index horizon = tok.chunker().max_length();
    const index size = tok.transform().rows_for(horizon) * d;
    decode_options opt;
    opt.horizon = horizon;
    opt.render_length = length;
    const auto render = [&](const std::vector<double>& z) {
      const matrix_d x = tok.decode(std::span<const double>(z), opt);
      return vector_x(Eigen::Map<const vector_x>(x.data(), x.size()));
    };
    affine_code_map m;
    m.length_ = length;
    m.dims_ = d;
    m.frozen_ = frozen;
    std::vector<double> z(static_cast<std::size_t>(size), 0.0);
    m.offset_ = render(z);
    m.linear_ = matrix_d(length * d, size);
    for (index j = 0; j < size; ++j) {
      z[static_cast<std::size_t>(j)] = 1.0;
      m.linear_.col(j) = render(z) - m.offset_;
      z[static_cast<std::size_t>(j)] = 0.0;
    }
    // A probe with every entry set: decode must agree with the map to rounding.
    for (index j = 0; j < size; ++j) z[static_cast<std::size_t>(j)] = std::sin(1.0 + static_cast<double>(j));
    const vector_x zv = Eigen::Map<const vector_x>(z.data(), size);
    const vector_x probe = render(z);
    const double dev = (probe - m.apply(zv)).cwiseAbs().maxCoeff();
    const double scale = 1.0 + probe.cwiseAbs().maxCoeff();
    if (!(dev <= 1e-9 * scale))
      detail::raise<invalid_input>(where, ": decode is not affine in the code (a probe deviates by ", dev,
                                   " from the map; a clipping normalizer or a non-linear quantizer does this)");
    m.build_prefix();
    return m;
  }

  [[nodiscard]] index length() const noexcept { return length_; }
  [[nodiscard]] index dims() const noexcept { return dims_; }
  [[nodiscard]] index frozen() const noexcept { return frozen_; }
  [[nodiscard]] index code_size() const noexcept { return linear_.cols(); }
  /// rank of M_p; the prefix is matched exactly when it equals d·D.
  [[nodiscard]] index rank() const noexcept { return rank_; }
  [[nodiscard]] bool exact() const noexcept { return rank_ == frozen_ * dims_; }

  /// M: (n·D)×|z|.  b: n·D.
  [[nodiscard]] const matrix_d& linear() const noexcept { return linear_; }
  [[nodiscard]] const vector_x& offset() const noexcept { return offset_; }
  /// M_p = the first d·D rows of M (the frozen actions' block).
  [[nodiscard]] matrix_d prefix_operator() const { return linear_.topRows(frozen_ * dims_); }
  /// M_p⁺: |z|×(d·D).
  [[nodiscard]] const matrix_d& prefix_pseudo_inverse() const noexcept { return pinv_; }

  /// M z + b: the flattened actions of a code. @throws invalid_input on a code of the wrong size
  [[nodiscard]] vector_x apply(const Eigen::Ref<const vector_x>& z) const {
    check_code(z, "affine_code_map::apply");
    return linear_ * z + offset_;
  }

  /// p − (M_p z + b_p): how far a code's first d actions are from the frozen ones (flattened row-major, d·D).
  /// @throws invalid_input on wrong sizes
  [[nodiscard]] vector_x prefix_residual(const Eigen::Ref<const vector_x>& z,
                                                const Eigen::Ref<const matrix_d>& prefix) const {
    check_code(z, "affine_code_map::prefix_residual");
    const vector_x p = flat_prefix(prefix, "affine_code_map::prefix_residual");
    const index m = frozen_ * dims_;
    return p - linear_.topRows(m) * z - offset_.head(m);
  }

  /// M_pᵀ r: the direction in code space that reduces a (weighted) prefix residual r, for guidance.
  [[nodiscard]] vector_x adjoint(const Eigen::Ref<const vector_x>& r) const {
    if (r.size() != frozen_ * dims_)
      detail::raise<invalid_input>("affine_code_map::adjoint: residual has ", r.size(), " entries, expected ",
                                   frozen_ * dims_, " (d·D)");
    return linear_.topRows(frozen_ * dims_).transpose() * r;
  }

  /// z + M_p⁺ (p − M_p z − b_p): the code nearest to z whose first d actions are the frozen ones.
  [[nodiscard]] vector_x project(const Eigen::Ref<const vector_x>& z,
                                        const Eigen::Ref<const matrix_d>& prefix) const {
    return z + pinv_ * prefix_residual(z, prefix);
  }

 private:
  void check_code(const Eigen::Ref<const vector_x>& z, const char* where) const {
    if (z.size() != code_size())
      detail::raise<invalid_input>(where, ": code has ", z.size(), " values, expected ", code_size());
  }
  [[nodiscard]] vector_x flat_prefix(const Eigen::Ref<const matrix_d>& prefix, const char* where) const {
    if (prefix.rows() != frozen_ || prefix.cols() != dims_)
      detail::raise<invalid_input>(where, ": prefix is ", prefix.rows(), "x", prefix.cols(), ", expected ", frozen_,
                                   "x", dims_);
    const matrix_d p = prefix;  // row-major: flattening matches the actions' order
    return Eigen::Map<const vector_x>(p.data(), p.size());
  }

  void build_prefix() {
    const index m = frozen_ * dims_;
    pinv_ = matrix_d::Zero(code_size(), m);
    if (m == 0) return;
    const matrix_x a = linear_.topRows(m);
    const Eigen::JacobiSVD<matrix_x> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const vector_x& s = svd.singularValues();
    const double tol =
        static_cast<double>(std::max(m, code_size())) * std::numeric_limits<double>::epsilon() * (s.size() ? s[0] : 0);
    for (index i = 0; i < s.size(); ++i) {
      if (s[i] <= tol) continue;
      ++rank_;
      pinv_ += svd.matrixV().col(i) * (1.0 / s[i]) * svd.matrixU().col(i).transpose();
    }
  }

  index length_ = 0, dims_ = 0, frozen_ = 0, rank_ = 0;
  matrix_d linear_;
  vector_x offset_;
  matrix_d pinv_;
};
}  // namespace policy
using affine_code_map = policy::affine_code_map<>;

}  // namespace acttok
