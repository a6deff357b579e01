// SPDX-License-Identifier: Apache-2.0
// acttok: the Normalizer role (raw actions ↔ the normalized space tokenizers work in).
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <concepts>

namespace acttok {

/// A Normalizer is fitted per dimension on a dataset and is invertible.
template <class N>
concept Normalizer = std::copy_constructible<N> && Serializable<N> &&
  requires(N n, const N cn, const dataset<double>& data, const matrix_f& xf, const matrix_d& xd) {
    n.fit(data);                                        // throws invalid_input on empty or non-finite data
    { cn.normalize(xf) } -> std::same_as<matrix_f>;     // raw → normalized, in the input's precision
    { cn.normalize(xd) } -> std::same_as<matrix_d>;
    { cn.denormalize(xd) } -> std::same_as<matrix_d>;   // normalized → raw
    { cn.dims() } -> std::convertible_to<index>;        // D it was fitted on (0 when it accepts any D)
  };

}  // namespace acttok
