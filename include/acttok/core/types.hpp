// SPDX-License-Identifier: Apache-2.0
// acttok: shared vocabulary types (matrices, symbols, token ids).
#pragma once

#include <Eigen/Core>

#include <bit>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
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

namespace detail {
template <class Tag, class T>
struct lazy_type {
  using type = T;
};
}  // namespace detail

/// T, named so that it depends on Tag. A class template that names its concrete types through lazy_t of its own
/// parameter (`using matrix_d = lazy_t<Tag, acttok::matrix_d>;` at its top) has its member bodies checked only when
/// it is instantiated: a translation unit that includes it and does not use it pays for parsing, not for the Eigen
/// and JSON templates the bodies would otherwise instantiate.
template <class Tag, class T>
using lazy_t = typename detail::lazy_type<Tag, T>::type;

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
/// Whether every entry of a matrix or view is finite. Float and double views with contiguous inner storage are
/// scanned by a loop on the exponent bits that the compiler vectorizes (Eigen's allFinite() reduces with an early
/// exit, one entry at a time; floating-point compares under -ftrapping-math do not vectorize).
template <class M>
[[nodiscard]] bool all_finite(const M& m) {
  using scalar = std::remove_cv_t<typename M::Scalar>;
  if constexpr (Real<scalar> && requires { m.data(); m.outerStride(); } && M::InnerStrideAtCompileTime == 1) {
    using bits = std::conditional_t<sizeof(scalar) == 8, std::uint64_t, std::uint32_t>;
    constexpr int mantissa = std::numeric_limits<scalar>::digits - 1;  // stored mantissa bits: 52, 23
    constexpr bits exponent = (bits{1} << (8 * sizeof(scalar) - 1 - mantissa)) - 1;  // all ones: ±inf or NaN
    bits seen = 0;
    for (index o = 0; o < m.outerSize(); ++o) {
      const scalar* run = m.data() + o * m.outerStride();
      // An exponent of all ones carries into the bit above it when 1 is added; any such carry survives the ors.
      for (index i = 0; i < m.innerSize(); ++i) seen |= ((std::bit_cast<bits>(run[i]) >> mantissa) & exponent) + 1;
      if ((seen & (exponent + 1)) != 0) return false;
    }
    return true;
  } else {
    return m.allFinite();
  }
}

/// The (row, column) of the first non-finite entry of a matrix or view, if any: one all_finite pass, the position
/// searched only on failure. The tokenizer's, chunker's, normalizers', identity and standardize quantizers',
/// logits' and B-spline's checks use it; checks fused into a pass over the values (uniform_bins), and those of the
/// VQ codec, the metrics and the file readers, still loop over the entries themselves.
template <class M>
[[nodiscard]] std::optional<std::pair<index, index>> first_non_finite(const M& m) {
  if (all_finite(m)) [[likely]]
    return std::nullopt;
  for (index r = 0; r < m.rows(); ++r)
    for (index c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(r, c))) return std::pair{r, c};
  return std::nullopt;
}
}  // namespace detail

}  // namespace acttok
