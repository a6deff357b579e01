// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/metrics/success.hpp against hand-computed values.
#include "acttok/metrics/success.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

TEST_CASE("Wilson intervals match hand-computed values") {
  // 8/10, z = 1.96: z² = 3.8415, denominator 1.38415, center (0.8 + 0.19207)/1.38415 = 0.71674,
  // half width 1.96·sqrt(0.016 + 0.0096037)/1.38415 = 0.22658 → [0.4902, 0.9433].
  const auto a = acttok::wilson_interval(8, 10);
  CHECK(a.lower == doctest::Approx(0.4902).epsilon(1e-4));
  CHECK(a.upper == doctest::Approx(0.9433).epsilon(1e-4));
  // 0/10: lower exactly 0, upper = 2·(z²/20)/1.38415 = 0.2775.
  const auto b = acttok::wilson_interval(0, 10);
  CHECK(b.lower == 0.0);
  CHECK(b.upper == doctest::Approx(0.2775).epsilon(1e-4));
  // n/n mirrors 0/n.
  const auto c = acttok::wilson_interval(10, 10);
  CHECK(c.upper == 1.0);
  CHECK(c.lower == doctest::Approx(1.0 - b.upper));
  // z = 1 (68%) on 1/2: center 0.5, half = sqrt(0.125 + 0.0625)/1.5 = 0.288675.
  const auto d = acttok::wilson_interval(1, 2, 1.0);
  CHECK(d.lower == doctest::Approx(0.5 - std::sqrt(0.1875) / 1.5));
  CHECK(d.upper == doctest::Approx(0.5 + std::sqrt(0.1875) / 1.5));
}

TEST_CASE("Wilson intervals refuse impossible counts") {
  CHECK_THROWS_WITH_AS((void)acttok::wilson_interval(0, 0), doctest::Contains("trials is 0"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::wilson_interval(11, 10), doctest::Contains("successes = 11 exceeds trials = 10"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::wilson_interval(1, 10, -1.0), doctest::Contains("z = -1"), acttok::invalid_input);
}

TEST_CASE("success under L1 thresholds counts timesteps whose L1 error is strictly below tau") {
  // truth = 0, so the errors are the predicted values: per-step L1 0.05, 0.15, 0.35 and 0.3 + 0.3 (== 0.6 exactly).
  acttok::matrix_d predicted(4, 2);
  predicted << 0.02, 0.03, 0.1, 0.05, -0.2, 0.15, 0.3, 0.3;
  const acttok::matrix_d truth = acttok::matrix_d::Zero(4, 2);
  const auto r = acttok::success_under_l1(predicted, truth);
  REQUIRE(r.size() == 6);
  const std::size_t expected[] = {1, 2, 2, 3, 3, 3};  // τ = 0.1 ... 0.6; the 0.6 step fails at τ = 0.6 (not below)
  for (std::size_t k = 0; k < 6; ++k) {
    CAPTURE(k);
    CHECK(r[k].threshold == acttok::default_l1_thresholds[k]);
    CHECK(r[k].successes == expected[k]);
    CHECK(r[k].trials == 4);
    CHECK(r[k].rate == doctest::Approx(static_cast<double>(expected[k]) / 4.0));
    const auto ci = acttok::wilson_interval(expected[k], 4);
    CHECK(r[k].ci.lower == ci.lower);
    CHECK(r[k].ci.upper == ci.upper);
  }
  // Per-dimension mean: 0.025, 0.075, 0.175, 0.3 (== 0.3).
  const auto m = acttok::success_under_l1(predicted, truth, acttok::default_l1_thresholds, acttok::l1_reduction::mean);
  const std::size_t expected_mean[] = {2, 3, 3, 4, 4, 4};
  for (std::size_t k = 0; k < 6; ++k) CHECK(m[k].successes == expected_mean[k]);
}

TEST_CASE("the success accumulator pools timesteps of several chunks and custom thresholds") {
  const std::vector<double> taus{0.5, 1.0};
  acttok::success_accumulator acc(taus);
  acttok::matrix_d a(2, 1), b(1, 1);
  a << 0.4, 0.9;  // errors 0.4 (both), 0.9 (τ = 1 only)
  b << -2.0;      // error 2 (neither)
  acc.add(a, acttok::matrix_d::Zero(2, 1));
  acc.add(b, acttok::matrix_d::Zero(1, 1));
  CHECK(acc.trials() == 3);
  const auto r = acc.result();
  CHECK(r[0].successes == 1);
  CHECK(r[1].successes == 2);
  CHECK(r[1].rate == doctest::Approx(2.0 / 3.0));
}

TEST_CASE("success metrics refuse bad thresholds and mismatched input") {
  const std::vector<double> bad{0.1, -0.2};
  CHECK_THROWS_WITH_AS(acttok::success_accumulator{bad}, doctest::Contains("threshold 1 is -0.2"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::success_accumulator{std::vector<double>{}}, doctest::Contains("no thresholds"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::success_under_l1(acttok::matrix_d::Zero(3, 2), acttok::matrix_d::Zero(3, 7)),
                       doctest::Contains("predicted is 3x2 but truth is 3x7"), acttok::invalid_input);
  acttok::success_accumulator acc;
  CHECK_THROWS_WITH_AS((void)acc.result(), doctest::Contains("no timesteps"), acttok::invalid_input);
  acc.add(acttok::matrix_d::Zero(1, 2), acttok::matrix_d::Zero(1, 2));
  CHECK_THROWS_WITH_AS(acc.add(acttok::matrix_d::Zero(1, 3), acttok::matrix_d::Zero(1, 3)),
                       doctest::Contains("D = 3 but earlier calls had D = 2"), acttok::invalid_input);
  acttok::matrix_d nan = acttok::matrix_d::Zero(1, 2);
  nan(0, 1) = std::nan("");
  CHECK_THROWS_WITH_AS(acc.add(nan, acttok::matrix_d::Zero(1, 2)), doctest::Contains("predicted has nan at (t=0, d=1)"),
                       acttok::invalid_input);
}
