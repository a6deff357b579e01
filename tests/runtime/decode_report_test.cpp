// SPDX-License-Identifier: Apache-2.0
// Decode recovery chosen by name: what strict, reference, relaxed and hold hand back for good and bad codes, and the
// report (outcome, reason code, symbols found and expected) each gives.
#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"
#include "runtime_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace acttok;
using acttok::test::small_data;

namespace {

const fast& fitted_fast() {
  static const fast tok = [] {
    fast t = make_fast({.horizon = 4, .vocab_size = 128});
    t.fit(small_data(), {.threads = 1});
    return t;
  }();
  return tok;
}

decode_options with(decode_mode mode, std::vector<double> hold = {}) {
  decode_options o;
  o.horizon = 4;
  o.mode = mode;
  o.hold_action = std::move(hold);
  return o;
}

const decode_mode all_modes[] = {decode_mode::strict, decode_mode::reference, decode_mode::relaxed,
                                 decode_mode::hold};
const std::vector<double> last_good{0.25, -0.5, 1.0};

}  // namespace

TEST_CASE("decode report: a good code decodes exactly in every mode, with its counts") {
  const fast& tok = fitted_fast();
  const matrix_d chunk = tok.chunk(small_data()[1]).front();
  const auto code = tok.encode(chunk);
  const matrix_d expected = tok.decode(code, {.horizon = 4});
  for (const decode_mode mode : all_modes) {
    CAPTURE(static_cast<int>(mode));
    const decoded d = tok.decode_with_report(code, with(mode, last_good));
    REQUIRE(d.actions);
    CHECK(d.actions.value() == expected);
    CHECK(d.report.outcome == decode_outcome::exact);
    CHECK(d.report.reason == decode_reason::none);
    CHECK(d.report.message.empty());
    CHECK(d.report.code_length == code.size());
    CHECK(d.report.symbols_found == 12);
    CHECK(d.report.symbols_expected == 12);
  }
  // strict without a horizon: a full DCT code fixes its own length, so no count is expected beyond D's multiples
  const decoded free_length = tok.decode_with_report(code);
  CHECK(free_length.report.symbols_expected == 0);
  CHECK(free_length.report.symbols_found == 12);
}

TEST_CASE("decode report: a short code fails, gives zeros, is padded, or holds the last good action") {
  const fast& tok = fitted_fast();
  auto code = tok.encode(matrix_d(tok.chunk(small_data()[2]).front()));
  // drop tokens until the code is short of whole rows: 12 symbols expected, fewer found
  std::int64_t found = 12;
  while (found == 12 || found % 3 == 0) {
    code.pop_back();
    found = static_cast<std::int64_t>(tok.codec().try_decode(code).value().size());
  }
  CAPTURE(found);

  const decoded strict = tok.decode_with_report(code, with(decode_mode::strict));
  CHECK_FALSE(strict.actions);
  CHECK(strict.report.outcome == decode_outcome::failed);
  CHECK(strict.report.reason == decode_reason::wrong_length);
  CHECK(strict.report.symbols_found == found);
  CHECK(strict.report.symbols_expected == 12);
  CHECK(strict.report.message == strict.actions.reason());
  CHECK(strict.report.message.find("expected a positive multiple of D = 3") != std::string::npos);

  const decoded zeros = tok.decode_with_report(code, with(decode_mode::reference));
  REQUIRE(zeros.actions);
  CHECK(zeros.report.outcome == decode_outcome::zeros);
  CHECK(zeros.report.reason == decode_reason::wrong_length);
  CHECK(zeros.report.symbols_found == found);
  CHECK(zeros.actions.value() == tok.normalizer().denormalize(matrix_d::Zero(4, 3)));  // the reference's zeros

  const decoded padded = tok.decode_with_report(code, with(decode_mode::relaxed));
  REQUIRE(padded.actions);
  CHECK(padded.report.outcome == decode_outcome::padded);
  CHECK(padded.report.reason == decode_reason::wrong_length);
  CHECK(padded.report.message.find("the code decodes to " + std::to_string(found) +
                                   " symbols, expected 12 (4 rows of D = 3 for horizon 4)") != std::string::npos);
  CHECK(padded.actions.value().rows() == 4);

  const decoded held = tok.decode_with_report(code, with(decode_mode::hold, last_good));
  REQUIRE(held.actions);
  CHECK(held.report.outcome == decode_outcome::held);
  CHECK(held.report.reason == decode_reason::wrong_length);
  CHECK(held.report.symbols_found == found);
  CHECK(held.actions.value().rows() == 4);
  for (acttok::index r = 0; r < 4; ++r)
    CHECK(held.actions.value().row(r) == Eigen::Map<const Eigen::RowVectorXd>(last_good.data(), 3));
  decode_options longer = with(decode_mode::hold, last_good);
  longer.render_length = 9;
  CHECK(tok.decode_with_report(code, longer).actions.value().rows() == 9);
}

TEST_CASE("decode report: a long code is truncated in relaxed mode; an unknown id is invalid_token everywhere") {
  const fast& tok = fitted_fast();
  auto code = tok.encode(matrix_d(tok.chunk(small_data()[3]).front()));
  auto longer = code;
  longer.push_back(0);  // one base symbol too many
  const decoded truncated = tok.decode_with_report(longer, with(decode_mode::relaxed));
  CHECK(truncated.report.outcome == decode_outcome::truncated);
  CHECK(truncated.report.symbols_found == 13);
  CHECK(truncated.actions.value() == tok.decode(code, {.horizon = 4}));  // the extra symbol is dropped

  auto bad = code;
  bad[1] = 9999;
  const decoded strict = tok.decode_with_report(bad, with(decode_mode::strict));
  CHECK(strict.report.outcome == decode_outcome::failed);
  CHECK(strict.report.reason == decode_reason::invalid_token);
  CHECK_FALSE(strict.report.symbols_found.has_value());
  CHECK(strict.report.message == "bpe::decode: token 9999 at position 1 is outside the vocabulary [0, 128)");
  // native BPE has no lenient decode: reference gives zeros, relaxed too (nothing to truncate or pad)
  CHECK(tok.decode_with_report(bad, with(decode_mode::reference)).report.outcome == decode_outcome::zeros);
  const decoded relaxed = tok.decode_with_report(bad, with(decode_mode::relaxed));
  CHECK(relaxed.report.outcome == decode_outcome::zeros);
  CHECK(relaxed.report.reason == decode_reason::invalid_token);
  const decoded held = tok.decode_with_report(bad, with(decode_mode::hold, last_good));
  CHECK(held.report.outcome == decode_outcome::held);
  CHECK(held.report.reason == decode_reason::invalid_token);
}

TEST_CASE("decode report: hold needs the last good action, D finite values") {
  const fast& tok = fitted_fast();
  const auto code = tok.encode(matrix_d(tok.chunk(small_data()[0]).front()));
  CHECK_THROWS_WITH_AS((void)tok.decode_with_report(code, with(decode_mode::hold)),
                       "tokenizer::decode: decode_mode::hold needs decode_options::hold_action, the last good action "
                       "of the previous chunk: it has 0 values, expected D = 3",
                       invalid_input);
  CHECK_THROWS_WITH_AS(
      (void)tok.try_decode(code, with(decode_mode::hold, {0.0, std::numeric_limits<double>::quiet_NaN(), 0.0})),
      "tokenizer::decode: decode_options::hold_action[1] is nan, expected a finite value", invalid_input);
}

TEST_CASE("decode report: clamped ids are repaired (binning), invalid UTF-8 (fast-hf), VQ's token count") {
  binning bins = make_binning({.horizon = 4, .bins = 32});
  bins.fit(small_data(), {.threads = 1});
  std::vector<token_id> code(12, 5);
  code[7] = 40;  // beyond the 32 action ids: OpenVLA's decode clamps it
  const decoded strict = bins.decode_with_report(code, with(decode_mode::strict));
  CHECK(strict.report.reason == decode_reason::invalid_token);
  const decoded repaired = bins.decode_with_report(code, with(decode_mode::reference));
  CHECK(repaired.report.outcome == decode_outcome::repaired);
  CHECK(repaired.report.reason == decode_reason::invalid_token);
  CHECK(repaired.report.symbols_found == 12);
  CHECK(repaired.report.message.find("token 40 at position 7 is outside the action range") != std::string::npos);

  fast_hf hf = make_fast_hf({.horizon = 4, .scale = 200.0, .vocab_size = 800});
  hf.fit(small_data(), {.threads = 1});
  auto hf_code = hf.encode(matrix_d(hf.chunk(small_data()[0]).front()));
  // a token that is one byte past 0x7F (a lead or continuation byte): alone it is not UTF-8
  token_id lone = 0;
  while (lone < hf.vocab_size() && !(hf.codec().has_token(lone) && hf::byte_level_token_bytes(hf.codec().token(lone)).size() == 1 &&
                                     std::uint8_t(hf::byte_level_token_bytes(hf.codec().token(lone))[0]) >= 0x80))
    ++lone;
  REQUIRE(lone < hf.vocab_size());
  hf_code.push_back(lone);
  const decoded broken = hf.decode_with_report(hf_code, with(decode_mode::strict));
  CHECK(broken.report.reason == decode_reason::invalid_utf8);
  CHECK(broken.report.message.find("not valid UTF-8") != std::string::npos);
  const decoded replaced = hf.decode_with_report(hf_code, with(decode_mode::relaxed));
  CHECK(replaced.report.reason == decode_reason::invalid_utf8);
  CHECK(replaced.report.symbols_found == 13);  // U+FFFD in place of the lone byte
  CHECK(replaced.report.outcome == decode_outcome::truncated);

  vq v = make_vq({.horizon = 4, .layers = 3, .codes = 16, .iterations = 5});
  v.fit(small_data(), {.threads = 1});
  const std::vector<token_id> two{1, 17};
  const decoded short_vq = v.decode_with_report(two, with(decode_mode::reference));
  CHECK(short_vq.report.outcome == decode_outcome::zeros);
  CHECK(short_vq.report.reason == decode_reason::wrong_length);
  CHECK(short_vq.report.message == "residual_vq::decode: got 2 tokens but the code has one per layer, 3");
  CHECK(to_string(short_vq.report.reason) == "wrong_length");
  CHECK(to_string(short_vq.report.outcome) == "zeros");
}
