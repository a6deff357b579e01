// SPDX-License-Identifier: Apache-2.0
// Constrained decoding on small hand-made codecs: the codes the mask generates are exactly the codes strict decode
// accepts with the target length (enumerated exhaustively), and the mask agrees with the state's advance.
#include "acttok/codec/constraint/bpe.hpp"
#include "acttok/codec/constraint/direct.hpp"
#include "acttok/codec/constraint/hf_bpe.hpp"
#include "acttok/codec/constraint/residual_vq.hpp"
#include "acttok/runtime/constrained.hpp"
#include "runtime_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

using namespace acttok;
using acttok::test::bool_mask;

namespace {

using code = std::vector<token_id>;

using oracle = std::function<std::optional<std::int64_t>(const code&)>;  // strict decode: symbol count, or none

// Every sequence of at most `max_tokens` ids of [0, v) that the oracle accepts with a count in the target.
std::set<code> valid_codes(std::int64_t v, std::size_t max_tokens, const symbol_target& target, const oracle& decodes) {
  std::set<code> out;
  code c;
  std::function<void()> grow = [&] {
    if (!c.empty()) {
      const auto n = decodes(c);
      if (n && target.contains(*n)) out.insert(c);
    }
    if (c.size() == max_tokens) return;
    for (std::int64_t t = 0; t < v; ++t) {
      c.push_back(token_id(t));
      grow();
      c.pop_back();
    }
  };
  grow();
  return out;
}

// Every code the constraint generates: follow each allowed id, record the code wherever the end is allowed. Checks
// on the way that the three mask forms agree with each other and with try_advance, and that no path dead-ends.
std::set<code> generated_codes(const code_constraint& c) {
  std::set<code> out;
  const std::int64_t v = c.vocab_size();
  code path;
  std::function<void(const constraint_state&)> walk = [&](const constraint_state& st) {
    const bool_mask as_bool(v + 1);
    std::vector<float> as_float(std::size_t(v + 1));
    std::vector<std::uint64_t> bits(std::size_t((v + 1 + 63) / 64));
    const mask_summary m = st.fill(as_bool.span());
    const mask_summary mf = st.fill(std::span<float>(as_float));
    const mask_summary mb = st.fill(std::span<std::uint64_t>(bits));
    REQUIRE((m.allowed > 0 || m.end_allowed));  // never a dead end
    CHECK(mf.allowed == m.allowed);
    CHECK(mb.allowed == m.allowed);
    CHECK(m.end_allowed == st.can_end());
    CHECK(m.complete == st.is_complete());
    CHECK(as_bool[v] == m.end_allowed);
    if (m.end_allowed) out.insert(path);
    for (std::int64_t t = 0; t < v; ++t) {
      const bool allowed = as_bool[t];
      CHECK((as_float[std::size_t(t)] == 0.0f) == allowed);
      CHECK((as_float[std::size_t(t)] == -std::numeric_limits<float>::infinity()) == !allowed);
      CHECK(((bits[std::size_t(t / 64)] >> (t % 64)) & 1U) == std::uint64_t{allowed});
      constraint_state next = st;
      REQUIRE(next.try_advance(token_id(t)) == allowed);
      if (!allowed) {
        CHECK(next.state().tokens == st.state().tokens);  // a refused token leaves the state alone
        continue;
      }
      path.push_back(token_id(t));
      walk(next);
      path.pop_back();
    }
  };
  walk(c.start());
  return out;
}

template <class A>
code_constraint constraint_of(A automaton, symbol_target target) {
  return code_constraint(std::make_shared<const A>(std::move(automaton)), target);
}

std::string utf8(char32_t cp) {
  std::string s;
  hf::append_utf8(cp, s);
  return s;
}
std::string byte_char(std::uint8_t b) { return utf8(hf::byte_to_char(b)); }

}  // namespace

TEST_CASE("bpe constraint: the generated codes are exactly the valid ones, fixed and variable length") {
  // alphabet {-1, 0, 1} (ids 0..2), merges: 3 = 0·1, 4 = 3·2, 5 = 4·4 (6 symbols), 6 = 2·2
  const bpe codec = bpe::from_json(json::parse(R"({"kind": "bpe", "options": {"vocab_size": 8, "min_frequency": 2},
      "alphabet": {"lo": -1, "hi": 1}, "merges": [[0, 1, 3], [3, 2, 4], [4, 4, 5], [2, 2, 6]]})"));
  const oracle decodes = [&](const code& c) -> std::optional<std::int64_t> {
    const auto s = codec.try_decode(c);
    return s ? std::optional(std::int64_t(s.value().size())) : std::nullopt;
  };
  const bpe_automaton a(codec);
  CHECK(a.expansion_length(5) == 6);
  for (const symbol_target target : {symbol_target{2, 2, 2}, symbol_target{2, 1, 3}, symbol_target{3, 2, 2}}) {
    CAPTURE(target.unit);
    CAPTURE(target.min_rows);
    CAPTURE(target.max_rows);
    const auto c = constraint_of(a, target);
    const auto generated = generated_codes(c);
    CHECK(generated == valid_codes(7, std::size_t(target.max_symbols()), target, decodes));
    CHECK(!generated.empty());
    for (const code& g : generated) CHECK(c.can_end(g));
  }
  // {5} is 6 symbols: whole for 3 rows of D = 2, and then nothing may follow
  const auto c = constraint_of(a, symbol_target{2, 1, 3});
  CHECK(c.is_complete(code{5}));
  CHECK_FALSE(c.is_complete(code{3}));  // 2 symbols: may end (1 row) but may also go on
  CHECK(c.can_end(code{3}));
  CHECK_THROWS_WITH_AS((void)c.is_complete(code{5, 0}),
                       doctest::Contains("token 0 at position 1 is not allowed: token 0 expands to 1 symbols, but 6 "
                                         "are decoded and the chunk holds at most 6"),
                       decode_error);
  CHECK_THROWS_WITH_AS((void)c.can_end(code{9}), doctest::Contains("token 9 is outside the vocabulary [0, 7)"),
                       decode_error);
}

TEST_CASE("direct constraint: only ids whose symbol the quantizer accepts, one per symbol") {
  direct::options o;
  o.offset = 2;
  o.alphabet = symbol_range{0, 3};  // ids 2..5
  const direct codec(o);
  const symbol_range quantizer{1, 3};  // e.g. OpenVLA's bins start at 1: id 2 (symbol 0) never decodes
  const direct_automaton a(codec, quantizer);
  CHECK(a.valid_ids() == id_range{3, 6});
  const oracle decodes = [&](const code& c) -> std::optional<std::int64_t> {
    const auto s = codec.try_decode(c);
    if (!s) return std::nullopt;
    for (const symbol v : s.value())
      if (!quantizer.contains(v)) return std::nullopt;
    return std::int64_t(s.value().size());
  };
  const symbol_target target{1, 3, 3};
  const auto c = constraint_of(a, target);
  const auto generated = generated_codes(c);
  CHECK(generated.size() == 27);
  CHECK(generated == valid_codes(6, 3, target, decodes));
  CHECK(c.terminator() == 6);
  std::vector<float> wrong(4);
  CHECK_THROWS_WITH_AS((void)c.allowed_next(code{}, std::span<float>(wrong)),
                       doctest::Contains("the mask has 4 entries, expected 6 (the vocabulary) or 7 (and the end)"),
                       invalid_input);
}

TEST_CASE("residual_vq constraint: L tokens, each from its layer's ids, shared or per layer, either mapping") {
  std::vector<std::vector<double>> data;
  for (int i = 0; i < 24; ++i) data.push_back({std::sin(i * 0.7), std::cos(i * 1.3), 0.1 * i - 1.0, 0.5});
  for (const auto ids : {residual_vq::id_convention::per_layer, residual_vq::id_convention::shared}) {
    for (const auto map : {id_mapping::offset, id_mapping::from_end}) {
      residual_vq::options o;
      o.layers = 2;
      o.codes = 3;
      o.ids = ids;
      o.map = map;
      o.offset = 1;
      o.vocab_size = 10;
      residual_vq codec(o);
      codec.fit(data);
      const residual_vq_automaton a(codec);
      const oracle decodes = [&](const code& c) -> std::optional<std::int64_t> {
        const auto s = codec.try_decode(c);
        return s ? std::optional(std::int64_t(s.value().size())) : std::nullopt;
      };
      const symbol_target target{2, 2, 2};  // 4 values: D = 2, 2 rows
      const auto c = constraint_of(a, target);
      const auto generated = generated_codes(c);
      CHECK(generated.size() == 9);
      CHECK(generated == valid_codes(codec.vocab_size(), 3, target, decodes));
      CHECK(c.valid_ids().size() == (ids == residual_vq::id_convention::per_layer ? 6 : 3));
      CHECK_THROWS_WITH_AS((void)constraint_of(a, symbol_target{3, 2, 2}),
                           doctest::Contains("every code of this residual VQ decodes to 4 values, which is not a "
                                             "chunk of 2 rows of D = 3"),
                           invalid_input);
    }
  }
}

namespace {
// A hand-made byte-level vocabulary: the single bytes `bytes` (byte-level chars), ASCII 'A', '€' (not byte-level:
// its own UTF-8, one code point), and the merges "Ã©" (C3 A9, the whole 'é') and "A€" (two code points).
hf_bpe byte_vocabulary(std::initializer_list<std::uint8_t> bytes) {
  std::vector<std::pair<std::string, token_id>> vocab;
  vocab.emplace_back("A", 0);
  for (const std::uint8_t b : bytes) vocab.emplace_back(byte_char(b), token_id(vocab.size()));
  vocab.emplace_back(utf8(U'\u20AC'), token_id(vocab.size()));
  vocab.emplace_back(byte_char(0xC3) + byte_char(0xA9), token_id(vocab.size()));
  std::string a_euro = "A";
  a_euro += utf8(U'\u20AC');  // append, not "A" + …: GCC 12 warns falsely (-Wrestrict) on that operator+
  vocab.emplace_back(a_euro, token_id(vocab.size()));
  return hf_bpe(0, vocab, {{byte_char(0xC3), byte_char(0xA9)}, {"A", utf8(U'\u20AC')}});
}
}  // namespace

TEST_CASE("hf_bpe constraint: UTF-8 split across tokens, overlong and surrogate bytes, code point counts") {
  // lead bytes C3, E0, ED, F0, F4; continuation bytes 80, 8F, 90, 9F, A0, A9, BF; C0 and FF are never valid
  const hf_bpe codec = byte_vocabulary({0xC3, 0xE0, 0xED, 0xF0, 0xF4, 0x80, 0x8F, 0x90, 0x9F, 0xA0, 0xA9, 0xBF, 0xC0,
                                        0xFF});
  const std::int64_t v = codec.vocab_size();
  REQUIRE(v == 18);  // 0 'A', 1 C3, 2 E0, 3 ED, 4 F0, 5 F4, 6 80, 7 8F, 8 90, 9 9F, 10 A0, 11 A9, 12 BF, 13 C0,
                     // 14 FF, 15 '€', 16 "Ã©", 17 "A€"
  const oracle decodes = [&](const code& c) -> std::optional<std::int64_t> {
    const auto s = codec.try_decode(c);
    return s ? std::optional(std::int64_t(s.value().size())) : std::nullopt;
  };
  const hf_bpe_automaton a(codec);
  const symbol_target one_point{1, 1, 1};
  const auto one = constraint_of(a, one_point);
  const auto generated = generated_codes(one);
  CHECK(generated == valid_codes(v, 4, one_point, decodes));  // one code point is at most 4 bytes, 4 tokens
  // 1 + 1 + 1 ('A', '€', "Ã©") + C3·7 + E0·3·7 + ED·4·7 + F0·5·7·7 + F4·2·7·7
  CHECK(generated.size() == 3 + 7 + 21 + 28 + 245 + 98);

  const bool_mask mask(v);
  const std::span<bool> as_bool = mask.span();
  CHECK(one.allowed_next(code{2}, as_bool).allowed == 3);  // after E0 only A0..BF (no overlong form): A0, A9, BF
  CHECK(one.allowed_next(code{5}, as_bool).allowed == 2);  // after F4 only 80..8F (nothing past U+10FFFF)
  CHECK_THROWS_WITH_AS((void)one.is_complete(code{3, 10}),  // ED A0: a surrogate
                       doctest::Contains("token 10 at position 1 is not allowed: token 10 is unused, or its bytes "
                                         "cannot follow the 0 code points so far as valid UTF-8 (inside a character)"),
                       decode_error);
  CHECK(one.is_complete(code{16}));   // "Ã©"
  CHECK_FALSE(one.can_end(code{1}));  // a lone lead byte
  CHECK_THROWS_WITH_AS((void)one.can_end(code{17}), doctest::Contains("token 17 leaves no way to end on a whole chunk"),
                       decode_error);  // "A€" is two code points
}

TEST_CASE("hf_bpe constraint: two code points, fixed and variable length, against every code of up to 4 tokens") {
  const hf_bpe codec = byte_vocabulary({0xC3, 0xE0, 0xED, 0x80, 0xA0, 0xA9, 0xBF});
  const std::int64_t v = codec.vocab_size();
  const oracle decodes = [&](const code& c) -> std::optional<std::int64_t> {
    const auto s = codec.try_decode(c);
    return s ? std::optional(std::int64_t(s.value().size())) : std::nullopt;
  };
  const hf_bpe_automaton a(codec);
  for (const symbol_target target : {symbol_target{2, 1, 1}, symbol_target{1, 1, 2}}) {
    CAPTURE(target.unit);
    const auto generated = generated_codes(constraint_of(a, target));
    std::set<code> short_ones;
    for (const code& g : generated) {
      CHECK(decodes(g).has_value());
      if (g.size() <= 4) short_ones.insert(g);
    }
    CHECK(short_ones == valid_codes(v, 4, target, decodes));
  }
}

TEST_CASE("hf_bpe constraint: a vocabulary of two-code-point tokens only allows even counts") {
  const hf_bpe codec(0, {{"AA", 0}, {"BB", 1}}, {});
  const hf_bpe_automaton a(codec);
  CHECK(generated_codes(constraint_of(a, symbol_target{4, 1, 1})).size() == 4);
  CHECK_THROWS_WITH_AS((void)constraint_of(a, symbol_target{3, 1, 1}),
                       doctest::Contains("no code of this vocabulary decodes to 3 symbols in rows of D = 3"),
                       invalid_input);
  // the completions alternate forever, so the table stops at its bound and longer chunks are refused
  CHECK_THROWS_WITH_AS((void)constraint_of(a, symbol_target{2, 10000, 10000}),
                       doctest::Contains("do not settle within 16384 code points"), invalid_input);
}
