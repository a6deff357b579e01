// SPDX-License-Identifier: Apache-2.0
// hf_bpe behaviour that the engine fixtures do not pin down: errors, the clamp, skipped chars, strict vs reference.
#include "acttok/codec/hf_bpe.hpp"

#include <doctest/doctest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

using namespace acttok;

namespace {
// A hand-made tokenizer over min_token 0: chars 'a' 'b' 'c' 'Ā' (byte 0), "ab", "abc".
hf_bpe small_codec() {
  return hf_bpe(0, {{"a", 0}, {"b", 1}, {"c", 2}, {"\xC4\x80", 3}, {"ab", 4}, {"abc", 5}},
                {{"a", "b"}, {"ab", "c"}});
}
std::vector<symbol> syms(std::u32string_view s) { return {s.begin(), s.end()}; }
}  // namespace

TEST_CASE("hf_bpe: encode maps chr(x - min_token), merges by rank, and skips chars that are not in the vocab") {
  const auto c = small_codec();
  CHECK(c.encode(syms(U"abc")) == std::vector<token_id>{5});
  CHECK(c.encode(syms(U"abab")) == std::vector<token_id>{4, 4});
  CHECK(c.encode(syms(U"axbc")) == std::vector<token_id>{5});  // the letter x is skipped before merging, as HF does
  CHECK(c.encode(std::vector<symbol>{-5, 0}) == std::vector<token_id>{3, 3});  // below min_token → chr(0) → 'Ā'
  CHECK(c.encode(syms(U"ab c")) == std::vector<token_id>{4, 2});  // " c" is its own piece; 'Ġ' is not in the vocab
  CHECK(c.decode_reference(std::vector<token_id>{5, 3}).value() == std::vector<symbol>{'a', 'b', 'c', 0});
}

TEST_CASE("hf_bpe: symbols the reference cannot map are invalid_input naming the symbol and its index") {
  const auto c = small_codec();
  CHECK_THROWS_WITH_AS((void)c.encode(std::vector<symbol>{'a', 0xD800}),
                       doctest::Contains("symbol 55296 at index 1 maps to code point 55296"), invalid_input);
  CHECK_THROWS_WITH_AS((void)c.encode(std::vector<symbol>{0x110000}), doctest::Contains("beyond U+10FFFF"),
                       invalid_input);
  hf_bpe shifted = c;
  shifted.set_min_token(-354);
  CHECK_THROWS_WITH_AS((void)shifted.encode(std::vector<symbol>{0xD800 - 354}), doctest::Contains("surrogate"),
                       invalid_input);
  CHECK_NOTHROW((void)shifted.encode(std::vector<symbol>{0xD7FF - 354, 0xE000 - 354}));
}

TEST_CASE("hf_bpe: strict decode names unknown ids and invalid UTF-8; decode_reference drops and replaces") {
  // "Ã" is byte 0xC3 in the byte-level alphabet: alone it is an incomplete UTF-8 sequence.
  const hf_bpe c(0, {{"a", 0}, {"\xC3\x83", 1}, {"\xC2\xA9", 2}}, {});
  const std::vector<token_id> unknown{0, 7, 0};
  const auto strict = c.try_decode(unknown);
  REQUIRE_FALSE(strict);
  CHECK(strict.reason().find("token id 7 at position 1 is outside the vocabulary") != std::string::npos);
  CHECK_THROWS_WITH_AS((void)c.try_decode(unknown).value(), doctest::Contains("token id 7"), decode_error);
  CHECK(c.decode_reference(unknown).value() == std::vector<symbol>{'a', 'a'});  // dropped, like filter_map
  const std::vector<token_id> negative{0, -1};
  CHECK(c.try_decode(negative).reason().find("token id -1 at position 1") != std::string::npos);
  CHECK(c.decode_reference(negative).reason().find("negative") != std::string::npos);
  const std::vector<token_id> half{0, 1, 0};
  CHECK(c.try_decode(half).reason().find("not valid UTF-8 at byte offset 1") != std::string::npos);
  CHECK(c.decode_reference(half).value() == std::vector<symbol>{'a', 0xFFFD, 'a'});
  CHECK(c.try_decode(std::vector<token_id>{1, 2}).value() == std::vector<symbol>{0xE9});  // C3 A9 = 'é'
}

TEST_CASE("hf_bpe: fit follows FAST's fit() (alphabet chr(0..max-min) first, min_frequency 2, vocab counts it)") {
  hf_bpe c(hf_bpe_options{12, 2, 10000, true});
  // symbols 0..3 with min 0: chunk strings "\1\2\1\2", "\1\2\3"; pieces are single words (control chars are \S).
  c.fit({{1, 2, 1, 2}, {1, 2, 3}, {0}}, codec_fit_context{});
  CHECK(c.min_token() == 0);
  // alphabet: chr(0..3) and the byte-level chars 'Ā' 'ā' 'Ă' 'ă' → 8 ids; then merges (ā,Ă) count 3 ...
  CHECK(c.token(0) == std::string("\0", 1));
  CHECK(c.token(4) == "\xC4\x80");
  REQUIRE(c.merges().size() >= 1);
  CHECK(c.token(8) == "\xC4\x81\xC4\x82");
  for (const auto& m : c.merges()) CHECK(c.id_of(c.token(m.first) + c.token(m.second)));
  CHECK(c.encode(std::vector<symbol>{1, 2, 1, 2}).size() < 4);
  CHECK(c.decode_reference(c.encode(std::vector<symbol>{1, 2, 3})).value() == std::vector<symbol>{1, 2, 3});
  hf_bpe tiny(hf_bpe_options{2, 2, 10000, true});
  CHECK_THROWS_WITH_AS(tiny.fit({{0, 5}}, codec_fit_context{}), doctest::Contains("vocab_size is 2"), invalid_input);
  CHECK_THROWS_WITH_AS(tiny.fit({}, codec_fit_context{}), doctest::Contains("no symbols"), invalid_input);
}

TEST_CASE("hf_bpe: to_json / from_json round-trips the model and its flags") {
  auto c = small_codec();
  c.set_min_token(-354);
  c.set_flags(hf_bpe_flags{false, true});
  const auto back = hf_bpe::from_json(c.to_json());
  CHECK(back.to_json() == c.to_json());
  CHECK(back.encode(syms(U"abc")) == c.encode(syms(U"abc")));
  CHECK(back.flags().clean_up_tokenization_spaces);
  json bad = c.to_json();
  bad["merges"][0] = json::array({0, 99});
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad), doctest::Contains("merges[0] names id 99"), format_error);
}

// Fuzz finding F4: j.at("options") let nlohmann's json::out_of_range escape instead of a format_error.
TEST_CASE("hf_bpe: a missing or ill-typed options field is a format_error naming it") {
  const json good = small_codec().to_json();
  json bad = good;
  bad.erase("options");
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad), "hf_bpe::from_json: field 'options' is missing", format_error);
  bad["options"] = 3;
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad), "hf_bpe::from_json: field 'options' is number, expected an object",
                       format_error);
  bad = good;
  bad["options"].erase("min_frequency");
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad), "hf_bpe::from_json: options: field 'min_frequency' is missing",
                       format_error);
  bad = good;
  bad["options"]["full_alphabet"] = "yes";
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad),
                       doctest::Contains("hf_bpe::from_json: options: field 'full_alphabet' has the wrong type"),
                       format_error);
  bad = good;
  bad["options"]["vocab_size"] = 2.5;
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(bad), doctest::Contains("field 'vocab_size' is 2.5, expected an integer"),
                       format_error);

  // The saved fuzz input (a checksum-fixed acttok file, after one leading fuzzer byte): its codec has no options.
  std::ifstream in(std::string(ACTTOK_FIXTURE_DIR) +
                       "/../fuzz/regressions/fuzz_tokenizer_load/hf_bpe_missing_options_escapes_as_json_out_of_range",
                   std::ios::binary);
  REQUIRE(in);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const json file = json::parse(bytes.substr(1));
  CHECK_THROWS_WITH_AS((void)hf_bpe::from_json(file.at("tokenizer").at("codec")),
                       "hf_bpe::from_json: field 'options' is missing", format_error);
}

TEST_CASE("hf_bpe: clean_up_tokenization_spaces applies transformers' replacements on decode") {
  hf_bpe c(0, {{"a", 0}, {"\xC4\xA0", 1}, {".", 2}, {"'", 3}, {"s", 4}}, {}, hf_bpe_flags{false, true});
  CHECK(c.try_decode(std::vector<token_id>{0, 1, 2, 1, 3, 4}).value() == syms(U"a.'s"));
}

TEST_CASE("hf_bpe: malformed vocabularies and merges are format_errors naming the entry") {
  CHECK_THROWS_WITH_AS(hf_bpe(0, {{"a", 0}}, {{"a", "b"}}), doctest::Contains("merges[0]: right token 'b'"),
                       format_error);
  CHECK_THROWS_WITH_AS(hf_bpe(0, {{"a", 0}, {"b", 1}}, {{"a", "b"}}),
                       doctest::Contains("merged token 'ab' is not in the vocab"), format_error);
  CHECK_THROWS_WITH_AS(hf_bpe(0, {{"a", 0}, {"b", 0}}, {}), doctest::Contains("expected unique ids"), format_error);
  CHECK_THROWS_WITH_AS(hf_bpe(0, {{"a", -1}}, {}), doctest::Contains("is negative"), format_error);
}

TEST_CASE("hf_bpe: the per-thread piece cache never changes what a codec encodes") {
  // merges give a + bc for "abc"; with ignore_merges the piece is its own vocab entry
  hf_bpe c(0, {{"a", 0}, {"b", 1}, {"c", 2}, {"ab", 3}, {"bc", 4}, {"abc", 5}, {"\xC4\x80", 6}}, {{"b", "c"}});
  const auto text = syms(U"abc abc bcbc\x01\x01");  // pieces "abc", " abc" (Ġ skipped), " bcbc", "\x01\x01"
  const std::vector<token_id> merged{0, 4, 0, 4, 4, 4};
  CHECK(c.encode(text) == merged);
  CHECK(c.encode(text) == merged);  // the pieces come from the cache now
  hf_bpe_flags whole = c.flags();
  whole.ignore_merges = true;
  hf_bpe copy = c;  // shares the cached pieces until its state changes
  copy.set_flags(whole);
  CHECK(copy.encode(text) == std::vector<token_id>{5, 0, 4, 4, 4});  // "Ġabc" is no vocab entry
  CHECK(c.encode(text) == merged);
  hf_bpe_flags strict = c.flags();
  strict.unknown_chars = hf_unknown_chars::error;  // 'Ġ' (the space) is not in the vocab
  hf_bpe refusing = c;
  refusing.set_flags(strict);
  for (int i = 0; i < 2; ++i) CHECK_THROWS_AS((void)refusing.encode(text), invalid_input);
  // moving keeps the encoding; a codec assigned another's state encodes as that one
  hf_bpe moved = std::move(copy);
  CHECK(moved.encode(text) == std::vector<token_id>{5, 0, 4, 4, 4});
  copy = c;
  CHECK(copy.encode(text) == merged);
  // more codecs than a thread keeps caches for, used in turn: each encodes as it did alone
  std::vector<hf_bpe> many(6, c);
  std::vector<std::vector<token_id>> alone;
  for (std::size_t i = 0; i < many.size(); ++i) {
    hf_bpe_flags f = c.flags();
    f.ignore_merges = i % 2 == 1;
    many[i].set_flags(f);
    alone.push_back(many[i].encode(text));
  }
  for (int round = 0; round < 3; ++round)
    for (std::size_t i = 0; i < many.size(); ++i) CHECK(many[i].encode(text) == alone[i]);
}
