// SPDX-License-Identifier: Apache-2.0
// acttok: value-or-reason result for the no-throw try_* entry points.
#pragma once

#include "acttok/core/error.hpp"

#include <string>
#include <utility>
#include <variant>

namespace acttok {

/// Why a try_* call failed: the same text the throwing form puts in its decode_error.
struct failure {
  std::string reason;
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

}  // namespace acttok
