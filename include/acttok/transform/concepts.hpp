// SPDX-License-Identifier: Apache-2.0
// acttok: the Transform role (time domain ↔ coefficient domain, along the time axis of a chunk).
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <concepts>

namespace acttok {

/// A Transform maps an H×D chunk to R×D coefficients and renders R×D coefficients back at any length n.
template <class T>
concept Transform = std::copy_constructible<T> && Serializable<T> &&
  requires(const T t, const matrix_f& xf, const matrix_d& xd, index n) {
    { t.forward(xf) } -> std::same_as<matrix_f>;     // in the input's precision (FAST keeps float32 in float32)
    { t.forward(xd) } -> std::same_as<matrix_d>;
    { t.inverse(xf, n) } -> std::same_as<matrix_f>;  // any output length n, amplitude-consistent
    { t.inverse(xd, n) } -> std::same_as<matrix_d>;
    { t.rows_for(n) } -> std::convertible_to<index>;       // R for an n-row chunk: how long a code is
    { t.natural_length(n) } -> std::convertible_to<index>; // chunk length implied by R rows, or 0 if R does not say
  };

}  // namespace acttok
