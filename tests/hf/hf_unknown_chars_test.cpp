// SPDX-License-Identifier: Apache-2.0
// hf_bpe's loud option for characters outside the vocabulary (the reference drops them silently).
#include "acttok/codec/hf_bpe.hpp"

#include <doctest/doctest.h>

#include <string>
#include <vector>

using namespace acttok;

namespace {
// Over min_token -100: chars 'a' 'b' 'c' (symbols -3, -2, -1), "ab".
hf_bpe codec(hf_unknown_chars mode) {
  hf_bpe_flags flags;
  flags.unknown_chars = mode;
  return hf_bpe(-100, {{"a", 0}, {"b", 1}, {"c", 2}, {"ab", 3}}, {{"a", "b"}}, flags);
}
}  // namespace

TEST_CASE("hf_bpe: unknown characters are dropped by default and refused by name with hf_unknown_chars::error") {
  const std::vector<symbol> symbols{-3, -2, 20, -1};  // 20 - (-100) = 120 = 'x', not in the vocab
  CHECK(codec(hf_unknown_chars::skip).encode(symbols) == std::vector<token_id>{3, 2});  // the reference's ids
  CHECK_THROWS_WITH_AS(
      (void)codec(hf_unknown_chars::error).encode(symbols),
      doctest::Contains("hf_bpe::encode: character U+0078 (symbol 20) at index 2 has byte 0x78, whose byte-level char "
                        "is not in the vocabulary; the reference drops it silently (hf_unknown_chars::skip)"),
      invalid_input);
  // Known characters encode the same in both modes.
  const std::vector<symbol> known{-3, -2, -1, -3};
  CHECK(codec(hf_unknown_chars::error).encode(known) == codec(hf_unknown_chars::skip).encode(known));
  // A multi-byte character: its first byte already is unknown.
  const std::vector<symbol> wide{-3, 0x4E2D - 100};  // U+4E2D
  CHECK_THROWS_WITH_AS((void)codec(hf_unknown_chars::error).encode(wide),
                       doctest::Contains("character U+4E2D (symbol 19913) at index 1 has byte 0xE4"), invalid_input);
}

TEST_CASE("hf_bpe: an unknown character after a multi-byte one in the same piece is named by its own index") {
  // 'é' (U+00E9, bytes C3 A9: byte-level chars 'Ã' U+00C3 and '©' U+00A9) is known, 'x' is not; "éx" is one piece.
  hf_bpe_flags flags;
  flags.unknown_chars = hf_unknown_chars::error;
  const hf_bpe loud(-100, {{"a", 0}, {"\xC3\x83", 1}, {"\xC2\xA9", 2}}, {}, flags);
  const std::vector<symbol> symbols{0xE9 - 100, 'x' - 100};
  CHECK_THROWS_WITH_AS((void)loud.encode(symbols),
                       doctest::Contains("character U+0078 (symbol 20) at index 1 has byte 0x78"), invalid_input);
  flags.unknown_chars = hf_unknown_chars::skip;
  const hf_bpe quiet(-100, {{"a", 0}, {"\xC3\x83", 1}, {"\xC2\xA9", 2}}, {}, flags);
  CHECK(quiet.encode(symbols) == std::vector<token_id>{1, 2});
}

TEST_CASE("hf_bpe: the unknown_chars option is saved only when it is not the default, and read back") {
  const auto loud = codec(hf_unknown_chars::error);
  const auto j = loud.to_json();
  CHECK(j.at("unknown_chars") == "error");
  CHECK(hf_bpe::from_json(j).flags().unknown_chars == hf_unknown_chars::error);
  const auto quiet = codec(hf_unknown_chars::skip).to_json();
  CHECK_FALSE(quiet.contains("unknown_chars"));
  CHECK(hf_bpe::from_json(quiet).flags().unknown_chars == hf_unknown_chars::skip);
  auto bad = j;
  bad["unknown_chars"] = "loud";
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad),
                       doctest::Contains("field 'unknown_chars' is 'loud', expected skip or error"), format_error);
}
