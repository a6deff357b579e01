// SPDX-License-Identifier: Apache-2.0
// acttok: per-dimension quantile normalizer (q01/q99 → [-1, 1]), as openpi does before FAST.
#pragma once

#include "acttok/normalize/concepts.hpp"
#include "acttok/normalize/detail/affine.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace acttok {

namespace policy {
/// Maps each dimension's [q_lo, q_hi] quantiles (default 1% and 99%, numpy's linear interpolation over all steps
/// of the dataset) to [-1, 1]: x' = 2 (x − q_lo) / (q_hi − q_lo) − 1. Values beyond the quantiles go beyond ±1
/// unless `clip` is set (openpi does not clip; lerobot's QUANTILES mode and OpenVLA do; clipping is not invertible).
/// A constant dimension (q_hi == q_lo) is shifted only: x' = x − q_lo, so it maps to 0 and stays invertible.
/// @see openpi transforms.py (Normalize with quantiles)
template <class = void>
class quantile_normalizer {
 public:
  static constexpr std::string_view kind = "quantile";

  struct options {
    double lower = 0.01;  ///< lower quantile in [0, 1)
    double upper = 0.99;  ///< upper quantile in (lower, 1]
    bool clip = false;    ///< clip normalized values to [-1, 1]
  };

  quantile_normalizer() = default;
  /// @throws invalid_input unless 0 <= lower < upper <= 1
  explicit quantile_normalizer(options opt) : opt_(opt) {
    if (!(opt.lower >= 0 && opt.lower < opt.upper && opt.upper <= 1))
      detail::raise<invalid_input>("quantile_normalizer: quantiles [", opt.lower, ", ", opt.upper,
                                   "] are invalid, expected 0 <= lower < upper <= 1");
  }

  /// Fits the per-dimension quantiles on every step of every episode.
  /// @throws invalid_input on an empty dataset, empty episodes, mismatched D or non-finite values
  void fit(const dataset<double>& data) {
    const index d = detail::check_dataset(data, "quantile_normalizer::fit");
    std::size_t total = 0;
    for (const auto& ep : data) total += static_cast<std::size_t>(ep.rows());
    lo_.assign(static_cast<std::size_t>(d), 0.0);
    hi_.assign(static_cast<std::size_t>(d), 0.0);
    std::vector<double> column(total);
    for (index c = 0; c < d; ++c) {
      std::size_t k = 0;
      for (const auto& ep : data)
        for (index r = 0; r < ep.rows(); ++r) column[k++] = ep(r, c);
      lo_[static_cast<std::size_t>(c)] = quantile(column, opt_.lower);
      hi_[static_cast<std::size_t>(c)] = quantile(column, opt_.upper);
    }
    derive();
  }

  /// Sets the fitted quantiles directly: the finish of a split fit (acttok/fit/split.hpp), which selects the same
  /// order statistics fit would. @throws invalid_input on sizes that differ, no dimension, or upper below lower
  void assign_quantiles(std::vector<double> lower, std::vector<double> upper) {
    if (lower.empty() || lower.size() != upper.size())
      detail::raise<invalid_input>("quantile_normalizer::assign_quantiles: ", lower.size(), " lower and ", upper.size(),
                                   " upper quantiles, expected the same number >= 1");
    for (std::size_t c = 0; c < lower.size(); ++c)
      if (!(upper[c] >= lower[c]))
        detail::raise<invalid_input>("quantile_normalizer::assign_quantiles: dimension ", c, " has upper ", upper[c],
                                     " below lower ", lower[c]);
    lo_ = std::move(lower);
    hi_ = std::move(upper);
    derive();
  }

  /// numpy.quantile(method="linear") from the two order statistics it reads: with h = (n−1)q and i = floor h,
  /// a = v[i] and b = v[i + 1] (a when i + 1 = n). The one formula fit and the split fit share.
  [[nodiscard]] static double interpolate(std::size_t n, double q, double a, double b) {
    const double h = static_cast<double>(n - 1) * q;
    return a + (h - std::floor(h)) * (b - a);
  }
  /// The 0-based rank i = floor((n−1)q) of the lower order statistic interpolate reads.
  [[nodiscard]] static std::size_t lower_rank(std::size_t n, double q) {
    return static_cast<std::size_t>(std::floor(static_cast<double>(n - 1) * q));
  }

  [[nodiscard]] matrix_f normalize(const Eigen::Ref<const matrix_f>& x) const { return normalize_impl<float>(x); }
  [[nodiscard]] matrix_d normalize(const Eigen::Ref<const matrix_d>& x) const { return normalize_impl<double>(x); }

  /// Normalized → raw. Clipped values come back as the quantiles.
  [[nodiscard]] matrix_d denormalize(const Eigen::Ref<const matrix_d>& y) const {
    detail::check_dims(y, dims(), "quantile_normalizer::denormalize");
    return detail::affine_inverse(y, shift_, scale_);
  }

  [[nodiscard]] index dims() const noexcept { return static_cast<index>(lo_.size()); }
  [[nodiscard]] const std::vector<double>& lower() const noexcept { return lo_; }
  [[nodiscard]] const std::vector<double>& upper() const noexcept { return hi_; }
  [[nodiscard]] const options& config() const noexcept { return opt_; }

  [[nodiscard]] json to_json() const {
    return {{"kind", kind}, {"lower_quantile", opt_.lower}, {"upper_quantile", opt_.upper},
            {"clip", opt_.clip}, {"lower", lo_}, {"upper", hi_}};
  }
  [[nodiscard]] static quantile_normalizer from_json(const json& j) {
    constexpr const char* where = "quantile_normalizer::from_json";
    options opt{detail::get_field<double>(j, where, "lower_quantile"),
                detail::get_field<double>(j, where, "upper_quantile"), detail::get_field<bool>(j, where, "clip")};
    if (!(opt.lower >= 0 && opt.lower < opt.upper && opt.upper <= 1))
      detail::raise<format_error>(where, ": quantiles [", opt.lower, ", ", opt.upper, "] are invalid");
    quantile_normalizer n(opt);
    n.lo_ = detail::get_vector(j, where, "lower", -1);
    n.hi_ = detail::get_vector(j, where, "upper", static_cast<index>(n.lo_.size()));
    for (std::size_t c = 0; c < n.lo_.size(); ++c)
      if (n.hi_[c] < n.lo_[c])
        detail::raise<format_error>(where, ": dimension ", c, " has upper ", n.hi_[c], " below lower ", n.lo_[c]);
    n.derive();
    return n;
  }

 private:
  // numpy.quantile(method="linear"): h = (n−1)q, v[floor h] + (h − floor h)(v[floor h + 1] − v[floor h]).
  static double quantile(std::vector<double>& v, double q) {
    const std::size_t i = lower_rank(v.size(), q);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
    const double a = v[i];
    if (i + 1 >= v.size()) return a;
    const double b = *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(i) + 1, v.end());
    return interpolate(v.size(), q, a, b);
  }

  // x' = (x − q_lo)·2/(q_hi − q_lo) − 1 = (x − mid)/half; constant dimensions: (x − q_lo)/1.
  void derive() {
    const std::size_t d = lo_.size();
    shift_.resize(d);
    scale_.resize(d);
    inv_scale_.resize(d);
    for (std::size_t c = 0; c < d; ++c) {
      const double half = (hi_[c] - lo_[c]) / 2;
      const bool constant = !(half > 0);
      shift_[c] = constant ? lo_[c] : lo_[c] + half;
      scale_[c] = constant ? 1.0 : half;
      inv_scale_[c] = 1.0 / scale_[c];
    }
  }

  template <Real S>
  [[nodiscard]] matrix<S> normalize_impl(const Eigen::Ref<const matrix<S>>& x) const {
    detail::check_dims(x, dims(), "quantile_normalizer::normalize");
    matrix<S> y = detail::affine_forward<S>(x, shift_, scale_, inv_scale_);
    if (opt_.clip) y = y.cwiseMax(S(-1)).cwiseMin(S(1));
    return y;
  }

  options opt_{};
  std::vector<double> lo_, hi_;                  // fitted quantiles per dimension
  std::vector<double> shift_, scale_, inv_scale_;  // derived affine map
};
}  // namespace policy
using quantile_normalizer = policy::quantile_normalizer<>;

static_assert(Normalizer<quantile_normalizer>);

}  // namespace acttok
