// SPDX-License-Identifier: Apache-2.0
// Bad-input table, code side: what decode does with codes that cannot become actions (model output is untrusted).
// try_decode gives the reason, decode throws decode_error with the same text; one TEST_CASE per table row.
#include <doctest/doctest.h>

#include <limits>

#include "acttok/codec/hf/byte_level.hpp"
#include "badinput_support.hpp"

using namespace acttok;
using acttok::test::first_chunk;
using acttok::test::fitted_binning;
using acttok::test::fitted_bspline;
using acttok::test::fitted_fast;
using acttok::test::fitted_fast_hf;
using acttok::test::fitted_fourier_flow;
using acttok::test::fitted_vq;

namespace {

/// decode throws decode_error containing `text`, and try_decode fails with exactly that message.
template <class Tok>
void check_refused(const Tok& tok, const typename Tok::code& code, const std::string& text,
                   const decode_options& opt = {}) {
  CHECK_THROWS_WITH_AS((void)tok.decode(code, opt), doctest::Contains(text.c_str()), decode_error);
  const auto r = tok.try_decode(code, opt);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason().find(text) != std::string::npos);
  try {
    (void)tok.decode(code, opt);
  } catch (const decode_error& e) {
    CHECK(r.reason() == e.what());
  }
}

/// Every byte as a token (the byte-level alphabet, id = byte), so any byte string can be spelled.
hf_bpe byte_alphabet() {
  std::vector<std::pair<std::string, token_id>> vocab;
  for (unsigned b = 0; b < 256; ++b) {
    std::string s;
    hf::append_utf8(hf::byte_to_char(static_cast<std::uint8_t>(b)), s);
    vocab.emplace_back(s, static_cast<token_id>(b));
  }
  return hf_bpe(0, vocab, {});
}

/// A code of `n` single-symbol tokens (ids below the alphabet size are single symbols in both BPE codecs).
std::vector<token_id> singles(std::size_t n, token_id id = 0) { return std::vector<token_id>(n, id); }

}  // namespace

TEST_CASE("bad input: token id outside the vocabulary") {
  const auto v = static_cast<token_id>(fitted_fast().vocab_size());
  auto code = fitted_fast().encode(first_chunk(fitted_fast()));
  code[1] = v;
  check_refused(fitted_fast(), code,
                "bpe::decode: token " + std::to_string(v) + " at position 1 is outside the vocabulary [0, " +
                    std::to_string(v) + ")");

  auto hf = fitted_fast_hf().encode(first_chunk(fitted_fast_hf()));
  hf.back() = 1 << 20;
  check_refused(fitted_fast_hf(), hf,
                "hf_bpe::try_decode: token id 1048576 at position " + std::to_string(hf.size() - 1) +
                    " is outside the vocabulary");

  auto bins = fitted_binning().encode(first_chunk(fitted_binning()));
  bins[0] = 300;
  check_refused(fitted_binning(), bins, "direct::decode: token 300 at position 0 is outside the action range [0, 255]");

  auto vq = fitted_vq().encode(first_chunk(fitted_vq()));
  vq[2] = 5;  // layer 2 owns ids [32, 47] (per-layer ids, 16 codes per layer)
  check_refused(fitted_vq(), vq, "residual_vq::decode: token 5 at position 2 is outside layer 2's range [32, 47]");

  auto bs = fitted_bspline().encode(first_chunk(fitted_bspline()));
  bs[3] = 64;
  check_refused(fitted_bspline(), bs, "direct::decode: token 64 at position 3 is outside the action range [0, 63]");
}

TEST_CASE("bad input: negative token id") {
  auto code = fitted_fast().encode(first_chunk(fitted_fast()));
  code[0] = -1;
  check_refused(fitted_fast(), code, "bpe::decode: token -1 at position 0 is outside the vocabulary");
  auto hf = fitted_fast_hf().encode(first_chunk(fitted_fast_hf()));
  hf[0] = std::numeric_limits<token_id>::min();
  check_refused(fitted_fast_hf(), hf,
                "hf_bpe::try_decode: token id -2147483648 at position 0 is outside the vocabulary");
  // The engine's lenient decode drops unknown ids, but a negative id is still refused (the reference raises
  // OverflowError on it; decode_mode::reference then gives the reference's zeros, by request).
  const auto lenient = fitted_fast_hf().codec().decode_reference(hf);
  REQUIRE_FALSE(lenient.has_value());
  CHECK(
      lenient.reason() ==
      "hf_bpe::decode_reference: token id -2147483648 at position 0 is negative (the reference raises OverflowError)");
  auto bins = fitted_binning().encode(first_chunk(fitted_binning()));
  bins[1] = -7;
  check_refused(fitted_binning(), bins, "direct::decode: token -7 at position 1 is outside the action range");
  auto vq = fitted_vq().encode(first_chunk(fitted_vq()));
  vq[0] = -1;
  check_refused(fitted_vq(), vq, "residual_vq::decode: token -1 at position 0 is outside layer 0's range [0, 15]");
}

TEST_CASE("bad input: symbol count not a multiple of D") {
  check_refused(
      fitted_fast(), singles(4),
      "tokenizer::decode: the code decodes to 4 symbols, expected a positive multiple of D = 3 (4 code values)");
  check_refused(fitted_fast_hf(), singles(5), "the code decodes to 5 symbols, expected a positive multiple of D = 3");
  check_refused(fitted_binning(), binning::code{1, 2, 3, 4},
                "decodes to 4 symbols, expected a positive multiple of D = 3");
  const std::vector<double> reals(7, 0.0);
  check_refused(fitted_fourier_flow(), reals, "decodes to 7 symbols, expected a positive multiple of D = 3");
}

TEST_CASE("bad input: empty code") {
  check_refused(fitted_fast(), {},
                "the code decodes to 0 symbols, expected a positive multiple of D = 3 (0 code values)");
  check_refused(fitted_binning(), {}, "the code decodes to 0 symbols");
  check_refused(fitted_vq(), {}, "residual_vq::decode: got 0 tokens but the code has one per layer, 3");
  check_refused(fitted_fourier_flow(), {}, "the code decodes to 0 symbols");
}

TEST_CASE("bad input: wrong code length for a fixed horizon") {
  // FAST infers H from the code; with an expected horizon a code of another length is refused.
  check_refused(fitted_fast(), singles(12),
                "tokenizer::decode: the code decodes to 4 coefficient rows (12 symbols), expected 8 for horizon 8",
                {.horizon = 8});
  // VQ: one token per layer.
  check_refused(fitted_vq(), {0, 16}, "residual_vq::decode: got 2 tokens but the code has one per layer, 3");
  // binning with H = 2 takes 2·D tokens when the horizon is given.
  check_refused(fitted_binning(), binning::code(9, 10),
                "decodes to 3 coefficient rows (9 symbols), expected 2 for horizon 2", {.horizon = 2});
  // B-splines: a fixed N·D control points per chunk.
  const auto bs = fitted_bspline().encode(first_chunk(fitted_bspline()));
  check_refused(fitted_bspline(), bspline_tokenizer::code(bs.begin(), bs.end() - 3), "expected");
  // Fourier flow: the K kept coefficients per dimension.
  const auto ff = fitted_fourier_flow().encode(first_chunk(fitted_fourier_flow()));
  check_refused(fitted_fourier_flow(), fourier_flow::code(ff.begin(), ff.end() - 3), "expected");
}

TEST_CASE("bad input: non-finite value in a continuous code") {
  auto code = fitted_fourier_flow().encode(first_chunk(fitted_fourier_flow()));
  code[3] = std::numeric_limits<double>::quiet_NaN();
  check_refused(fitted_fourier_flow(), code, "passthrough::decode: value nan at position 3 is not finite");
  code[3] = -std::numeric_limits<double>::infinity();
  check_refused(fitted_fourier_flow(), code, "passthrough::decode: value -inf at position 3 is not finite");
}

TEST_CASE("bad input: finite code values too large to render") {
  // Finite but huge coefficients overflow the inverse DCT / denormalization: refused, never infinite actions.
  auto code = fitted_fourier_flow().encode(first_chunk(fitted_fourier_flow()));
  const auto original = code;
  code[0] = std::numeric_limits<double>::max();
  check_refused(fitted_fourier_flow(), code, "tokenizer::decode: the code renders to a non-finite action (inf at row 0, dim 0)");
  code[0] = -std::numeric_limits<double>::max();
  check_refused(fitted_fourier_flow(), code, "tokenizer::decode: the code renders to a non-finite action (-inf at row 0, dim 0)");
  code = original;
  code[0] = 1e200;  // large but representable: decodes
  CHECK(fitted_fourier_flow().try_decode(code));
}

TEST_CASE("bad input: a code of the wrong kind for the paradigm") {
  auto tok = any_tokenizer::make("fast", {{"horizon", 8}, {"stride", 2}, {"vocab_size", 200}});
  tok.fit(test::training());
  CHECK_THROWS_WITH_AS(
      (void)tok.decode(std::vector<double>{0.0, 1.0, 2.0}),
      "any_tokenizer::decode: a continuous code was given to the fast tokenizer, which expects token ids",
      decode_error);
}

TEST_CASE("bad input: decode options the transform cannot honour") {
  const auto code = fitted_fast().encode(first_chunk(fitted_fast()));
  CHECK_THROWS_WITH_AS((void)fitted_fast().try_decode(code, {.render_length = 0}),
                       doctest::Contains("output length 0, expected at least 1"), invalid_input);
  const auto bins = fitted_binning().encode(first_chunk(fitted_binning()));
  CHECK_THROWS_WITH_AS((void)fitted_binning().try_decode(bins, {.render_length = 5}),
                       doctest::Contains("identity_transform::inverse: output length 5 differs from the 2 rows"),
                       invalid_input);
  check_refused(fitted_fast(), code, "tokenizer::decode: the action dimension is unknown; pass decode_options::dims",
                {.dims = 0});
}

TEST_CASE("bad input: token bytes that are not valid UTF-8 (HF)") {
  // Byte-level tokens can hold any byte, so a model can emit a lead byte without its continuation (or a stray
  // continuation byte). The byte-level alphabet spells every byte string.
  const hf_bpe c = byte_alphabet();
  const token_id lead[] = {0x41, 0xC3, 0x41};  // 'A', a two-byte lead, 'A'
  const auto r = c.try_decode(lead);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason() ==
        "hf_bpe::try_decode: the decoded bytes are not valid UTF-8 at byte offset 1 (byte 0xC3, 3 bytes in all)");
  const token_id stray[] = {0x80};
  CHECK(c.try_decode(stray).reason() ==
        "hf_bpe::try_decode: the decoded bytes are not valid UTF-8 at byte offset 0 (byte 0x80, 1 bytes in all)");
  CHECK_THROWS_WITH_AS((void)c.try_decode(stray).value(), doctest::Contains("not valid UTF-8"), decode_error);
  // The reference mode replaces it like the engine (U+FFFD), which is then a symbol, not an error.
  const auto lossy = c.decode_reference(stray);
  REQUIRE(lossy.has_value());
  CHECK(lossy.value() == std::vector<symbol>{c.min_token() + 0xFFFD});
  // Through a fitted tokenizer: whatever its ids spell, a strict decode succeeds or fails with a named reason.
  const auto& tok = fitted_fast_hf();
  for (token_id id = 0; id < tok.codec().vocab_size(); ++id) {
    const token_id one[] = {id, id, id};
    const auto d = tok.try_decode(one);
    if (!d) CHECK((d.reason().starts_with("hf_bpe::try_decode: ") || d.reason().starts_with("tokenizer::decode: ")));
  }
}

TEST_CASE("bad input: surrogate code points (HF)") {
  const hf_bpe c = byte_alphabet();
  // ED A0 80 is U+D800 in (invalid) UTF-8: a surrogate cannot be decoded.
  const token_id surrogate[] = {0x41, 0xED, 0xA0, 0x80};
  const auto r = c.try_decode(surrogate);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason() ==
        "hf_bpe::try_decode: the decoded bytes are not valid UTF-8 at byte offset 1 (byte 0xED, 4 bytes in all)");
  CHECK_THROWS_WITH_AS((void)c.try_decode(surrogate).value(), doctest::Contains("not valid UTF-8 at byte offset 1"),
                       decode_error);
  // Encoding: a symbol whose offset from min_token is a surrogate cannot become a character.
  const symbol s[] = {65, 0xDFFF};
  CHECK_THROWS_WITH_AS((void)c.encode(s),
                       doctest::Contains("hf_bpe::encode: symbol 57343 at index 1 maps to code point 57343 (symbol - "
                                         "min_token 0), a surrogate in U+D800..U+DFFF"),
                       invalid_input);
}
