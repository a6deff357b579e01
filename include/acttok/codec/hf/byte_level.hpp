// SPDX-License-Identifier: Apache-2.0
// acttok: GPT-2 byte-level alphabet, UTF-8 encode/decode (strict and Rust-lossy) and the ByteLevel decoder rule.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok::hf {

namespace detail {

// Bytes that GPT-2 keeps as themselves: printable ASCII '!'..'~', U+00A1..U+00AC and U+00AE..U+00FF. The other
// 68 (0..32, 127..160, 173) are remapped, in increasing byte order, to U+0100..U+0143.
[[nodiscard]] constexpr bool byte_is_direct(unsigned b) noexcept {
  return (b >= 33 && b <= 126) || (b >= 161 && b <= 172) || (b >= 174 && b <= 255);
}

[[nodiscard]] constexpr std::array<char32_t, 256> make_byte_to_char() noexcept {
  std::array<char32_t, 256> table{};
  char32_t next = 0x100;
  for (unsigned b = 0; b < 256; ++b) table[b] = byte_is_direct(b) ? char32_t(b) : next++;
  return table;
}

inline constexpr std::array<char32_t, 256> byte_to_char_table = make_byte_to_char();

// Inverse over U+0000..U+0143 (every byte-level char is below U+0144); -1 for chars outside the alphabet.
[[nodiscard]] constexpr std::array<std::int16_t, 0x144> make_char_to_byte() noexcept {
  std::array<std::int16_t, 0x144> table{};
  for (auto& t : table) t = -1;
  for (unsigned b = 0; b < 256; ++b) table[byte_to_char_table[b]] = std::int16_t(b);
  return table;
}

inline constexpr std::array<std::int16_t, 0x144> char_to_byte_table = make_char_to_byte();

}  // namespace detail

/// The GPT-2 byte-level char of byte `b` (tokenizers `bytes_char()`): 68 bytes map to U+0100..U+0143 in order, the
/// rest to themselves.
[[nodiscard]] constexpr char32_t byte_to_char(std::uint8_t b) noexcept { return detail::byte_to_char_table[b]; }

/// The byte whose byte-level char is `c`, or -1 when `c` is not in the 256-char byte-level alphabet.
[[nodiscard]] constexpr int char_to_byte(char32_t c) noexcept {
  return c < 0x144 ? detail::char_to_byte_table[c] : -1;
}

/// Whether `cp` is a Unicode scalar value (what Python `chr` accepts and a Rust `char` can hold).
[[nodiscard]] constexpr bool is_scalar_value(std::uint32_t cp) noexcept {
  return cp <= 0x10FFFF && (cp < 0xD800 || cp > 0xDFFF);
}

/// Appends the UTF-8 encoding of `cp` (1-4 bytes). Precondition: is_scalar_value(cp) (checked by callers).
inline void append_utf8(char32_t cp, std::string& out) {
  const auto u = std::uint32_t(cp);
  if (u < 0x80) {
    out.push_back(char(u));
  } else if (u < 0x800) {
    out.push_back(char(0xC0 | (u >> 6)));
    out.push_back(char(0x80 | (u & 0x3F)));
  } else if (u < 0x10000) {
    out.push_back(char(0xE0 | (u >> 12)));
    out.push_back(char(0x80 | ((u >> 6) & 0x3F)));
    out.push_back(char(0x80 | (u & 0x3F)));
  } else {
    out.push_back(char(0xF0 | (u >> 18)));
    out.push_back(char(0x80 | ((u >> 12) & 0x3F)));
    out.push_back(char(0x80 | ((u >> 6) & 0x3F)));
    out.push_back(char(0x80 | (u & 0x3F)));
  }
}

/// Writes the UTF-8 bytes of `cp` into `out` and returns their count. Precondition: is_scalar_value(cp).
inline int utf8_bytes(char32_t cp, std::uint8_t out[4]) noexcept {
  const auto u = std::uint32_t(cp);
  if (u < 0x80) {
    out[0] = std::uint8_t(u);
    return 1;
  }
  if (u < 0x800) {
    out[0] = std::uint8_t(0xC0 | (u >> 6));
    out[1] = std::uint8_t(0x80 | (u & 0x3F));
    return 2;
  }
  if (u < 0x10000) {
    out[0] = std::uint8_t(0xE0 | (u >> 12));
    out[1] = std::uint8_t(0x80 | ((u >> 6) & 0x3F));
    out[2] = std::uint8_t(0x80 | (u & 0x3F));
    return 3;
  }
  out[0] = std::uint8_t(0xF0 | (u >> 18));
  out[1] = std::uint8_t(0x80 | ((u >> 12) & 0x3F));
  out[2] = std::uint8_t(0x80 | ((u >> 6) & 0x3F));
  out[3] = std::uint8_t(0x80 | (u & 0x3F));
  return 4;
}

/// Byte-level encoding of raw bytes: each byte becomes its byte-level char, as UTF-8 (what ByteLevel pre-tokenization
/// does to each regex piece).
[[nodiscard]] inline std::string byte_level_encode(std::string_view bytes) {
  std::string out;
  out.reserve(bytes.size() * 2);
  for (const char b : bytes) append_utf8(byte_to_char(std::uint8_t(b)), out);
  return out;
}

namespace detail {

/// Length of the valid UTF-8 sequence starting at `i`, or 0 when it is invalid; `error_len` then receives the
/// length of the maximal invalid prefix exactly as Rust's `Utf8Chunks` (what `String::from_utf8_lossy` replaces by
/// one U+FFFD): 1 for a bad lead byte, else the count of bytes that were a valid prefix; at end of input the whole
/// incomplete tail. Follows the well-formed table of Unicode §3.9 (Table 3-7) that Rust validates against.
inline std::size_t utf8_sequence(std::string_view s, std::size_t i, char32_t& cp, std::size_t& error_len) noexcept {
  const auto at = [&](std::size_t k) { return std::uint8_t(s[k]); };
  const std::uint8_t b0 = at(i);
  if (b0 < 0x80) {
    cp = b0;
    return 1;
  }
  std::size_t need = 0;
  std::uint8_t lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    need = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    need = 3;
    if (b0 == 0xE0) lo = 0xA0;  // no overlong forms
    if (b0 == 0xED) hi = 0x9F;  // no surrogates
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    need = 4;
    if (b0 == 0xF0) lo = 0x90;  // no overlong forms
    if (b0 == 0xF4) hi = 0x8F;  // nothing beyond U+10FFFF
  } else {
    error_len = 1;
    return 0;
  }
  std::uint32_t value = b0 & (need == 2 ? 0x1Fu : need == 3 ? 0x0Fu : 0x07u);
  for (std::size_t k = 1; k < need; ++k) {
    if (i + k >= s.size()) {
      error_len = k;  // incomplete at the end: one replacement for the whole valid prefix
      return 0;
    }
    const std::uint8_t b = at(i + k);
    const std::uint8_t l = k == 1 ? lo : std::uint8_t(0x80), h = k == 1 ? hi : std::uint8_t(0xBF);
    if (b < l || b > h) {
      error_len = k;
      return 0;
    }
    value = (value << 6) | (b & 0x3Fu);
  }
  cp = char32_t(value);
  return need;
}

}  // namespace detail

/// Strict UTF-8 decode, appending code points to `out`.
/// @returns the byte offset of the first invalid sequence, or `npos` when all of `bytes` is valid UTF-8 (on failure
///          `out` holds the code points before that offset)
[[nodiscard]] inline std::size_t decode_utf8(std::string_view bytes, std::vector<char32_t>& out) {
  char32_t cp = 0;
  std::size_t error_len = 0;
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = detail::utf8_sequence(bytes, i, cp, error_len);
    if (n == 0) return i;
    out.push_back(cp);
    i += n;
  }
  return std::string_view::npos;
}

/// Lossy UTF-8 decode exactly like Rust `String::from_utf8_lossy`: each maximal invalid subsequence becomes one
/// U+FFFD. Appends code points to `out`.
inline void decode_utf8_lossy(std::string_view bytes, std::vector<char32_t>& out) {
  char32_t cp = 0;
  std::size_t error_len = 0;
  for (std::size_t i = 0; i < bytes.size();) {
    const std::size_t n = detail::utf8_sequence(bytes, i, cp, error_len);
    if (n == 0) {
      out.push_back(U'\uFFFD');
      i += error_len;
    } else {
      out.push_back(cp);
      i += n;
    }
  }
}

/// The bytes the ByteLevel decoder produces for one token string (tokenizers `ByteLevel::decode_chain`): if every
/// char of `token` is in the byte-level alphabet, the bytes those chars stand for; otherwise the token's own UTF-8
/// (so initial-alphabet tokens such as "\x00" decode to themselves). `token` must be valid UTF-8.
[[nodiscard]] inline std::string byte_level_token_bytes(std::string_view token) {
  std::vector<char32_t> chars;
  if (decode_utf8(token, chars) != std::string_view::npos) return std::string(token);
  std::string out;
  out.reserve(chars.size());
  for (const char32_t c : chars) {
    const int b = char_to_byte(c);
    if (b < 0) return std::string(token);
    out.push_back(char(b));
  }
  return out;
}

/// The ByteLevel decoder over a token sequence: the concatenation of byte_level_token_bytes of each token (the
/// engine then applies from_utf8_lossy once to the whole buffer).
[[nodiscard]] inline std::string byte_level_decode(std::span<const std::string_view> tokens) {
  std::string out;
  for (const auto t : tokens) out += byte_level_token_bytes(t);
  return out;
}

}  // namespace acttok::hf
