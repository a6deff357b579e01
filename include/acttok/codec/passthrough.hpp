// SPDX-License-Identifier: Apache-2.0
// acttok: passthrough codec (the code is the continuous symbols themselves, e.g. flow-matching coefficients).
#pragma once

#include "acttok/codec/concepts.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <cmath>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace policy {
/// Continuous codec: code = symbols (reals, row-major over [R, D]). What a flow-matching or regression head
/// predicts directly, e.g. the first K DCT coefficients per dimension (Fourier flow matching).
/// @see docs/paradigms/fourier-flow.md
template <class = void>
class passthrough {
 public:
  using symbol_type = double;
  using code_type = double;
  static constexpr std::string_view kind = "passthrough";

  /// A copy of the symbols.
  /// @throws invalid_input  if a symbol is not finite
  [[nodiscard]] std::vector<double> encode(std::span<const double> symbols) const {
    for (std::size_t i = 0; i < symbols.size(); ++i)
      if (!std::isfinite(symbols[i]))
        detail::raise<invalid_input>("passthrough::encode: symbol ", symbols[i], " at position ", i,
                                     " is not finite");
    return {symbols.begin(), symbols.end()};
  }

  /// A copy of the code; never throws. Failure: a non-finite value (model output is untrusted; NaN or ±inf would
  /// otherwise flow into the actuators).
  [[nodiscard]] result<std::vector<double>> try_decode(std::span<const double> code) const {
    for (std::size_t i = 0; i < code.size(); ++i)
      if (!std::isfinite(code[i]))
        return fail_as(decode_reason::invalid_value, "passthrough::decode: value ", code[i], " at position ", i,
                       " is not finite");
    return std::vector<double>(code.begin(), code.end());
  }

  /// `try_decode(code).value()`.
  /// @throws decode_error  if a value is not finite
  [[nodiscard]] std::vector<double> decode(std::span<const double> code) const { return try_decode(code).value(); }

  [[nodiscard]] json to_json() const { return json{{"kind", kind}}; }

  /// @throws format_error  if `j` is not an object of this kind
  [[nodiscard]] static passthrough from_json(const json& j) {
    constexpr std::string_view where = "passthrough::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    return {};
  }
};
}  // namespace policy
using passthrough = policy::passthrough<>;

static_assert(Codec<passthrough>);

}  // namespace acttok
