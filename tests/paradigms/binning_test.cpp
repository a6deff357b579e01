// SPDX-License-Identifier: Apache-2.0
// uniform_bins and the direct codec against OpenVLA's ActionTokenizer (fixture from the reference formulas).
#include <doctest/doctest.h>

#include "../support/data.hpp"
#include "acttok/codec/direct.hpp"
#include "acttok/quantize/uniform_bins.hpp"

#include <fstream>
#include <vector>

using acttok::direct;
using acttok::matrix_d;
using acttok::matrix_f;
using acttok::matrix_i;
using acttok::symbol;
using acttok::token_id;
using acttok::uniform_bins;

namespace {
acttok::json openvla_fixture() {
  std::ifstream in(acttok::test::fixture("openvla_bins.json"));
  REQUIRE(in.good());
  return acttok::json::parse(in);
}

matrix_d column(const std::vector<double>& v) {
  return Eigen::Map<const matrix_d>(v.data(), static_cast<acttok::index>(v.size()), 1);
}

uniform_bins clipping_bins() {
  uniform_bins::options o;
  o.clip_out_of_range = true;
  return uniform_bins(o);
}
}  // namespace

TEST_CASE("uniform_bins: edges and centers equal numpy's linspace bit for bit") {
  const auto fx = openvla_fixture();
  const uniform_bins q;
  const auto edges = fx["edges"].get<std::vector<double>>();
  const auto centers = fx["centers"].get<std::vector<double>>();
  REQUIRE(q.edges().size() == 256);
  REQUIRE(q.centers().size() == 255);
  CHECK(q.edges() == edges);
  CHECK(q.centers() == centers);
  CHECK(q.alphabet() == acttok::symbol_range{1, 256});
}

TEST_CASE("uniform_bins + direct: OpenVLA symbols, ids and decoded values on edges, ±1 and random values") {
  const auto fx = openvla_fixture();
  const uniform_bins q;
  const direct codec = direct::openvla(fx["vocab_size"].get<std::int64_t>());
  CHECK(codec.first_id() == 31744);
  CHECK(codec.last_id() == 31999);
  CHECK(codec.vocab_size() == 32000);
  for (const char* set : {"in_range", "float32"}) {
    CAPTURE(set);
    std::vector<double> xs;
    std::vector<symbol> want_symbols;
    std::vector<token_id> want_ids;
    std::vector<double> want_values;
    for (const auto& c : fx[set]) {
      xs.push_back(c["x"].get<double>());
      want_symbols.push_back(c["symbol"].get<symbol>());
      want_ids.push_back(c["id"].get<token_id>());
      want_values.push_back(c["decoded"].get<double>());
    }
    REQUIRE(xs.size() > 300);
    // float32 cases go through the float overload (numpy widened the float32 values exactly).
    const matrix_i s = std::string(set) == "float32" ? q.quantize(matrix_f(column(xs).cast<float>()))
                                                      : q.quantize(column(xs));
    const std::vector<symbol> got(s.data(), s.data() + s.size());
    CHECK(got == want_symbols);
    const auto ids = codec.encode(got);
    CHECK(ids == want_ids);
    const auto back = codec.decode(ids);
    CHECK(back == got);
    const matrix_d values = q.dequantize(Eigen::Map<const matrix_i>(back.data(), s.rows(), 1));
    CHECK(std::vector<double>(values.data(), values.data() + values.size()) == want_values);
  }
}

TEST_CASE("uniform_bins: out-of-range values raise by default; clip_out_of_range reproduces OpenVLA's clip") {
  const auto fx = openvla_fixture();
  const uniform_bins strict;
  const uniform_bins clip = clipping_bins();
  const direct codec = direct::openvla();
  for (const auto& c : fx["out_of_range_clipped"]) {
    const double x = c["x"].get<double>();
    CAPTURE(x);
    const matrix_d m = matrix_d::Constant(1, 1, x);
    CHECK_THROWS_WITH_AS((void)strict.quantize(m), doctest::Contains("outside the bin range [-1, 1]"),
                         acttok::invalid_input);
    const matrix_i s = clip.quantize(m);
    CHECK(s(0, 0) == c["symbol"].get<symbol>());
    CHECK(codec.encode(std::vector<symbol>{s(0, 0)})[0] == c["id"].get<token_id>());
  }
  // Non-finite values are refused even when clipping (numpy would bin NaN as 256).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)clip.quantize(matrix_d::Constant(2, 3, nan)),
                       doctest::Contains("value nan at row 0, column 0 is not finite"), acttok::invalid_input);
}

TEST_CASE("direct: OpenVLA decode of any id with the explicit clip equals the reference; strict decode refuses") {
  const auto fx = openvla_fixture();
  const uniform_bins q;
  const direct strict = direct::openvla(32000);
  const direct clip = direct::openvla(32000, 256, true);
  for (const auto& c : fx["decode"]) {
    const token_id id = c["id"].get<token_id>();
    CAPTURE(id);
    const std::vector<token_id> ids{id};
    const auto s = clip.decode(ids);
    CHECK(q.value_of(s[0]) == c["decoded"].get<double>());
    CHECK(strict.decode_reference(ids).value() == s);  // the tokenizer's reference mode
    const auto r = strict.try_decode(ids);
    CHECK(r.has_value() == (id >= 31744 && id <= 31999));
    if (!r) CHECK(r.reason() == "direct::decode: token " + std::to_string(id) +
                                    " at position 0 is outside the action range [31744, 31999]");
  }
  const std::vector<token_id> bad{31800, 31999, 5};
  CHECK_THROWS_WITH_AS((void)strict.decode(bad), doctest::Contains("token 5 at position 2 is outside the action range"),
                       acttok::decode_error);
}

TEST_CASE("direct: offset mapping, fitted from the quantizer's alphabet or from the data") {
  direct d(direct::options{direct::mapping::offset, 100, 0, false, std::nullopt});
  CHECK_THROWS_WITH_AS((void)d.encode(std::vector<symbol>{1}), doctest::Contains("direct::encode: not fitted"),
                       acttok::invalid_input);
  CHECK_FALSE(d.try_decode(std::vector<token_id>{100}).has_value());
  d.fit({}, acttok::codec_fit_context{1, acttok::symbol_range{-3, 4}, 1});
  CHECK(d.first_id() == 100);
  CHECK(d.last_id() == 107);
  CHECK(d.vocab_size() == 108);
  const std::vector<symbol> s{-3, 0, 4, 4, -1};
  const auto ids = d.encode(s);
  CHECK(ids == std::vector<token_id>{100, 103, 107, 107, 102});
  CHECK(d.decode(ids) == s);
  CHECK_THROWS_WITH_AS((void)d.encode(std::vector<symbol>{0, 5}),
                       doctest::Contains("symbol 5 at position 1 is outside the alphabet [-3, 4]"),
                       acttok::invalid_input);
  CHECK(d.try_decode(std::vector<token_id>{99}).reason() ==
        "direct::decode: token 99 at position 0 is outside the action range [100, 107]");
  // Without a context alphabet, the range comes from the sequences.
  direct e;
  e.fit({{2, 9}, {5, -1}}, {});
  CHECK(e.alphabet() == acttok::symbol_range{-1, 9});
  CHECK(e.encode(std::vector<symbol>{-1, 9}) == std::vector<token_id>{0, 10});
  CHECK_THROWS_WITH_AS(e.fit({}, {}), doctest::Contains("no alphabet"), acttok::invalid_input);
}

TEST_CASE("direct: ids that would leave the int32 range or a too small vocabulary are refused") {
  CHECK_THROWS_WITH_AS((void)direct::openvla(100, 256), doctest::Contains("has 256 symbols but vocab_size is 100"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(direct(direct::options{direct::mapping::offset, -1, 0, false, std::nullopt}),
                       doctest::Contains("offset -1 is negative"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(
      direct(direct::options{direct::mapping::offset, 2147483600, 0, false, acttok::symbol_range{0, 100}}),
      doctest::Contains("exceeds the id limit"), acttok::invalid_input);
  // Clipping accepts the most extreme ids without overflow.
  const direct clip = direct::openvla(32000, 256, true);
  CHECK(clip.decode(std::vector<token_id>{std::numeric_limits<token_id>::min(),
                                          std::numeric_limits<token_id>::max()}) == std::vector<symbol>{256, 1});
}

TEST_CASE("uniform_bins: plain convention (n intervals, symbols 0..n-1) and a range fitted from data") {
  uniform_bins::options o;
  o.lo = 0.0;
  o.hi = 4.0;
  o.bins = 4;
  o.conv = uniform_bins::convention::plain;
  const uniform_bins q(o);
  CHECK(q.alphabet() == acttok::symbol_range{0, 3});
  CHECK(q.edges() == std::vector<double>{0, 1, 2, 3, 4});
  matrix_d x(1, 7);
  x << 0.0, 0.5, 1.0, 2.999, 3.0, 3.5, 4.0;
  const matrix_i s = q.quantize(x);
  CHECK(std::vector<symbol>(s.data(), s.data() + 7) == std::vector<symbol>{0, 0, 1, 2, 3, 3, 3});
  const matrix_d v = q.dequantize(s);
  CHECK(std::vector<double>(v.data(), v.data() + 7) == std::vector<double>{0.5, 0.5, 1.5, 2.5, 3.5, 3.5, 3.5});
  CHECK_THROWS_WITH_AS((void)q.dequantize(matrix_i::Constant(1, 1, 4)),
                       doctest::Contains("symbol 4 at row 0, column 0 is outside the alphabet [0, 3]"),
                       acttok::decode_error);

  o.fit_range = true;
  uniform_bins f(o);
  std::vector<matrix_d> coeffs{matrix_d::Constant(2, 2, -0.25), matrix_d::Constant(1, 3, 1.75)};
  f.fit(coeffs);
  CHECK(f.lo() == -0.25);
  CHECK(f.hi() == 1.75);
  CHECK(f.edges() == std::vector<double>{-0.25, 0.25, 0.75, 1.25, 1.75});
  std::vector<matrix_d> flat{matrix_d::Constant(2, 2, 3.0)};
  CHECK_THROWS_WITH_AS(f.fit(flat), doctest::Contains("all 4 coefficients equal 3"), acttok::invalid_input);
  // Without fit_range, fit leaves the range alone.
  uniform_bins fixed;
  fixed.fit(coeffs);
  CHECK(fixed.lo() == -1.0);
}

TEST_CASE("uniform_bins and direct: save/load round trips give identical encode and decode") {
  uniform_bins::options o;
  o.lo = -0.3;
  o.hi = 0.7000000000000001;
  o.bins = 37;
  o.conv = uniform_bins::convention::plain;
  o.clip_out_of_range = true;
  const uniform_bins q(o);
  const uniform_bins q2 = uniform_bins::from_json(acttok::json::parse(q.to_json().dump()));
  CHECK(q2.to_json() == q.to_json());
  CHECK(q2.edges() == q.edges());
  matrix_d x(2, 3);
  x << -0.3, 0.1, 0.55, 0.7000000000000001, 2.0, -5.0;
  CHECK(q2.quantize(x) == q.quantize(x));

  const direct d = direct::openvla(32064, 256, true);
  const direct d2 = direct::from_json(acttok::json::parse(d.to_json().dump()));
  CHECK(d2.to_json() == d.to_json());
  const std::vector<token_id> ids{31808, 32063, 0};
  CHECK(d2.decode(ids) == d.decode(ids));

  auto bad = q.to_json();
  bad["convention"] = "log";
  CHECK_THROWS_WITH_AS((void)uniform_bins::from_json(bad), doctest::Contains("field 'convention' is 'log'"),
                       acttok::format_error);
  bad = q.to_json();
  bad["hi"] = -1.0;
  CHECK_THROWS_WITH_AS((void)uniform_bins::from_json(bad), doctest::Contains("must be finite with lo < hi"),
                       acttok::format_error);
  bad = q.to_json();
  bad.erase("bins");
  CHECK_THROWS_WITH_AS((void)uniform_bins::from_json(bad), doctest::Contains("field 'bins' is missing"),
                       acttok::format_error);
  auto dbad = d.to_json();
  dbad["alphabet"] = acttok::json::array({1});
  CHECK_THROWS_WITH_AS((void)direct::from_json(dbad), doctest::Contains("expected [lo, hi]"), acttok::format_error);
  dbad = d.to_json();
  dbad["vocab_size"] = 10;
  CHECK_THROWS_WITH_AS((void)direct::from_json(dbad), doctest::Contains("vocab_size is 10"), acttok::format_error);
}
