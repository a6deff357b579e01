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
/// Optional: FittableQuantizer (learns its range), ResettableQuantizer, NonzeroCountingQuantizer (below).
template <class Q>
concept Quantizer = std::copy_constructible<Q> && Serializable<Q> &&
  requires { typename Q::symbol_type; } &&  // what the codec consumes: `symbol` or double
  requires(const Q q, const matrix_f& cf, const matrix_d& cd, const matrix<typename Q::symbol_type>& s) {
    { q.quantize(cf) } -> std::same_as<matrix<typename Q::symbol_type>>;  // throws invalid_input outside its range
    { q.quantize(cd) } -> std::same_as<matrix<typename Q::symbol_type>>;
    { q.dequantize(s) } -> std::same_as<matrix_d>;                         // decode runs in double, like the reference
    { q.alphabet() } -> std::same_as<std::optional<symbol_range>>;         // fitted range of a discrete quantizer
  };

// Optional hooks the tokenizer uses when a quantizer has them.

/// A quantizer that learns its range from the training coefficients (tokenizer::fit calls it after the transform).
template <class Q>
concept FittableQuantizer = requires(Q q, std::span<const matrix_d> coefficients) { q.fit(coefficients); };

/// A quantizer whose previous fit must be dropped before the next one (a range widened by one fit only).
template <class Q>
concept ResettableQuantizer = requires(Q q) { q.reset(); };

/// A quantizer that counts the non-zero symbols of coefficients without building them (Stable-FAST's complexity).
template <class Q>
concept NonzeroCountingQuantizer = requires(const Q q, const matrix_d& x) {
  { q.template count_nonzero<double>(x) } -> std::convertible_to<index>;
};

/// A quantizer that says how many values fall outside the range it was fitted on (saturated encodes count them).
template <class Q>
concept OutOfRangeCountingQuantizer = requires(const Q q, const matrix_d& x) {
  { q.template count_out_of_range<double>(x) } -> std::convertible_to<index>;
};

}  // namespace acttok
