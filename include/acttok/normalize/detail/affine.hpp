// SPDX-License-Identifier: Apache-2.0
// acttok: shared pieces of the per-dimension affine normalizers (fit checks, JSON vectors, apply).
#pragma once

#include "acttok/core/dataset_check.hpp"  // check_dataset, with the normalizers
#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <cmath>
#include <string_view>
#include <vector>

namespace acttok::detail {

/// Reads a JSON array of doubles of length `n` (or any length when n < 0).
template <class Tag = void>
inline std::vector<double> get_vector(const lazy_t<Tag, json>& j, std::string_view where, std::string_view field,
                                      index n) {
  auto v = get_field<std::vector<double>>(j, where, field);
  if (n >= 0 && static_cast<index>(v.size()) != n)
    raise<format_error>(where, ": field '", field, "' has ", v.size(), " entries, expected ", n);
  for (double x : v)
    if (!std::isfinite(x)) raise<format_error>(where, ": field '", field, "' holds ", x, ", expected finite values");
  return v;
}

/// Checks that x has the fitted number of columns.
template <class M>
void check_dims(const M& x, index dims, std::string_view where) {
  if (x.cols() != dims)
    raise<invalid_input>(where, ": input has ", x.cols(), " dimensions, expected ", dims, " (fitted)");
}

/// y = (x - shift) / scale per column, as (x - shift) * inv_scale in the input's precision. A scale so small that
/// its inverse overflows S (a subnormal range; or below ~3e-39 for float) is divided by in double instead, so tiny
/// but valid ranges normalize to finite values rather than inf or NaN.
template <Real S>
matrix<S> affine_forward(const Eigen::Ref<const matrix<S>>& x, const std::vector<double>& shift,
                         const std::vector<double>& scale, const std::vector<double>& inv_scale) {
  matrix<S> y(x.rows(), x.cols());
  for (index c = 0; c < x.cols(); ++c) {
    const auto u = static_cast<std::size_t>(c);
    const S k = static_cast<S>(inv_scale[u]);
    if (std::isfinite(k)) [[likely]]
      y.col(c) = (x.col(c).array() - static_cast<S>(shift[u])) * k;
    else
      y.col(c) = ((x.col(c).template cast<double>().array() - shift[u]) / scale[u]).template cast<S>();
  }
  return y;
}

/// x = y * scale + shift per column (double).
template <class Tag = void>
inline matrix_d affine_inverse(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& y, const std::vector<double>& shift,
                               const std::vector<double>& scale) {
  lazy_t<Tag, matrix_d> x(y.rows(), y.cols());
  for (index c = 0; c < y.cols(); ++c)
    x.col(c) = y.col(c).array() * scale[static_cast<std::size_t>(c)] + shift[static_cast<std::size_t>(c)];
  return x;
}

}  // namespace acttok::detail
