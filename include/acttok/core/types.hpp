// SPDX-License-Identifier: Apache-2.0
// acttok: shared vocabulary types (matrices, symbols, token ids).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace acttok {

/// Index type for rows, columns and counts (Eigen's, signed).
using index = Eigen::Index;

/// Real scalar types a pipeline runs in. FAST compatibility needs both: the reference keeps float32 chunks in
/// float32 through the DCT and the rounding.
template <class S>
concept Real = std::same_as<S, float> || std::same_as<S, double>;

/// Dense row-major matrix. One layout everywhere: rows are timesteps, columns are action dimensions, so a
/// chunk's memory is FAST's C-order flatten over [H, D] (index = k·D + d).
template <class S>
using matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using matrix_f = matrix<float>;
using matrix_d = matrix<double>;

/// Integer symbol produced by a discrete quantizer (a rounded DCT coefficient, a bin index).
using symbol = std::int32_t;
using matrix_i = matrix<symbol>;

/// Token id emitted by a discrete codec. Signed on purpose: model output is untrusted and may be negative.
using token_id = std::int32_t;

/// One episode: N×D actions, N timesteps.
template <Real S = double>
using episode = matrix<S>;

/// A dataset: episodes of possibly different lengths N_i and one common dimension D.
template <Real S = double>
using dataset = std::vector<episode<S>>;

namespace detail {
/// The (row, column) of the first non-finite entry of a matrix or view, if any: one vectorized allFinite() pass,
/// the position searched only on failure (every check of caller data and decoded values goes through it).
template <class M>
[[nodiscard]] std::optional<std::pair<index, index>> first_non_finite(const M& m) {
  if (m.allFinite()) [[likely]]
    return std::nullopt;
  for (index r = 0; r < m.rows(); ++r)
    for (index c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(r, c))) return std::pair{r, c};
  return std::nullopt;
}
}  // namespace detail

}  // namespace acttok
