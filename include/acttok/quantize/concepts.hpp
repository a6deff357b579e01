// SPDX-License-Identifier: Apache-2.0
// acttok: the Quantizer role (coefficients ↔ symbols).
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <concepts>
#include <optional>
#include <span>
#include <utility>

namespace acttok {

/// Inclusive range [lo, hi] of the integer symbols a fitted discrete quantizer emits.
struct symbol_range {
  symbol lo = 0;
  symbol hi = -1;
  [[nodiscard]] bool empty() const noexcept { return hi < lo; }
  [[nodiscard]] bool contains(symbol s) const noexcept { return s >= lo && s <= hi; }
  [[nodiscard]] std::int64_t size() const noexcept { return empty() ? 0 : std::int64_t{hi} - lo + 1; }
  friend bool operator==(const symbol_range&, const symbol_range&) = default;
};

/// A Quantizer maps real coefficients to symbols (integers, or reals for continuous codes) and back.
/// Optional: `void fit(std::span<const matrix_d> coefficients)` learns its range; the tokenizer calls it when present.
template <class Q>
concept Quantizer = std::copy_constructible<Q> && Serializable<Q> &&
  requires { typename Q::symbol_type; } &&  // what the codec consumes: `symbol` or double
  requires(const Q q, const matrix_f& cf, const matrix_d& cd, const matrix<typename Q::symbol_type>& s) {
    { q.quantize(cf) } -> std::same_as<matrix<typename Q::symbol_type>>;  // throws invalid_input outside its range
    { q.quantize(cd) } -> std::same_as<matrix<typename Q::symbol_type>>;
    { q.dequantize(s) } -> std::same_as<matrix_d>;                         // decode runs in double, like the reference
    { q.alphabet() } -> std::same_as<std::optional<symbol_range>>;         // fitted range of a discrete quantizer
  };

}  // namespace acttok
