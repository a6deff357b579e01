// SPDX-License-Identifier: Apache-2.0
// The GPT-2 split against the engine's pre-tokenizer on random strings of whitespace, contractions, digits, marks.
#include "acttok/codec/hf/pretokenizer.hpp"

#include "hf_fixture_support.hpp"

#include <doctest/doctest.h>

#include <string>
#include <vector>

using acttok::hf::split_gpt2;

namespace {
std::vector<std::size_t> piece_lengths(const std::u32string& s) {
  std::vector<std::size_t> out;
  split_gpt2(std::span<const char32_t>(s.data(), s.size()),
             [&](std::size_t first, std::size_t last) { out.push_back(last - first); });
  return out;
}
}  // namespace

TEST_CASE("pretokenizer: GPT-2 alternatives, contractions and the \\s+(?!\\S) backtrack") {
  using v = std::vector<std::size_t>;
  CHECK(piece_lengths(U"hello world's") == v{5, 6, 2});
  CHECK(piece_lengths(U"'re'll've'd'm't'x") == v{3, 3, 3, 2, 2, 2, 1, 1});  // "'x" is not a contraction
  CHECK(piece_lengths(U"a  b") == v{1, 1, 2});       // "  b": the run gives its last space to " b"
  CHECK(piece_lengths(U"a \t b") == v{1, 2, 2});
  CHECK(piece_lengths(U"a\tb") == v{1, 1, 1});       // a single non-final space char: `\s+` alone
  CHECK(piece_lengths(U"a   ") == v{1, 3});          // trailing whitespace stays one piece
  CHECK(piece_lengths(U" 123 !! ab") == v{4, 3, 3});
  CHECK(piece_lengths(U"\u00A0a") == v{1, 1});       // only U+0020 joins a following word
  CHECK(piece_lengths(U"x\u0301y") == v{1, 1, 1});   // a combining mark is neither \p{L} nor \p{N}
  CHECK(piece_lengths(U"") == v{});
}

TEST_CASE("pretokenizer: split agrees with the engine on 3000 random strings") {
  const auto& fx = acttok::test::hf::fixtures();
  if (fx.is_null()) {
    MESSAGE("skipped: tests/fixtures/hf_fixtures.json is missing (run generate_hf_fixtures.py)");
    return;
  }
  std::size_t n = 0, wrong = 0;
  for (const auto& c : fx.at("pretokenize")) {
    const auto text = c.at("text").get<std::vector<std::uint32_t>>();
    const auto expected = c.at("pieces").get<std::vector<std::size_t>>();
    const std::u32string s(text.begin(), text.end());
    ++n;
    if (piece_lengths(s) != expected && ++wrong <= 5) FAIL_CHECK("case ", n - 1, " splits differently");
  }
  CHECK(n == 3000);
  CHECK(wrong == 0);
}

TEST_CASE("pretokenizer: pre_tokenize gives byte-level piece strings") {
  const std::u32string s = U"ab \u00E9";
  const auto pieces = acttok::hf::pre_tokenize(std::span<const char32_t>(s.data(), s.size()));
  REQUIRE(pieces.size() == 2);
  CHECK(pieces[0] == "ab");
  CHECK(pieces[1] == "\xC4\xA0\xC3\x83\xC2\xA9");  // "ĠÃ©"
}
