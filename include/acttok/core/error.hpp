// SPDX-License-Identifier: Apache-2.0
// acttok: the exception hierarchy and the cold, out-of-line raise helper.
#pragma once

#include <cassert>  // at file scope: ACTTOK_ASSERT below must not pull assert.h into namespace acttok
#include <charconv>
#include <concepts>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace acttok {

/// Base of every exception acttok throws.
class error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The caller broke a precondition: non-finite actions, wrong dimensions, empty data, out-of-alphabet symbols.
class invalid_input : public error {
 public:
  using error::error;
};

/// A code (token ids, reals) cannot become actions: unknown ids, wrong lengths, invalid UTF-8.
class decode_error : public error {
 public:
  using error::error;
};

/// A file or serialized tokenizer is malformed, truncated, of another version, or of another paradigm.
class format_error : public error {
 public:
  using error::error;
};

namespace detail {

/// Writes one message part; floating-point values in their shortest form that reads back to the same value
/// (0.9, not 0.90000000000000002), so a message names the exact number without noise digits.
template <class Part>
void append_part(std::ostringstream& out, const Part& part) {
  if constexpr (std::floating_point<Part>) {
    char buf[64];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, part);
    out.write(buf, ec == std::errc{} ? end - buf : 0);
  } else {
    out << part;
  }
}

/// Concatenates `parts` with operator<< (floating-point values exact and shortest, see append_part).
template <class... Parts>
[[nodiscard]] std::string concat(const Parts&... parts) {
  std::ostringstream out;
  (append_part(out, parts), ...);
  return out.str();
}

/// Throws `E` with the concatenated message. Cold and out of line so checks cost a branch in hot loops.
template <class E, class... Parts>
[[noreturn, gnu::cold, gnu::noinline]] void raise(const Parts&... parts) {
  throw E(concat(parts...));
}

}  // namespace detail

}  // namespace acttok

/// Internal invariants only (never caller or model data); overridable like nlohmann's JSON_ASSERT.
#ifndef ACTTOK_ASSERT
#define ACTTOK_ASSERT(x) assert(x)
#endif
