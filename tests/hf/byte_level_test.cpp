// SPDX-License-Identifier: Apache-2.0
// Tests of the GPT-2 byte-level alphabet, UTF-8 encoding and Rust-compatible lossy decoding.
#include "acttok/codec/hf/byte_level.hpp"

#include <doctest/doctest.h>

#include <set>
#include <string>
#include <vector>

using namespace acttok::hf;

TEST_CASE("byte_level: the 68 remapped bytes go to U+0100..U+0143 in order, the rest to themselves") {
  char32_t next = 0x100;
  std::set<char32_t> seen;
  for (unsigned b = 0; b < 256; ++b) {
    const bool remapped = b <= 32 || (b >= 127 && b <= 160) || b == 173;
    const char32_t c = byte_to_char(std::uint8_t(b));
    CHECK(c == (remapped ? next++ : char32_t(b)));
    CHECK(char_to_byte(c) == int(b));
    seen.insert(c);
  }
  CHECK(next == 0x144);
  CHECK(seen.size() == 256);
  CHECK(byte_to_char(' ') == U'\u0120');  // 'Ġ'
  CHECK(byte_to_char('\n') == U'\u010A');  // 'Ċ'
  CHECK(char_to_byte(U'\0') == -1);        // chr(0) is not a byte-level char: it decodes to itself
  CHECK(char_to_byte(U'\u0144') == -1);
  CHECK(char_to_byte(U'\u00AD') == -1);    // byte 173 is remapped, so its own code point is not in the alphabet
}

TEST_CASE("byte_level: UTF-8 encoding of code points of every length") {
  std::string s;
  for (const char32_t c : {U'A', U'\u00E9', U'\u20AC', U'\U0001F600', U'\U0010FFFF'}) append_utf8(c, s);
  CHECK(s == "A\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\xF4\x8F\xBF\xBF");
  std::vector<char32_t> back;
  CHECK(decode_utf8(s, back) == std::string_view::npos);
  CHECK(back == std::vector<char32_t>{U'A', U'\u00E9', U'\u20AC', U'\U0001F600', U'\U0010FFFF'});
  CHECK(byte_level_encode(" a\n") == "\xC4\xA0" "a" "\xC4\x8A");  // "ĠaĊ"
}

TEST_CASE("byte_level: strict decoding reports the offset of the first invalid sequence") {
  std::vector<char32_t> out;
  CHECK(decode_utf8("ab\x80", out) == 2);
  out.clear();
  CHECK(decode_utf8("\xC3\xA9\xE2\x82", out) == 2);  // truncated 3-byte sequence at the end
  CHECK(out == std::vector<char32_t>{U'\u00E9'});
  out.clear();
  CHECK(decode_utf8("\xED\xA0\x80", out) == 0);  // an encoded surrogate is not UTF-8
  out.clear();
  CHECK(decode_utf8("\xC0\xAF", out) == 0);      // overlong
  out.clear();
  CHECK(decode_utf8("\xF4\x90\x80\x80", out) == 0);  // beyond U+10FFFF
}

TEST_CASE("byte_level: lossy decoding replaces maximal invalid subparts like Rust from_utf8_lossy") {
  const auto lossy = [](std::string_view s) {
    std::vector<char32_t> out;
    decode_utf8_lossy(s, out);
    return std::u32string(out.begin(), out.end());
  };
  // Examples from the Unicode standard's "U+FFFD substitution of maximal subparts" (Table 3-8), which Rust follows.
  CHECK(lossy("\x61\xF1\x80\x80\xE1\x80\xC2\x62\x80\x63\x80\xBF\x64") ==
        U"a\uFFFD\uFFFD\uFFFDb\uFFFDc\uFFFD\uFFFDd");
  CHECK(lossy("\xC0\xAF\xE0\x80\xBF\xF0\x81\x82\x41") == U"\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFDA");
  CHECK(lossy("\xED\xA0\x80\xED\xBF\xBF\xED\xAF\x41") == U"\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFD\uFFFDA");
  CHECK(lossy("\xF4\x91\x92\x93\xFF\x41\x80\xBF\x42") == U"\uFFFD\uFFFD\uFFFD\uFFFD\uFFFDA\uFFFD\uFFFDB");
  CHECK(lossy("\xE1\x80\xE2\xF0\x91\x92\xF1\xBF\x41") == U"\uFFFD\uFFFD\uFFFD\uFFFDA");
  CHECK(lossy("ok\xE2\x82") == U"ok\uFFFD");  // incomplete at the end: one replacement
}

TEST_CASE("byte_level: the ByteLevel decoder maps byte-level tokens to bytes and keeps others as UTF-8") {
  CHECK(byte_level_token_bytes("\xC4\xA0" "a") == " a");  // "Ġa"
  CHECK(byte_level_token_bytes(std::string("\0", 1)) == std::string("\0", 1));  // not byte-level: raw
  CHECK(byte_level_token_bytes("\xC4\x80") == std::string("\0", 1));  // 'Ā' is byte 0
  // One char outside the alphabet makes the whole token raw UTF-8.
  CHECK(byte_level_token_bytes("a\xC5\x84") == "a\xC5\x84");  // "ań", U+0144 is not byte-level
  const std::vector<std::string_view> tokens{"\xC3\x83", "\xC2\xA9"};  // "Ã" "©" → bytes C3 A9 = "é"
  CHECK(byte_level_decode(tokens) == "\xC3\xA9");
}
