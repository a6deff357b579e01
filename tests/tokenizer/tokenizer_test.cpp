// SPDX-License-Identifier: Apache-2.0
// The tokenizer template with FAST's transform and quantizer and a trivial codec: pipeline, errors, files.
#include <doctest/doctest.h>

#include "../support/int_codec.hpp"
#include "../support/files.hpp"
#include "../support/walks.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/dct.hpp"

#include <filesystem>
#include <fstream>

using tok_t = acttok::tokenizer<acttok::quantile_normalizer, acttok::fixed_chunker, acttok::dct2, acttok::scale_round,
                                acttok::test::offset_codec>;
using acttok::matrix_d;

namespace {
tok_t fitted(int dims = 3) {
  tok_t t(acttok::quantile_normalizer{}, acttok::fixed_chunker{10, 5}, acttok::dct2{}, acttok::scale_round{10.0},
          acttok::test::offset_codec{});
  t.fit(acttok::test::walks(6, 60, dims, 7));
  return t;
}
}  // namespace

TEST_CASE("fit, encode and decode a chunk; the error is bounded by the rounding") {
  const auto data = acttok::test::walks(6, 60, 3, 7);
  const tok_t t = fitted();
  REQUIRE(t.fitted());
  CHECK(t.dims() == 3);
  const auto chunks = t.chunk(data[1]);
  // 60 steps, H = 10, stride 5: starts 0, 5, …, 50 (the one at 50 reaches the end).
  CHECK(chunks.size() == 11);
  for (const auto& c : chunks) {
    const auto code = t.encode(c);
    CHECK(code.size() == 30);
    const matrix_d back = t.decode(code);
    REQUIRE(back.rows() == 10);
    // |rounding error| <= 0.05 per coefficient in normalized space; orthonormal → per sample <= 0.05·sqrt(H).
    const matrix_d nerr = t.normalizer().normalize(back) - t.normalizer().normalize(c);
    CHECK(nerr.cwiseAbs().maxCoeff() <= 0.05 * std::sqrt(10.0) + 1e-9);
  }
}

TEST_CASE("encode in float keeps the pipeline in float and agrees with double away from ties") {
  const auto data = acttok::test::walks(6, 60, 3, 7);
  const tok_t t = fitted();
  const matrix_d c = t.chunk(data[2]).front();
  const auto cd = t.encode(c);
  const auto cf = t.encode(acttok::matrix_f(c.cast<float>()));
  std::size_t differ = 0;
  for (std::size_t i = 0; i < cd.size(); ++i) differ += cd[i] != cf[i] ? 1U : 0U;
  CHECK(differ <= 1);
}

TEST_CASE("chunks past the end repeat the last action") {
  const tok_t t = fitted();
  matrix_d ep(13, 3);
  for (int r = 0; r < 13; ++r) ep.row(r).setConstant(r);
  const auto chunks = t.chunk(ep);
  REQUIRE(chunks.size() == 2);  // starts 0 and 5; the second reaches the end
  CHECK(chunks[1].rows() == 10);
  CHECK(chunks[1](7, 0) == 12.0);
  CHECK(chunks[1](9, 2) == 12.0);
}

TEST_CASE("decode infers H from the symbol count and renders at other lengths") {
  const auto data = acttok::test::walks(6, 60, 3, 7);
  const tok_t t = fitted();
  matrix_d c = data[0].topRows(7);
  const auto code = t.encode(c);
  CHECK(t.decode(code).rows() == 7);
  CHECK(t.decode(code, {.render_length = 14}).rows() == 14);
}

TEST_CASE("bad input gets typed errors naming the value and the range") {
  const tok_t t = fitted();
  matrix_d bad = matrix_d::Zero(10, 3);
  bad(4, 1) = std::nan("");
  CHECK_THROWS_WITH_AS((void)t.encode(bad), doctest::Contains("tokenizer::encode: chunk row 4 dim 1 is nan"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.encode(matrix_d::Zero(10, 4)),
                       "tokenizer::encode: chunk has 4 dimensions, expected 3 (fitted)", acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.encode(matrix_d::Zero(0, 3)), "tokenizer::encode: chunk has 0 rows, expected at least 1",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.encode(matrix_d::Constant(10, 3, 1e6)),
                       doctest::Contains("is outside the fitted alphabet"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)tok_t{}.encode(matrix_d::Zero(10, 3)),
                       "tokenizer::encode: the tokenizer is not fitted (call fit or load first)", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(tok_t{}.fit({}), "tokenizer::fit: the dataset has no episodes, expected at least 1",
                       acttok::invalid_input);
  acttok::dataset<double> ragged{matrix_d::Zero(5, 3), matrix_d::Zero(5, 2)};
  CHECK_THROWS_WITH_AS(tok_t{}.fit(ragged),
                       "tokenizer::fit: episode 1 has 2 dimensions, expected 3 (the first episode's, at least 1)",
                       acttok::invalid_input);
  // A decoded symbol count that is not a multiple of D.
  const std::vector<acttok::token_id> four{0, 0, 0, 0};
  CHECK_THROWS_WITH_AS((void)t.decode(four),
                       "tokenizer::decode: the code decodes to 4 symbols, expected a positive multiple of D = 3 (4 code values)",
                       acttok::decode_error);
  const auto r = t.try_decode(four);
  CHECK_FALSE(r.has_value());
  CHECK(r.reason().find("multiple of D = 3") != std::string::npos);
  const std::vector<acttok::token_id> six{0, 0, 0, 0, 0, 0};
  CHECK_THROWS_WITH_AS((void)t.decode(six, {.horizon = 10}),
                       "tokenizer::decode: the code decodes to 2 coefficient rows (6 symbols), expected 10 for horizon 10",
                       acttok::decode_error);
  const std::vector<acttok::token_id> negative{0, -1, 0};
  CHECK_THROWS_WITH_AS((void)t.decode(negative), "offset_codec::decode: token -1 at position 1", acttok::decode_error);
}

TEST_CASE("reference and relaxed decode modes are explicit and reproduce their references") {
  const tok_t t = fitted();
  const std::vector<acttok::token_id> short_code(6, 3);
  // reference FAST: wrong length → all-zero coefficients → the normalized zero chunk.
  const matrix_d zeros = t.decode(short_code, {.horizon = 10, .mode = acttok::decode_mode::reference});
  CHECK(zeros.rows() == 10);
  CHECK(t.normalizer().normalize(zeros).cwiseAbs().maxCoeff() < 1e-12);
  // relaxed: truncate or zero-pad to H·D; the first two coefficient rows survive.
  const matrix_d relaxed = t.decode(short_code, {.horizon = 10, .mode = acttok::decode_mode::relaxed});
  CHECK(relaxed.rows() == 10);
  CHECK(t.normalizer().normalize(relaxed).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("save and load: identical encodes and decodes, byte-identical files, damage detected") {
  const auto data = acttok::test::walks(6, 60, 3, 7);
  const tok_t t = fitted();
  const acttok::test::scratch_dir scratch("tokenizer_test");
  const auto& dir = scratch.path;
  const auto path = dir / "tok.json";
  t.save(path);
  const tok_t u = tok_t::load(path);
  for (const auto& c : t.chunk(data[3])) {
    CHECK(u.encode(c) == t.encode(c));
    CHECK(u.decode(t.encode(c)) == t.decode(t.encode(c)));
  }
  CHECK(u.to_json().dump() == t.to_json().dump());
  CHECK(fitted().to_json().dump() == t.to_json().dump());  // deterministic fit
  CHECK_FALSE(std::filesystem::exists(dir / "tok.json.partial"));

  // A changed digit: valid JSON, wrong checksum.
  std::string text;
  {
    std::ifstream in(path);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto pos = text.find("\"stride\": 5");
  REQUIRE(pos != std::string::npos);
  std::string flipped = text;
  flipped[pos + 10] = '6';
  std::ofstream(dir / "flipped.json") << flipped;
  CHECK_THROWS_WITH_AS((void)tok_t::load(dir / "flipped.json"), doctest::Contains("checksum mismatch"),
                       acttok::format_error);
  std::ofstream(dir / "truncated.json") << text.substr(0, text.size() / 2);
  CHECK_THROWS_WITH_AS((void)tok_t::load(dir / "truncated.json"), doctest::Contains("is not valid JSON"),
                       acttok::format_error);
  auto j = t.to_json();
  j["version"] = 2;
  CHECK_THROWS_WITH_AS((void)tok_t::from_json(j),
                       "tokenizer::load: version 2 is not supported (this build reads version 1)", acttok::format_error);
  CHECK_THROWS_WITH_AS((void)tok_t::load(dir / "missing.json"), doctest::Contains("cannot open"), acttok::format_error);
}
