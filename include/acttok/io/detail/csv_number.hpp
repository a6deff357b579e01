// SPDX-License-Identifier: Apache-2.0
// acttok: the CSV reader's fast paths for short decimals and indices, exact (the same bits as std::from_chars).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "acttok/core/detail/compiler.hpp"

namespace acttok::detail {

/// Appends the run of decimal digits at the start of [p, end) to `m` (m = m * 10^n + digits, wrapping modulo 2^64)
/// and returns the end of the run. (A digit at a time: the runs of a CSV value are short, and an eight-byte SWAR step
/// measured slower on them.)
template <class = void>
[[nodiscard]] inline const char* append_digits(const char* p, const char* end, std::uint64_t& m) noexcept {
  for (unsigned digit; p != end && (digit = static_cast<unsigned char>(*p) - unsigned{'0'}) < 10U; ++p)
    m = m * 10 + digit;
  return p;
}

/// append_digits for a run that is often 4 to 8 digits long (the fraction of a CSV value): when [p, end) holds 8
/// bytes, the digits among the first 8 are converted at once (SWAR, on little-endian machines), the rest a digit at
/// a time.
template <class = void>
[[nodiscard]] ACTTOK_ALWAYS_INLINE const char* append_digit_run(const char* p, const char* end,
                                                                std::uint64_t& m) noexcept {
  static constexpr std::array<std::uint64_t, 9> scale = {1,      10,      100,      1000,     10000,
                                                         100000, 1000000, 10000000, 100000000};
  if constexpr (std::endian::native == std::endian::little) {
    if (end - p >= 8) {
      std::uint64_t x = 0;
      std::memcpy(&x, p, 8);
      x ^= 0x3030303030303030ULL;  // a digit byte becomes its value 0-9; any other byte is above 9
      // The high bit of a byte is set where the byte is above 9 (a carry out of such a byte only marks the bytes
      // after it, so the lowest marked byte is the first that is not a digit).
      const std::uint64_t marks = ((x + 0x7676767676767676ULL) | x) & 0x8080808080808080ULL;
      const int n = marks == 0 ? 8 : std::countr_zero(marks) / 8;  // digits at p, the first in the lowest byte
      if (n == 0) return p;
      if (n < 8) x <<= 8 * (8 - n);  // the digits to the top bytes, zeros (leading zero digits) below
      // Pairs: bytes 0, 2, 4, 6 hold the two-digit numbers q0 (most significant) ... q3; then q0·10^6 + q1·10^4 +
      // q2·10^2 + q3 in the top 32 bits of two products (every partial sum stays below 2^32, so nothing carries).
      x = x * 10 + (x >> 8);
      x = ((x & 0x000000FF000000FFULL) * (100 + (1000000ULL << 32)) +
           ((x >> 16) & 0x000000FF000000FFULL) * (1 + (10000ULL << 32))) >>
          32;
      m = m * scale[static_cast<std::size_t>(n)] + x;
      p += n;
      if (n < 8) return p;
    }
  }
  return append_digits(p, end, m);
}

/// Parses a short plain decimal `[+-]?D+(.D+)?` (digits D, at most 19 in all, whose integer without the point is at
/// most 2^53) at the start of [p, end) into `value`, and returns the end of its text; returns nullptr, `value`
/// untouched, when the text there does not start with that form. The caller checks what follows: only a delimiter
/// (a CSV field ends at ',' or at the end of the line) makes the text this form; "1.5e3" stops at 'e', "1.2.3" at
/// the second '.', and such a field goes to std::from_chars.
/// Exact: the digits m and 10^k (k fraction digits, k < 19) are exact doubles, and IEEE division rounds m / 10^k
/// correctly to nearest, which is the double std::from_chars returns for the text (Clinger's fast path); the sign
/// is applied after, as rounding to nearest is symmetric ("-0.0" gives -0.0 as from_chars does).
template <class = void>
[[nodiscard]] ACTTOK_ALWAYS_INLINE const char* parse_short_decimal_prefix(const char* p, const char* end,
                                                                         double& value) noexcept {
  static constexpr std::array<double, 20> powers = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,
                                                    1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19};
  bool negative = false;
  if (p != end && (*p == '-' || *p == '+')) negative = *p++ == '-';
  std::uint64_t m = 0;  // wraps past 19 digits, but then the text is refused below
  const char* const int_start = p;
  p = append_digits(p, end, m);
  const auto int_digits = p - int_start;
  if (int_digits == 0) return nullptr;
  std::ptrdiff_t frac_digits = 0;
  if (p != end && *p == '.') {
    const char* const frac_start = ++p;
    p = append_digit_run(p, end, m);
    frac_digits = p - frac_start;
    if (frac_digits == 0) return nullptr;
  }
  if (int_digits + frac_digits > 19 || m > (std::uint64_t{1} << 53)) return nullptr;
  const double v = static_cast<double>(m) / powers[static_cast<std::size_t>(frac_digits)];
  value = negative ? -v : v;
  return p;
}

/// parse_short_decimal_prefix over the whole of [p, end): true and `value` set when the text is exactly that form.
template <class = void>
[[nodiscard]] inline bool parse_short_decimal(const char* p, const char* end, double& value) noexcept {
  double v = 0.0;
  const char* const stop = parse_short_decimal_prefix(p, end, v);
  if (stop == nullptr || stop != end) return false;
  value = v;
  return true;
}

/// Parses the whole of [p, end) when it is 1 to 18 decimal digits (no sign) into `value` and returns true; false,
/// `value` untouched, for anything else (left to std::from_chars, which gives the same value where both accept).
template <class = void>
[[nodiscard]] inline bool parse_short_index(const char* p, const char* end, std::int64_t& value) noexcept {
  if (p == end || end - p > 18) return false;
  std::int64_t v = 0;
  for (; p != end; ++p) {
    const unsigned digit = static_cast<unsigned>(*p - '0');
    if (digit >= 10U) return false;
    v = v * 10 + static_cast<std::int64_t>(digit);
  }
  value = v;
  return true;
}

}  // namespace acttok::detail
