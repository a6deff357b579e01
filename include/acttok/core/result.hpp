// SPDX-License-Identifier: Apache-2.0
// acttok: value-or-reason result for the no-throw try_* entry points.
#pragma once

#include "acttok/core/error.hpp"

#include <cstdint>
#include <string>
#include <utility>
#include <variant>

namespace acttok {

/// What went wrong in a decode, as a code a runtime can count (the failure's text says where, with the values).
enum class decode_reason : std::uint8_t {
  none,            ///< nothing: the code decoded as it is
  invalid_token,   ///< an id the codec does not accept (outside the vocabulary, the action ids or a layer's ids)
  invalid_utf8,    ///< Hugging Face FAST: the tokens' bytes are not valid UTF-8
  wrong_length,    ///< the symbol count is not a chunk's (not a multiple of D, not rows_for(H)·D; VQ: not L tokens)
  invalid_symbol,  ///< a decoded symbol the quantizer rejects, or one beyond the symbol type
  invalid_value,   ///< a continuous code value that is not finite
  non_finite,      ///< the code renders to a non-finite action
  unusable,        ///< the tokenizer cannot decode anything (not fitted, D unknown, a code of the other kind)
  other,           ///< anything else
};

/// Why a try_* call failed: the same text the throwing form puts in its decode_error, and its code.
struct failure {
  std::string reason;
  decode_reason kind = decode_reason::other;
};

/// Either a value or a failure with its reason. `decode` is `try_decode(...).value()`.
template <class T>
class result {
 public:
  result(T value) : state_(std::move(value)) {}        // NOLINT(google-explicit-constructor): natural return
  result(failure why) : state_(std::move(why)) {}      // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool has_value() const noexcept { return state_.index() == 0; }
  explicit operator bool() const noexcept { return has_value(); }

  /// The value; throws decode_error with the reason when there is none.
  [[nodiscard]] T& value() & {
    if (!has_value()) detail::raise<decode_error>(std::get<1>(state_).reason);
    return std::get<0>(state_);
  }
  [[nodiscard]] const T& value() const& {
    if (!has_value()) detail::raise<decode_error>(std::get<1>(state_).reason);
    return std::get<0>(state_);
  }
  [[nodiscard]] T&& value() && {
    if (!has_value()) detail::raise<decode_error>(std::get<1>(state_).reason);
    return std::get<0>(std::move(state_));
  }
  /// The failure's code; decode_reason::none when there is a value.
  [[nodiscard]] decode_reason kind() const noexcept {
    return has_value() ? decode_reason::none : std::get<1>(state_).kind;
  }
  /// The reason; empty when there is a value.
  [[nodiscard]] const std::string& reason() const noexcept {
    static const std::string none;
    return has_value() ? none : std::get<1>(state_).reason;
  }

 private:
  std::variant<T, failure> state_;
};

/// Builds a failure whose reason is the concatenated parts.
template <class... Parts>
[[nodiscard]] failure fail(const Parts&... parts) {
  return failure{detail::concat(parts...)};
}

/// Builds a failure of a given kind whose reason is the concatenated parts.
template <class... Parts>
[[nodiscard]] failure fail_as(decode_reason kind, const Parts&... parts) {
  return failure{detail::concat(parts...), kind};
}

}  // namespace acttok
