// SPDX-License-Identifier: Apache-2.0
// acttok: identity quantizer (continuous symbols: the coefficients themselves, in double).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <string_view>

namespace acttok {

namespace policy {
/// Continuous "quantizer": symbols are the coefficients widened to double. Used by paradigms whose code is real
/// (residual VQ over raw chunks, Fourier flow-matching coefficients).
/// @see docs/paradigms/vq.md, docs/paradigms/fourier-flow.md
template <class = void>
class identity_quantizer {
 public:
  using symbol_type = double;
  static constexpr std::string_view kind = "identity_quantizer";

  /// The coefficients as double, same shape.
  /// @throws invalid_input  if a value is not finite (a continuous code must stay finite to be decodable)
  [[nodiscard]] matrix_d quantize(const Eigen::Ref<const matrix_f>& x) const { return quantize_impl<float>(x); }
  [[nodiscard]] matrix_d quantize(const Eigen::Ref<const matrix_d>& x) const { return quantize_impl<double>(x); }

  /// The symbols unchanged.
  /// @throws decode_error  if a symbol is not finite (symbols come from a decoded code)
  [[nodiscard]] matrix_d dequantize(const Eigen::Ref<const matrix_d>& s) const {
    if (const auto at = detail::first_non_finite(s))
      detail::raise<decode_error>("identity_quantizer::dequantize: symbol ", s(at->first, at->second), " at row ",
                                  at->first, ", column ", at->second, " is not finite");
    return s;
  }

  /// Continuous: no integer alphabet.
  [[nodiscard]] std::optional<symbol_range> alphabet() const { return std::nullopt; }

  [[nodiscard]] json to_json() const { return json{{"kind", kind}}; }

  /// @throws format_error  if `j` is not an object of this kind
  [[nodiscard]] static identity_quantizer from_json(const json& j) {
    constexpr std::string_view where = "identity_quantizer::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    return {};
  }

 private:
  template <Real S>
  [[nodiscard]] static matrix_d quantize_impl(const Eigen::Ref<const matrix<S>>& x) {
    matrix_d out = x.template cast<double>();
    if (const auto at = detail::first_non_finite(out))
      detail::raise<invalid_input>("identity_quantizer::quantize: value ", out(at->first, at->second), " at row ",
                                   at->first, ", column ", at->second, " is not finite");
    return out;
  }
};
}  // namespace policy
using identity_quantizer = policy::identity_quantizer<>;

static_assert(Quantizer<identity_quantizer>);

}  // namespace acttok
