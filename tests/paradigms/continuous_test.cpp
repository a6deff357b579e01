// SPDX-License-Identifier: Apache-2.0
// Continuous policies: identity_quantizer, standardize (Fourier flow-matching targets) and the passthrough codec.
#include <doctest/doctest.h>

#include "acttok/codec/passthrough.hpp"
#include "acttok/quantize/identity.hpp"
#include "acttok/quantize/standardize.hpp"

#include <limits>
#include <random>
#include <vector>

using acttok::matrix_d;
using acttok::matrix_f;

namespace {
std::vector<matrix_d> random_coefficients(int count, int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<matrix_d> out;
  for (int i = 0; i < count; ++i) {
    matrix_d m(rows, cols);
    // Scale falls with the row like DCT coefficients of smooth actions; column 1 of row 2 is constant.
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) m(r, c) = (r == 2 && c == 1) ? 0.25 : 3.0 + n(rng) * 10.0 / (1.0 + r * r);
    out.push_back(m);
  }
  return out;
}
}  // namespace

TEST_CASE("standardize: per-coefficient mean 0 and std 1 on the fitted data, exact round trip") {
  const auto data = random_coefficients(200, 5, 3, 11);
  acttok::standardize s;
  s.fit(data);
  REQUIRE(s.fitted());
  matrix_d sum = matrix_d::Zero(5, 3);
  matrix_d sq = matrix_d::Zero(5, 3);
  for (const auto& m : data) {
    const matrix_d z = s.quantize(m);
    sum += z;
    sq += z.cwiseAbs2();
    CHECK((s.dequantize(z) - m).cwiseAbs().maxCoeff() < 1e-12);
  }
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 3; ++c) {
      CAPTURE(r);
      CAPTURE(c);
      CHECK(sum(r, c) / 200.0 == doctest::Approx(0.0).epsilon(1e-12).scale(1.0));
      if (r == 2 && c == 1) {
        CHECK(s.stddev()(r, c) == 1.0);  // constant coefficient: σ = 1, only centred
        CHECK(s.mean()(r, c) == 0.25);
        CHECK(sq(r, c) == 0.0);
      } else {
        CHECK(sq(r, c) / 200.0 == doctest::Approx(1.0).epsilon(1e-12));
      }
    }
  // float input is standardized from its widened value.
  const matrix_f f = data[0].cast<float>();
  CHECK((s.quantize(f) - s.quantize(matrix_d(f.cast<double>()))).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("standardize: shape and value errors, save/load round trip") {
  const auto data = random_coefficients(20, 4, 2, 3);
  acttok::standardize s;
  CHECK_THROWS_WITH_AS((void)s.quantize(data[0]), doctest::Contains("standardize::quantize: not fitted"),
                       acttok::invalid_input);
  s.fit(data);
  CHECK_THROWS_WITH_AS((void)s.quantize(matrix_d::Zero(3, 2)),
                       doctest::Contains("coefficients are 3x2 but the fitted shape is 4x2"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)s.dequantize(matrix_d::Zero(4, 3)),
                       doctest::Contains("standardize::dequantize: symbols are 4x3"), acttok::decode_error);
  matrix_d bad = data[0];
  bad(3, 1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS((void)s.quantize(bad), doctest::Contains("value inf at row 3, column 1 is not finite"),
                       acttok::invalid_input);
  std::vector<matrix_d> mixed{data[0], matrix_d::Zero(4, 3)};
  acttok::standardize t;
  CHECK_THROWS_WITH_AS(t.fit(mixed), doctest::Contains("matrix 1 is 4x3 but matrix 0 is 4x2"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(t.fit({}), doctest::Contains("no coefficient matrices"), acttok::invalid_input);
  std::vector<matrix_d> with_nan{data[0], data[1]};
  with_nan[1](2, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(t.fit(with_nan),
                       doctest::Contains("standardize::fit: value nan at matrix 1, row 2, column 0 is not finite"),
                       acttok::invalid_input);

  const auto loaded = acttok::standardize::from_json(acttok::json::parse(s.to_json().dump()));
  CHECK(loaded.mean() == s.mean());      // bit-exact doubles
  CHECK(loaded.stddev() == s.stddev());
  CHECK(loaded.quantize(data[5]) == s.quantize(data[5]));
  auto j = s.to_json();
  j["std"][3] = 0.0;
  CHECK_THROWS_WITH_AS((void)acttok::standardize::from_json(j), doctest::Contains("must be finite with std > 0"),
                       acttok::format_error);
  j = s.to_json();
  j["rows"] = 5;
  CHECK_THROWS_WITH_AS((void)acttok::standardize::from_json(j), doctest::Contains("do not match 'mean' (8 values)"),
                       acttok::format_error);
  // An unfitted standardizer saves and loads as unfitted.
  CHECK_FALSE(acttok::standardize::from_json(acttok::standardize{}.to_json()).fitted());
}

TEST_CASE("identity_quantizer and passthrough: values unchanged, non-finite values refused") {
  const acttok::identity_quantizer q;
  matrix_f x(2, 2);
  x << 1.5f, -2.25f, 0.1f, 3.0f;
  const matrix_d s = q.quantize(x);
  CHECK(s == x.cast<double>());
  CHECK(q.dequantize(s) == s);
  CHECK_FALSE(q.alphabet().has_value());
  x(1, 0) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)q.quantize(x), doctest::Contains("identity_quantizer::quantize: value nan at row 1"),
                       acttok::invalid_input);

  const acttok::passthrough c;
  const std::vector<double> v{0.5, -1.0, 1e300};
  CHECK(c.encode(v) == v);
  CHECK(c.decode(v) == v);
  const std::vector<double> bad{0.5, std::numeric_limits<double>::infinity()};
  const auto r = c.try_decode(bad);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason() == "passthrough::decode: value inf at position 1 is not finite");
  CHECK_THROWS_WITH_AS((void)c.decode(bad), doctest::Contains("value inf at position 1"), acttok::decode_error);
  CHECK_THROWS_WITH_AS((void)c.encode(bad), doctest::Contains("passthrough::encode: symbol inf at position 1"),
                       acttok::invalid_input);
  CHECK(acttok::passthrough::from_json(c.to_json()).to_json() == c.to_json());
  CHECK(acttok::identity_quantizer::from_json(q.to_json()).to_json() == q.to_json());
  CHECK_THROWS_WITH_AS((void)acttok::passthrough::from_json(acttok::json{{"kind", "bpe"}}),
                       doctest::Contains("kind is 'bpe', expected 'passthrough'"), acttok::format_error);
}
