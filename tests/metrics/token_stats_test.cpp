// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/metrics/token_stats.hpp against hand-computed values.
#include "acttok/metrics/token_stats.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <limits>
#include <vector>

TEST_CASE("percentile follows NumPy's linear rule") {
  const std::vector<double> v{40, 10, 30, 20};  // sorted 10, 20, 30, 40; h = 3·q/100
  CHECK(acttok::percentile(v, 0) == 10.0);
  CHECK(acttok::percentile(v, 100) == 40.0);
  CHECK(acttok::percentile(v, 25) == doctest::Approx(17.5));  // h = 0.75: 10 + 10·0.75
  CHECK(acttok::percentile(v, 50) == doctest::Approx(25.0));  // h = 1.5
  CHECK(acttok::percentile(v, 10) == doctest::Approx(13.0));  // h = 0.3
  const std::vector<double> one{7};
  CHECK(acttok::percentile(one, 95) == 7.0);
  CHECK_THROWS_WITH_AS((void)acttok::percentile(v, 101), doctest::Contains("q = 101 is outside [0, 100]"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::percentile(std::vector<double>{}, 5), doctest::Contains("no values"),
                       acttok::invalid_input);
  const std::vector<double> nan{1, std::numeric_limits<double>::quiet_NaN()};
  CHECK_THROWS_WITH_AS((void)acttok::percentile(nan, 5), doctest::Contains("value 1 is nan"), acttok::invalid_input);
}

TEST_CASE("token length statistics match hand-computed values") {
  // 3, 1, 4, 1, 5: mean 2.8; deviations 0.2, −1.8, 1.2, −1.8, 2.2 → Σ² = 12.8 → population std sqrt(2.56) = 1.6.
  // Sorted 1, 1, 3, 4, 5; h = 4·q/100: p5 at 0.2 → 1, p50 at 2 → 3, p95 at 3.8 → 4.8.
  const std::vector<std::int64_t> lengths{3, 1, 4, 1, 5};
  const auto s = acttok::token_length_stats(lengths);
  CHECK(s.count == 5);
  CHECK(s.mean == doctest::Approx(2.8));
  CHECK(s.stddev == doctest::Approx(1.6));
  CHECK(s.min == 1);
  CHECK(s.max == 5);
  CHECK(s.p5 == doctest::Approx(1.0));
  CHECK(s.p50 == doctest::Approx(3.0));
  CHECK(s.p95 == doctest::Approx(4.8));
  CHECK(s.histogram == std::vector<std::size_t>{2, 0, 1, 1, 1});  // lengths 1, 2, 3, 4, 5
}

TEST_CASE("token length statistics of codes use their sizes") {
  const std::vector<std::vector<int>> codes{{1, 2}, {3}, {4, 5, 6}, {7, 8}};  // lengths 2, 1, 3, 2
  const auto s = acttok::token_length_stats(codes);
  CHECK(s.count == 4);
  CHECK(s.mean == doctest::Approx(2.0));
  CHECK(s.stddev == doctest::Approx(std::sqrt(0.5)));  // deviations 0, −1, 1, 0
  CHECK(s.histogram == std::vector<std::size_t>{1, 2, 1});
  CHECK_THROWS_WITH_AS((void)acttok::token_length_stats(std::vector<std::vector<int>>{}),
                       doctest::Contains("no lengths"), acttok::invalid_input);
  const std::vector<std::int64_t> negative{2, -1};
  CHECK_THROWS_WITH_AS((void)acttok::token_length_stats(negative), doctest::Contains("length 1 is -1"),
                       acttok::invalid_input);
  const std::vector<std::int64_t> wide{0, std::int64_t{1} << 40};
  CHECK_THROWS_WITH_AS((void)acttok::token_length_stats(wide), doctest::Contains("histogram bins"),
                       acttok::invalid_input);
}

TEST_CASE("compression ratio is values in per token out") {
  CHECK(acttok::compression_ratio(70, 14) == doctest::Approx(5.0));
  // Chunks 10×7 and 5×7 = 105 values; codes of 10 and 11 tokens = 21 → 5.
  const std::vector<acttok::matrix_d> chunks{acttok::matrix_d::Zero(10, 7), acttok::matrix_d::Zero(5, 7)};
  const std::vector<std::vector<int>> codes{std::vector<int>(10), std::vector<int>(11)};
  CHECK(acttok::compression_ratio(chunks, codes) == doctest::Approx(5.0));
  CHECK_THROWS_WITH_AS((void)acttok::compression_ratio(5, 0), doctest::Contains("tokens_out is 0"),
                       acttok::invalid_input);
  const std::vector<std::vector<int>> one_code{std::vector<int>(3)};
  CHECK_THROWS_WITH_AS((void)acttok::compression_ratio(chunks, one_code), doctest::Contains("2 chunks but 1 codes"),
                       acttok::invalid_input);
}
