// SPDX-License-Identifier: Apache-2.0
// acttok: per-coefficient standardization (x − μ) / σ of fixed-shape coefficient matrices (continuous symbols).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <cmath>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok {

namespace policy {
/// Standardizes each coefficient separately: for row k (frequency or control point) and column d (dimension),
/// x' = (x − μ[k,d]) / σ[k,d], with μ and σ the mean and population standard deviation (ddof = 0) over the fitted
/// coefficient matrices. A coefficient with σ == 0 (constant in the data) gets σ = 1, so it is only centred — this
/// keeps the map invertible instead of dividing by zero. Gives flow-matching targets of unit scale per coefficient
/// (DCT coefficients of actions fall off with frequency by orders of magnitude).
/// Symbols are doubles (continuous); the shape R×D is fixed by `fit`.
/// @see the Fourier flow matching paper (targets in coefficient space)
template <class Tag = void>
class standardize {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using matrix_f = lazy_t<Tag, acttok::matrix_f>;
  using json = lazy_t<Tag, acttok::json>;

 public:
  using symbol_type = double;
  static constexpr std::string_view kind = "standardize";

  /// Unfitted; `fit` or `from_json` makes it usable.
  standardize() = default;

  /// A fitted standardizer from explicit statistics (both R×D).
  /// @throws invalid_input  if shapes differ, are empty, or a mean/σ is not finite or σ <= 0
  standardize(matrix_d mean, matrix_d stddev) : mean_(std::move(mean)), std_(std::move(stddev)) {
    check_stats("standardize::standardize", [](auto... parts) { detail::raise<invalid_input>(parts...); });
  }

  /// Fits μ and σ per (row, column) on matrices that all have one shape R×D.
  /// @throws invalid_input  if there is no matrix, the shapes differ or are empty, or a value is not finite
  void fit(std::span<const matrix_d> coefficients) {
    constexpr std::string_view where = "standardize::fit";
    if (coefficients.empty()) detail::raise<invalid_input>(where, ": no coefficient matrices to fit on");
    const index rows = coefficients[0].rows();
    const index cols = coefficients[0].cols();
    if (rows == 0 || cols == 0) detail::raise<invalid_input>(where, ": matrix 0 is empty (", rows, "x", cols, ")");
    matrix_d sum = matrix_d::Zero(rows, cols);
    for (std::size_t m = 0; m < coefficients.size(); ++m) {
      const matrix_d& c = coefficients[m];
      if (c.rows() != rows || c.cols() != cols)
        detail::raise<invalid_input>(where, ": matrix ", m, " is ", c.rows(), "x", c.cols(), " but matrix 0 is ",
                                     rows, "x", cols, "; standardize needs one fixed shape");
      if (const auto at = detail::first_non_finite(c))
        detail::raise<invalid_input>(where, ": value ", c(at->first, at->second), " at matrix ", m, ", row ",
                                     at->first, ", column ", at->second, " is not finite");
      sum += c;
    }
    const auto n = static_cast<double>(coefficients.size());
    matrix_d mean = sum / n;
    // Two passes (mean, then squared deviations) rather than E[x²] − E[x]², which cancels badly.
    matrix_d sq = matrix_d::Zero(rows, cols);
    for (const matrix_d& c : coefficients) sq += (c - mean).cwiseAbs2();
    matrix_d sd = (sq / n).cwiseSqrt();
    for (index i = 0; i < sd.size(); ++i)
      if (sd.data()[i] == 0.0) sd.data()[i] = 1.0;  // constant coefficient: centre only (documented)
    mean_ = std::move(mean);
    std_ = std::move(sd);
  }

  /// (x − μ) / σ, same shape.
  /// @throws invalid_input  if unfitted, `x` is not R×D, or a value is not finite
  [[nodiscard]] matrix_d quantize(const Eigen::Ref<const matrix_f>& x) const { return quantize_impl<float>(x); }
  [[nodiscard]] matrix_d quantize(const Eigen::Ref<const matrix_d>& x) const { return quantize_impl<double>(x); }

  /// x'·σ + μ, same shape.
  /// @throws decode_error  if unfitted, `s` is not R×D, or a symbol is not finite (symbols come from a decoded code)
  [[nodiscard]] matrix_d dequantize(const Eigen::Ref<const matrix_d>& s) const {
    constexpr std::string_view where = "standardize::dequantize";
    check_shape<decode_error>(where, s.rows(), s.cols(), "symbols");
    if (const auto at = detail::first_non_finite(s))
      detail::raise<decode_error>(where, ": symbol ", s(at->first, at->second), " at row ", at->first, ", column ",
                                  at->second, " is not finite");
    return (s.array() * std_.array() + mean_.array()).matrix();
  }

  /// Continuous: no integer alphabet.
  [[nodiscard]] std::optional<symbol_range> alphabet() const { return std::nullopt; }

  [[nodiscard]] bool fitted() const noexcept { return mean_.size() > 0; }
  [[nodiscard]] const matrix_d& mean() const noexcept { return mean_; }
  [[nodiscard]] const matrix_d& stddev() const noexcept { return std_; }

  /// {"kind", "rows", "cols", "mean": [...], "std": [...]} (row-major); doubles round-trip bit-exactly.
  [[nodiscard]] json to_json() const {
    return json{{"kind", kind},
                {"rows", mean_.rows()},
                {"cols", mean_.cols()},
                {"mean", std::vector<double>(mean_.data(), mean_.data() + mean_.size())},
                {"std", std::vector<double>(std_.data(), std_.data() + std_.size())}};
  }

  /// @throws format_error  on a missing or mistyped field, another kind, inconsistent sizes or bad statistics
  [[nodiscard]] static standardize from_json(const json& j) {
    constexpr std::string_view where = "standardize::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    const auto rows = detail::get_field<index>(j, where, "rows");
    const auto cols = detail::get_field<index>(j, where, "cols");
    const auto mean = detail::get_field<std::vector<double>>(j, where, "mean");
    const auto sd = detail::get_field<std::vector<double>>(j, where, "std");
    standardize out;
    if (rows == 0 && cols == 0 && mean.empty() && sd.empty()) return out;  // saved unfitted
    if (rows <= 0 || cols <= 0 || static_cast<index>(mean.size()) != rows * cols ||
        static_cast<index>(sd.size()) != rows * cols)
      detail::raise<format_error>(where, ": rows ", rows, " and cols ", cols, " do not match 'mean' (", mean.size(),
                                  " values) and 'std' (", sd.size(), " values)");
    out.mean_ = Eigen::Map<const matrix_d>(mean.data(), rows, cols);
    out.std_ = Eigen::Map<const matrix_d>(sd.data(), rows, cols);
    out.check_stats(where, [](auto... parts) { detail::raise<format_error>(parts...); });
    return out;
  }

 private:
  template <class Raise>
  void check_stats(std::string_view where, Raise raise) const {
    if (mean_.rows() != std_.rows() || mean_.cols() != std_.cols() || mean_.size() == 0)
      raise(where, ": mean is ", mean_.rows(), "x", mean_.cols(), " and std is ", std_.rows(), "x", std_.cols(),
            "; both must be the same non-empty shape");
    for (index i = 0; i < mean_.size(); ++i) {
      const double m = mean_.data()[i];
      const double s = std_.data()[i];
      if (!std::isfinite(m) || !std::isfinite(s) || !(s > 0.0))
        raise(where, ": at row ", i / mean_.cols(), ", column ", i % mean_.cols(), " mean ", m, " / std ", s,
              " must be finite with std > 0");
    }
  }

  template <class E>
  void check_shape(std::string_view where, index rows, index cols, std::string_view what) const {
    if (!fitted()) detail::raise<E>(where, ": not fitted (call fit or from_json first)");
    if (rows != mean_.rows() || cols != mean_.cols())
      detail::raise<E>(where, ": ", what, " are ", rows, "x", cols, " but the fitted shape is ", mean_.rows(), "x",
                       mean_.cols());
  }

  template <Real S>
  [[nodiscard]] matrix_d quantize_impl(const Eigen::Ref<const matrix<S>>& x) const {
    constexpr std::string_view where = "standardize::quantize";
    check_shape<invalid_input>(where, x.rows(), x.cols(), "coefficients");
    matrix_d out(x.rows(), x.cols());
    for (index r = 0; r < x.rows(); ++r)
      for (index c = 0; c < x.cols(); ++c) {
        const auto v = static_cast<double>(x(r, c));
        if (!std::isfinite(v))
          detail::raise<invalid_input>(where, ": value ", v, " at row ", r, ", column ", c, " is not finite");
        out(r, c) = (v - mean_(r, c)) / std_(r, c);
      }
    return out;
  }

  matrix_d mean_;
  matrix_d std_;
};
}  // namespace policy
using standardize = policy::standardize<>;

static_assert(Quantizer<standardize>);

}  // namespace acttok
