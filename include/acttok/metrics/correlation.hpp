// SPDX-License-Identifier: Apache-2.0
// acttok: Pearson correlation and the least-squares line of two series (e.g. token length vs. complexity).
#pragma once

#include <cmath>
#include <cstddef>
#include <span>
#include <string_view>

#include "acttok/core/error.hpp"

namespace acttok {

namespace detail {

/// Centered sums of two series: n, means, Σ(x−x̄)², Σ(y−ȳ)², Σ(x−x̄)(y−ȳ). Two passes, so large offsets (e.g. token
/// lengths around 1000) do not cancel away the variance.
struct centered_sums {
  double n = 0.0, mean_x = 0.0, mean_y = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
};

template <class = void>
[[nodiscard]] inline centered_sums center(std::span<const double> x, std::span<const double> y,
                                          std::string_view where) {
  if (x.size() != y.size())
    raise<invalid_input>(where, ": x has ", x.size(), " values but y has ", y.size(), "; lengths must match");
  if (x.size() < 2) raise<invalid_input>(where, ": ", x.size(), " pairs given, needs at least 2");
  centered_sums s;
  s.n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) raise<invalid_input>(where, ": x[", i, "] is ", x[i], "; values must be finite");
    if (!std::isfinite(y[i])) raise<invalid_input>(where, ": y[", i, "] is ", y[i], "; values must be finite");
    s.mean_x += x[i];
    s.mean_y += y[i];
  }
  s.mean_x /= s.n;
  s.mean_y /= s.n;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double dx = x[i] - s.mean_x;
    const double dy = y[i] - s.mean_y;
    s.sxx += dx * dx;
    s.syy += dy * dy;
    s.sxy += dx * dy;
  }
  return s;
}

}  // namespace detail

/// Pearson's correlation coefficient r = Σ(x−x̄)(y−ȳ) / sqrt(Σ(x−x̄)² Σ(y−ȳ)²), in [−1, 1].
/// @param x, y  equal-length series of n ≥ 2 finite values
/// @throws invalid_input  on a length mismatch (naming both lengths), n < 2, NaN/Inf, or a series with zero
///                        variance (r is undefined; naming which)
template <class = void>
[[nodiscard]] inline double pearson_correlation(std::span<const double> x, std::span<const double> y) {
  constexpr std::string_view where = "acttok::pearson_correlation";
  const auto s = detail::center(x, y, where);
  if (s.sxx == 0.0)
    detail::raise<invalid_input>(where, ": x has zero variance (all ", x.size(), " values equal ", x[0],
                                 "); the correlation is undefined");
  if (s.syy == 0.0)
    detail::raise<invalid_input>(where, ": y has zero variance (all ", y.size(), " values equal ", y[0],
                                 "); the correlation is undefined");
  const double r = s.sxy / std::sqrt(s.sxx * s.syy);
  // Rounding can push |r| a hair past 1 for perfectly collinear data; the true value is within [−1, 1].
  return r > 1.0 ? 1.0 : (r < -1.0 ? -1.0 : r);
}

/// A fitted line y ≈ slope·x + intercept.
struct line_fit {
  double slope = 0.0;
  double intercept = 0.0;
};

/// Ordinary least-squares line through (x_i, y_i): slope = Σ(x−x̄)(y−ȳ) / Σ(x−x̄)², intercept = ȳ − slope·x̄.
/// @throws invalid_input  on a length mismatch, n < 2, NaN/Inf, or x with zero variance (the slope is undefined)
template <class = void>
[[nodiscard]] inline line_fit least_squares_line(std::span<const double> x, std::span<const double> y) {
  constexpr std::string_view where = "acttok::least_squares_line";
  const auto s = detail::center(x, y, where);
  if (s.sxx == 0.0)
    detail::raise<invalid_input>(where, ": x has zero variance (all ", x.size(), " values equal ", x[0],
                                 "); the slope is undefined");
  const double slope = s.sxy / s.sxx;
  return {slope, s.mean_y - slope * s.mean_x};
}

}  // namespace acttok
