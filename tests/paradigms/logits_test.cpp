// SPDX-License-Identifier: Apache-2.0
// Decoding logits over action bins: argmax and the logit-weighted expectation (continuous-action-heads §3.2.3).
#include <doctest/doctest.h>

#include "acttok/codec/logits.hpp"

#include <cmath>
#include <limits>
#include <vector>

using acttok::matrix_d;
using acttok::matrix_f;

TEST_CASE("logit_expectation: hand-computed softmax-weighted means") {
  // Row 0: logits (0, ln 2, ln 3) → p = (1, 2, 3)/6; values (-1, 0, 2) → (-1 + 0 + 6)/6 = 5/6.
  // Row 1: equal logits → the plain mean of the values, 1/3.
  // Row 2: huge logits must not overflow (shifted softmax): 1000 vs 1000 - ln 3 → p = (3/4, 1/4, 0-ish).
  matrix_d z(3, 3);
  z << 0.0, std::log(2.0), std::log(3.0), 7.0, 7.0, 7.0, 1000.0, 1000.0 - std::log(3.0), -1000.0;
  const std::vector<double> values{-1.0, 0.0, 2.0};
  const auto e = acttok::logit_expectation(z, values);
  REQUIRE(e.size() == 3);
  CHECK(e[0] == doctest::Approx(5.0 / 6.0).epsilon(1e-14));
  CHECK(e[1] == doctest::Approx(1.0 / 3.0).epsilon(1e-14));
  CHECK(e[2] == doctest::Approx(-0.75).epsilon(1e-14));
  // Temperature 2 on row 0: p ∝ (1, √2, √3).
  const double s2 = std::sqrt(2.0);
  const double s3 = std::sqrt(3.0);
  const auto t2 = acttok::logit_expectation(z, values, 2.0);
  CHECK(t2[0] == doctest::Approx((-1.0 + 2.0 * s3) / (1.0 + s2 + s3)).epsilon(1e-14));
  // A small temperature approaches argmax decoding.
  const auto cold = acttok::logit_expectation(z, values, 1e-3);
  CHECK(cold[0] == doctest::Approx(2.0).epsilon(1e-12));
  // float logits give the same result (computed in double).
  const matrix_f zf = z.topRows(2).cast<float>();
  const auto ef = acttok::logit_expectation(zf, values);
  CHECK(ef[1] == doctest::Approx(1.0 / 3.0).epsilon(1e-14));
}

TEST_CASE("logit_expectation: bin values near the double range give a finite mean inside it") {
  // Σ w·v overflows for values near ±DBL_MAX (a fuzz regression input too); the mean of finite values is finite and within them.
  constexpr double big = std::numeric_limits<double>::max();
  const std::vector<double> values = {-big, -big, 1.0};
  const matrix_d logits = matrix_d::Zero(1, 3);  // equal weights
  const double mean = acttok::logit_expectation(logits, values).front();
  REQUIRE(std::isfinite(mean));
  CHECK(mean == doctest::Approx(-2.0 / 3.0 * big).epsilon(1e-12));
  const std::vector<double> huge = {-big, 2.8e200, -big, -big};
  matrix_d peaked(1, 4);
  peaked << 0.0, 5.0, 0.0, 0.0;
  const double m = acttok::logit_expectation(peaked, huge).front();
  CHECK(std::isfinite(m));
  CHECK(m >= -big);
  CHECK(m <= 2.8e200);
}

TEST_CASE("logit_argmax: the largest logit, ties to the lowest column") {
  matrix_d z(3, 4);
  z << 0.1, 0.5, 0.2, 0.5, -3.0, -2.0, -1.0, -4.0, 2.0, 2.0, 2.0, 2.0;
  CHECK(acttok::logit_argmax(z) == std::vector<acttok::index>{1, 2, 0});
  const matrix_f zf = z.cast<float>();
  CHECK(acttok::logit_argmax(zf) == std::vector<acttok::index>{1, 2, 0});
}

TEST_CASE("bin_values: OpenVLA columns in symbol order and in id order") {
  const acttok::uniform_bins q;
  const auto by_symbol = acttok::bin_values(q);
  REQUIRE(by_symbol.size() == 256);
  CHECK(by_symbol.front() == q.centers().front());
  CHECK(by_symbol[254] == q.centers().back());
  CHECK(by_symbol[255] == q.centers().back());  // symbols 255 and 256 share the last center
  const auto codec = acttok::direct::openvla(32000);
  const auto by_id = acttok::bin_values(q, codec);
  REQUIRE(by_id.size() == 256);
  // Column 0 is id 31744 = symbol 256; column 255 is id 31999 = symbol 1.
  for (std::size_t j = 0; j < 256; ++j) CHECK(by_id[j] == by_symbol[255 - j]);
  // A one-hot row in id order decodes to the value of that id's bin.
  matrix_d z = matrix_d::Constant(1, 256, -50.0);
  z(0, 200) = 50.0;  // id 31944 → symbol 56 → center 55
  const auto e = acttok::logit_expectation(z, by_id);
  CHECK(e[0] == doctest::Approx(q.centers()[55]).epsilon(1e-12));
  CHECK(acttok::logit_argmax(z)[0] == 200);
  CHECK_THROWS_WITH_AS((void)acttok::bin_values(q, acttok::direct{}), doctest::Contains("not fitted"),
                       acttok::invalid_input);
}

TEST_CASE("logit decoding: errors name the value, position and expectation") {
  const std::vector<double> values{0.0, 1.0};
  matrix_d z = matrix_d::Zero(2, 2);
  CHECK_THROWS_WITH_AS((void)acttok::logit_expectation(z, values, 0.0),
                       doctest::Contains("logit_expectation: temperature 0 must be finite and > 0"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::logit_expectation(z, values, -1.0), doctest::Contains("temperature -1"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::logit_expectation(z, std::vector<double>{1.0, 2.0, 3.0}),
                       doctest::Contains("logits have 2 columns but there are 3 bin values"), acttok::invalid_input);
  z(1, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)acttok::logit_expectation(z, values),
                       doctest::Contains("logit nan at position 1, bin 0 is not finite"), acttok::invalid_input);
  z(1, 0) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS((void)acttok::logit_argmax(z), doctest::Contains("logit_argmax: logit inf at position 1, bin 0"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::logit_argmax(matrix_d(3, 0)), doctest::Contains("0 columns"),
                       acttok::invalid_input);
}
