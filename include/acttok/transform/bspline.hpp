// SPDX-License-Identifier: Apache-2.0
// acttok: clamped uniform B-spline transform (chunk ↔ control points per dimension, rendered at any length).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/transform/concepts.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace detail {

/// Fit and evaluation matrices of one spline, per chunk length, shared by copies (the parameters never change).
struct bspline_cache {
  std::mutex mutex;
  std::map<index, std::shared_ptr<const matrix_d>> fit;   // H → n×H solution operator
  std::map<index, std::shared_ptr<const matrix_d>> eval;  // m → m×n basis matrix
  static constexpr std::size_t max_entries = 256;         // beyond this, matrices are built per call, not kept
};

}  // namespace detail

namespace policy {
/// Clamped uniform B-spline of degree p with n control points, fitted per action dimension along time.
///
/// Knots: p + 1 zeros, the n − p − 1 interior knots j/(n − p), p + 1 ones, so the curve starts at the first
/// control point and ends at the last. Sample i of an H-row chunk sits at t_i = i/(H − 1); the basis is evaluated
/// with the Cox–de Boor recurrence (at t = 1 the last basis function is 1).
///
/// forward(H×D) → n×D control points W minimising ‖B W − X‖² + λ‖W‖², solved through the SVD of the H×n basis
/// matrix B (W = V diag(σ/(σ² + λ)) Uᵀ X), so it is stable even when under-determined (H < n). With the default
/// λ = 0 this is the minimum-norm least-squares solution (the λ → 0⁺ limit of ridge regression): exact on every
/// polynomial of degree ≤ p when H ≥ n (B then has full column rank under uniform sampling), to rounding.
/// Why not a small positive default such as 1e-6: ridge shrinks W by λ(BᵀB)⁻¹W, measured 0.65 at λ = 1e-6 and still
/// 1.3e-6 at λ = 1e-12 for p = 5, n = 20, H = 20 — polynomial exactness would be lost. Set `lambda` > 0 for BEAST /
/// mp_pytorch-style ridge regularisation. H = 1 is a constant: every control point equals the one sample.
///
/// inverse(W, m) evaluates the spline at m points t_j = j/(m − 1) (m = 1: t = 0), any m ≥ 1 — the same curve at
/// another sampling rate. rows_for(H) = n for every H; natural_length is 0 (the chunker fixes the length).
/// BEAST composes this with `uniform_bins` (plain convention, range fitted on the control points) and the
/// `direct` codec, giving a fixed n·D tokens per chunk, ordered basis-major as in the paper.
/// @see BEAST (Zhou et al. 2025), OmniSAT
template <class Tag = void>
class bspline {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using matrix_f = lazy_t<Tag, acttok::matrix_f>;
  using json = lazy_t<Tag, acttok::json>;
  using vector_x = lazy_t<Tag, Eigen::VectorXd>;
  using row_vector_x = lazy_t<Tag, Eigen::RowVectorXd>;
  using matrix_x = lazy_t<Tag, Eigen::MatrixXd>;

 public:
  static constexpr std::string_view kind = "bspline";

  /// Construction parameters.
  struct options {
    index degree = 4;           ///< p (BEAST's default); 0 gives piecewise-constant splines
    index control_points = 10;  ///< n ≥ p + 1
    double lambda = 0.0;        ///< ridge weight λ ≥ 0 (0: minimum-norm least squares; see the class comment)
    /// The last this many action dimensions get a degree-0 (piecewise-constant) spline with the same n control
    /// points and λ, the others degree p: BEAST's gripper_zero_order for gripper_dof dimensions. 0: none.
    index zero_order_dims = 0;
  };

  /// Degree 4, 10 control points, λ = 0.
  bspline() : bspline(options{}) {}

  /// @throws invalid_input  if degree < 0, control_points < degree + 1 (or above 4096), or λ is negative or not finite
  explicit bspline(const options& opt) : opt_(opt), cache_(std::make_shared<detail::bspline_cache>()) {
    validate<invalid_input>(opt_, "bspline::bspline");
    build_knots();
    if (opt_.zero_order_dims > 0)
      zero_order_ = std::make_shared<const bspline>(
          options{.degree = 0, .control_points = opt_.control_points, .lambda = opt_.lambda});
  }

  /// Control points of an H×D chunk: n×D, in the input's precision (computed in double).
  /// @throws invalid_input  if the chunk has no row or column, or a non-finite value
  [[nodiscard]] matrix_f forward(const Eigen::Ref<const matrix_f>& x) const { return forward_impl<float>(x); }
  [[nodiscard]] matrix_d forward(const Eigen::Ref<const matrix_d>& x) const { return forward_impl<double>(x); }

  /// The spline with control points `ctrl` (n×D) sampled at m points: m×D.
  /// @throws invalid_input  if `ctrl` does not have n rows, m < 1, or a control point is not finite
  [[nodiscard]] matrix_f inverse(const Eigen::Ref<const matrix_f>& ctrl, index m) const {
    return inverse_impl<float>(ctrl, m);
  }
  [[nodiscard]] matrix_d inverse(const Eigen::Ref<const matrix_d>& ctrl, index m) const {
    return inverse_impl<double>(ctrl, m);
  }

  /// n, whatever the chunk length.
  [[nodiscard]] index rows_for(index /*n*/) const noexcept { return opt_.control_points; }
  /// 0: control points do not imply a chunk length.
  [[nodiscard]] index natural_length(index /*rows*/) const noexcept { return 0; }

  /// The m×n basis matrix at t_j = j/(m − 1) (row j holds the n basis functions at t_j; rows sum to 1).
  /// @throws invalid_input  if m < 1
  [[nodiscard]] matrix_d basis(index m) const {
    if (m < 1) detail::raise<invalid_input>("bspline::basis: length ", m, " must be at least 1");
    return *eval_matrix(m);
  }

  /// The knot vector (n + p + 1 values).
  [[nodiscard]] const std::vector<double>& knots() const noexcept { return knots_; }
  [[nodiscard]] const options& settings() const noexcept { return opt_; }

  /// {"kind", "degree", "control_points", "lambda"}, and "zero_order_dims" when it is not 0.
  [[nodiscard]] json to_json() const {
    json j{{"kind", kind}, {"degree", opt_.degree}, {"control_points", opt_.control_points}, {"lambda", opt_.lambda}};
    if (opt_.zero_order_dims > 0) j["zero_order_dims"] = opt_.zero_order_dims;
    return j;
  }

  /// @throws format_error  on a missing or mistyped field, another kind, or invalid parameters
  [[nodiscard]] static bspline from_json(const json& j) {
    constexpr std::string_view where = "bspline::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    options opt;
    opt.degree = detail::get_field<index>(j, where, "degree");
    opt.control_points = detail::get_field<index>(j, where, "control_points");
    opt.lambda = detail::get_field<double>(j, where, "lambda");
    if (j.contains("zero_order_dims")) opt.zero_order_dims = detail::get_field<index>(j, where, "zero_order_dims");
    validate<format_error>(opt, where);  // before constructing, so bad files raise format_error
    return bspline(opt);
  }

 private:
  template <class E>
  static void validate(const options& opt, std::string_view where) {
    if (opt.degree < 0 || opt.degree > 64) detail::raise<E>(where, ": degree ", opt.degree, " is outside [0, 64]");
    if (opt.control_points < opt.degree + 1 || opt.control_points > 4096)
      detail::raise<E>(where, ": control_points ", opt.control_points, " is outside [degree + 1 = ", opt.degree + 1,
                       ", 4096]");
    if (!(opt.lambda >= 0.0) || !std::isfinite(opt.lambda))
      detail::raise<E>(where, ": lambda ", opt.lambda, " must be finite and >= 0");
    if (opt.zero_order_dims < 0 || opt.zero_order_dims > 4096)
      detail::raise<E>(where, ": zero_order_dims ", opt.zero_order_dims, " is outside [0, 4096]");
  }

  /// The chunk's columns split into the degree-p ones and the last zero_order_dims ones.
  /// @throws invalid_input if there are fewer columns than zero_order_dims
  [[nodiscard]] index smooth_columns(index cols, std::string_view where) const {
    if (cols < opt_.zero_order_dims)
      detail::raise<invalid_input>(where, ": ", cols, " action dimensions, but the last ", opt_.zero_order_dims,
                                   " are to get zero-order splines");
    return cols - opt_.zero_order_dims;
  }

  void build_knots() {
    const index p = opt_.degree;
    const index n = opt_.control_points;
    knots_.assign(static_cast<std::size_t>(n + p + 1), 0.0);
    for (index j = 1; j < n - p; ++j)
      knots_[static_cast<std::size_t>(p + j)] = static_cast<double>(j) / static_cast<double>(n - p);
    for (index j = n; j < n + p + 1; ++j) knots_[static_cast<std::size_t>(j)] = 1.0;
  }

  /// Writes the n basis values at t into `row` (Cox–de Boor, only the p + 1 non-zero ones are computed).
  void basis_row(double t, Eigen::Ref<row_vector_x> row) const {
    const index p = opt_.degree;
    const index n = opt_.control_points;
    row.setZero();
    // Knot span s with knots[s] <= t < knots[s + 1]; t = 1 belongs to the last non-empty span.
    index s = n - 1;
    if (t < 1.0) {
      s = p;
      while (s + 1 < n && knots_[static_cast<std::size_t>(s + 1)] <= t) ++s;
    }
    std::vector<double> nb(static_cast<std::size_t>(p + 1), 0.0);
    std::vector<double> left(static_cast<std::size_t>(p + 1), 0.0);
    std::vector<double> right(static_cast<std::size_t>(p + 1), 0.0);
    nb[0] = 1.0;
    for (index j = 1; j <= p; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      left[uj] = t - knots_[static_cast<std::size_t>(s + 1 - j)];
      right[uj] = knots_[static_cast<std::size_t>(s + j)] - t;
      double saved = 0.0;
      for (index r = 0; r < j; ++r) {
        const auto ur = static_cast<std::size_t>(r);
        const double temp = nb[ur] / (right[ur + 1] + left[uj - ur]);
        nb[ur] = saved + right[ur + 1] * temp;
        saved = left[uj - ur] * temp;
      }
      nb[uj] = saved;
    }
    for (index j = 0; j <= p; ++j) row[s - p + j] = nb[static_cast<std::size_t>(j)];
  }

  [[nodiscard]] matrix_d build_eval(index m) const {
    matrix_d b(m, opt_.control_points);
    for (index i = 0; i < m; ++i) {
      const double t = m == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(m - 1);
      row_vector_x row(opt_.control_points);
      basis_row(i == m - 1 && m > 1 ? 1.0 : t, row);  // the last sample is exactly t = 1
      b.row(i) = row;
    }
    return b;
  }

  [[nodiscard]] matrix_d build_fit(index h) const {
    const index n = opt_.control_points;
    if (h == 1) return matrix_d::Ones(n, 1);  // constant: every control point is the one sample
    const matrix_d b = build_eval(h);
    const Eigen::JacobiSVD<matrix_x> svd(b, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const vector_x& sigma = svd.singularValues();
    // Singular values below this are numerically zero (rank-deficient B): their components are dropped, which is
    // what the λ → 0⁺ limit of ridge does.
    const double cutoff = sigma.size() > 0 ? sigma[0] * static_cast<double>(std::max(h, n)) * 1e-15 : 0.0;
    vector_x gain(sigma.size());
    for (index i = 0; i < sigma.size(); ++i) {
      const double s = sigma[i];
      gain[i] = s <= cutoff ? 0.0 : s / (s * s + opt_.lambda);
    }
    return svd.matrixV() * gain.asDiagonal() * svd.matrixU().transpose();
  }

  template <class Build>
  [[nodiscard]] std::shared_ptr<const matrix_d> cached(std::map<index, std::shared_ptr<const matrix_d>>& map,
                                                       index key, Build build) const {
    {
      const std::lock_guard<std::mutex> lock(cache_->mutex);
      const auto it = map.find(key);
      if (it != map.end()) return it->second;
    }
    auto value = std::make_shared<const matrix_d>(build(key));  // built outside the lock
    const std::lock_guard<std::mutex> lock(cache_->mutex);
    if (map.size() < detail::bspline_cache::max_entries) map.emplace(key, value);
    return value;
  }

  [[nodiscard]] std::shared_ptr<const matrix_d> fit_matrix(index h) const {
    return cached(cache_->fit, h, [this](index k) { return build_fit(k); });
  }
  [[nodiscard]] std::shared_ptr<const matrix_d> eval_matrix(index m) const {
    return cached(cache_->eval, m, [this](index k) { return build_eval(k); });
  }

  template <Real S>
  [[nodiscard]] matrix<S> forward_impl(const Eigen::Ref<const matrix<S>>& x) const {
    constexpr std::string_view where = "bspline::forward";
    if (x.rows() < 1 || x.cols() < 1)
      detail::raise<invalid_input>(where, ": chunk is ", x.rows(), "x", x.cols(), "; need at least one row and column");
    if (const auto at = detail::first_non_finite(x))
      detail::raise<invalid_input>(where, ": value ", x(at->first, at->second), " at row ", at->first, ", column ",
                                   at->second, " is not finite");
    const auto f = fit_matrix(x.rows());
    const index smooth = smooth_columns(x.cols(), where);
    matrix_d w(opt_.control_points, x.cols());
    w.leftCols(smooth) = *f * x.leftCols(smooth).template cast<double>();
    if (zero_order_)
      w.rightCols(opt_.zero_order_dims) = *zero_order_->fit_matrix(x.rows()) *
                                          x.rightCols(opt_.zero_order_dims).template cast<double>();
    return w.template cast<S>();
  }

  template <Real S>
  [[nodiscard]] matrix<S> inverse_impl(const Eigen::Ref<const matrix<S>>& ctrl, index m) const {
    constexpr std::string_view where = "bspline::inverse";
    if (ctrl.rows() != opt_.control_points)
      detail::raise<invalid_input>(where, ": got ", ctrl.rows(), " rows of control points, expected ",
                                   opt_.control_points);
    if (m < 1) detail::raise<invalid_input>(where, ": output length ", m, " must be at least 1");
    if (const auto at = detail::first_non_finite(ctrl))
      detail::raise<invalid_input>(where, ": control point ", ctrl(at->first, at->second), " at row ", at->first,
                                   ", column ", at->second, " is not finite");
    const auto e = eval_matrix(m);
    const index smooth = smooth_columns(ctrl.cols(), where);
    matrix_d out(m, ctrl.cols());
    out.leftCols(smooth) = *e * ctrl.leftCols(smooth).template cast<double>();
    if (zero_order_)
      out.rightCols(opt_.zero_order_dims) = *zero_order_->eval_matrix(m) *
                                            ctrl.rightCols(opt_.zero_order_dims).template cast<double>();
    return out.template cast<S>();
  }

  options opt_;
  std::vector<double> knots_;
  std::shared_ptr<detail::bspline_cache> cache_;
  std::shared_ptr<const bspline> zero_order_;  // the degree-0 spline of the last zero_order_dims dimensions
};
}  // namespace policy
using bspline = policy::bspline<>;

static_assert(Transform<bspline>);

}  // namespace acttok
