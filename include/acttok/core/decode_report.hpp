// SPDX-License-Identifier: Apache-2.0
// acttok: what a decode did with a code (decoded as is, repaired, zeros, truncated, padded, held, failed) and why.
#pragma once

#include "acttok/core/result.hpp"
#include "acttok/core/types.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace acttok {

/// What a decode handed back.
enum class decode_outcome : std::uint8_t {
  exact,      ///< the code decoded as it is
  repaired,   ///< reference / relaxed: the lenient codec decode accepted ids or bytes strict decode rejects (dropped,
              ///< clamped or replaced) and the length came out right
  zeros,      ///< reference: all-zero coefficients in place of a code of the wrong length or that cannot decode
  truncated,  ///< relaxed: symbols past the expected count dropped
  padded,     ///< relaxed: missing symbols filled with zeros
  held,       ///< hold: the previous chunk's last good action, repeated
  failed,     ///< no actions (strict, or a problem no mode recovers from); the reason says why
};

/// What happened in one decode, for a runtime to count and log.
struct decode_report {
  decode_outcome outcome = decode_outcome::exact;
  decode_reason reason = decode_reason::none;  ///< the first problem found (none for an exact decode)
  std::size_t code_length = 0;                 ///< tokens (or values) in the code
  std::optional<std::int64_t> symbols_found;   ///< symbols the codec decoded; none when it could not decode at all
  std::int64_t symbols_expected = 0;           ///< the count the mode requires; 0: any positive multiple of D
  std::string message;                         ///< the reason in words, with positions and values (empty if none)
};

/// A decode's actions (or failure) and its report.
struct decoded {
  result<matrix_d> actions;
  decode_report report;
};

/// Stable names, for logs and the command-line tool.
[[nodiscard]] constexpr std::string_view to_string(decode_reason r) noexcept {
  switch (r) {
    case decode_reason::none: return "none";
    case decode_reason::invalid_token: return "invalid_token";
    case decode_reason::invalid_utf8: return "invalid_utf8";
    case decode_reason::wrong_length: return "wrong_length";
    case decode_reason::invalid_symbol: return "invalid_symbol";
    case decode_reason::invalid_value: return "invalid_value";
    case decode_reason::non_finite: return "non_finite";
    case decode_reason::unusable: return "unusable";
    case decode_reason::other: return "other";
  }
  return "other";
}

[[nodiscard]] constexpr std::string_view to_string(decode_outcome o) noexcept {
  switch (o) {
    case decode_outcome::exact: return "exact";
    case decode_outcome::repaired: return "repaired";
    case decode_outcome::zeros: return "zeros";
    case decode_outcome::truncated: return "truncated";
    case decode_outcome::padded: return "padded";
    case decode_outcome::held: return "held";
    case decode_outcome::failed: return "failed";
  }
  return "failed";
}

}  // namespace acttok
