// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/metrics/correlation.hpp (and that the umbrella header compiles) against hand-computed values.
#include <doctest/doctest.h>

#include <vector>

#include "acttok/metrics/metrics.hpp"

TEST_CASE("Pearson correlation and the least-squares line match hand-computed values") {
  const std::vector<double> x{1, 2, 3, 4};
  // y = 2x: r = 1, slope 2, intercept 0.
  const std::vector<double> y{2, 4, 6, 8};
  CHECK(acttok::pearson_correlation(x, y) == doctest::Approx(1.0));
  const auto f = acttok::least_squares_line(x, y);
  CHECK(f.slope == doctest::Approx(2.0));
  CHECK(f.intercept == doctest::Approx(0.0));
  // y = 1, 3, 2, 4: deviations dx = −1.5, −0.5, 0.5, 1.5 and dy = −1.5, 0.5, −0.5, 1.5
  //   Σdxdy = 2.25 − 0.25 − 0.25 + 2.25 = 4, Σdx² = Σdy² = 5 → r = 0.8, slope 0.8, intercept 2.5 − 2 = 0.5.
  const std::vector<double> z{1, 3, 2, 4};
  CHECK(acttok::pearson_correlation(x, z) == doctest::Approx(0.8));
  const auto g = acttok::least_squares_line(x, z);
  CHECK(g.slope == doctest::Approx(0.8));
  CHECK(g.intercept == doctest::Approx(0.5));
  const std::vector<double> down{8, 6, 4, 2};
  CHECK(acttok::pearson_correlation(x, down) == doctest::Approx(-1.0));
  // Large offsets do not cancel the variance away (two-pass sums).
  const std::vector<double> big{1e9 + 1, 1e9 + 2, 1e9 + 3, 1e9 + 4};
  CHECK(acttok::pearson_correlation(big, z) == doctest::Approx(0.8));
  // A constant y has a well-defined line (slope 0) but no correlation.
  const std::vector<double> flat{3, 3, 3, 3};
  const auto h = acttok::least_squares_line(x, flat);
  CHECK(h.slope == 0.0);
  CHECK(h.intercept == doctest::Approx(3.0));
}

TEST_CASE("correlation refuses mismatched lengths, short series and zero variance") {
  const std::vector<double> x{1, 2, 3};
  const std::vector<double> y{1, 2, 3, 4};
  CHECK_THROWS_WITH_AS((void)acttok::pearson_correlation(x, y), doctest::Contains("x has 3 values but y has 4"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::least_squares_line(std::vector<double>{1}, std::vector<double>{2}),
                       doctest::Contains("1 pairs given, needs at least 2"), acttok::invalid_input);
  const std::vector<double> flat{5, 5, 5};
  CHECK_THROWS_WITH_AS((void)acttok::pearson_correlation(flat, x), doctest::Contains("x has zero variance"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::pearson_correlation(x, flat), doctest::Contains("y has zero variance"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::least_squares_line(flat, x), doctest::Contains("the slope is undefined"),
                       acttok::invalid_input);
}
