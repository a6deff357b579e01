// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/metrics/reconstruction.hpp against hand-computed values.
#include "acttok/metrics/reconstruction.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>

namespace {

acttok::matrix_d make(acttok::index r, acttok::index c, std::initializer_list<double> v) {
  acttok::matrix_d m(r, c);
  acttok::index i = 0;
  for (const double x : v) m.data()[i++] = x;
  return m;
}

}  // namespace

TEST_CASE("reconstruction error matches hand-computed values") {
  // errors x̂ − x: row 0 [0.5, −1], row 1 [0, 2]; absolute [0.5, 1], [0, 2]
  const auto original = make(2, 2, {0, 0, 1, 1});
  const auto decoded = make(2, 2, {0.5, -1, 1, 3});
  const auto r = acttok::measure_reconstruction(original, decoded);
  CHECK(r.rows == 2);
  CHECK(r.dims == 2);
  CHECK(r.mae == doctest::Approx((0.5 + 1 + 0 + 2) / 4.0));               // 0.875
  CHECK(r.rmse == doctest::Approx(std::sqrt((0.25 + 1 + 0 + 4) / 4.0)));  // sqrt(1.3125)
  CHECK(r.max_abs == doctest::Approx(2.0));
  REQUIRE(r.dim_mean_abs.size() == 2);
  CHECK(r.dim_mean_abs[0] == doctest::Approx(0.25));  // mean of 0.5, 0
  CHECK(r.dim_mean_abs[1] == doctest::Approx(1.5));   // mean of 1, 2
  CHECK(r.dim_std_abs[0] == doctest::Approx(0.25));   // population std of 0.5, 0
  CHECK(r.dim_std_abs[1] == doctest::Approx(0.5));    // population std of 1, 2
  CHECK(r.dim_max_abs[0] == doctest::Approx(0.5));
  CHECK(r.dim_max_abs[1] == doctest::Approx(2.0));
}

TEST_CASE("a perfect reconstruction has zero error") {
  const auto x = make(3, 2, {1, 2, 3, 4, 5, 6});
  const auto r = acttok::measure_reconstruction(x, x);
  CHECK(r.mae == 0.0);
  CHECK(r.rmse == 0.0);
  CHECK(r.max_abs == 0.0);
  CHECK(r.dim_std_abs[1] == 0.0);
}

TEST_CASE("the accumulator over chunks of different lengths equals the stacked computation") {
  // Chunk A: 1 row, errors [0.5, −1]; chunk B: 3 rows, errors [0, 2], [−0.25, 0], [1, 1].
  const auto a_orig = make(1, 2, {0, 0});
  const auto a_dec = make(1, 2, {0.5, -1});
  const auto b_orig = make(3, 2, {1, 1, 2, 2, 3, 3});
  const auto b_dec = make(3, 2, {1, 3, 1.75, 2, 4, 4});
  acttok::reconstruction_accumulator acc;
  acc.add(a_orig, a_dec);
  acc.add(b_orig, b_dec);
  CHECK(acc.rows() == 4);
  const auto r = acc.result();
  // By hand: |e| column 0 = 0.5, 0, 0.25, 1 (mean 0.4375); column 1 = 1, 2, 0, 1 (mean 1).
  CHECK(r.rows == 4);
  CHECK(r.dim_mean_abs[0] == doctest::Approx(0.4375));
  CHECK(r.dim_mean_abs[1] == doctest::Approx(1.0));
  // Column 1 deviations 0, 1, −1, 0 → population variance 0.5.
  CHECK(r.dim_std_abs[1] == doctest::Approx(std::sqrt(0.5)));
  CHECK(r.mae == doctest::Approx((1.75 + 4.0) / 8.0));
  CHECK(r.rmse == doctest::Approx(std::sqrt((0.25 + 1 + 0 + 4 + 0.0625 + 0 + 1 + 1) / 8.0)));
  CHECK(r.max_abs == doctest::Approx(2.0));
  // The same as stacking the chunks into one matrix.
  acttok::matrix_d orig(4, 2), dec(4, 2);
  orig << a_orig, b_orig;
  dec << a_dec, b_dec;
  const auto s = acttok::measure_reconstruction(orig, dec);
  CHECK(s.mae == doctest::Approx(r.mae));
  CHECK(s.rmse == doctest::Approx(r.rmse));
  CHECK(s.dim_std_abs[0] == doctest::Approx(r.dim_std_abs[0]));
}

TEST_CASE("reconstruction error refuses mismatched, empty and non-finite input") {
  CHECK_THROWS_WITH_AS((void)acttok::measure_reconstruction(acttok::matrix_d::Zero(2, 2), acttok::matrix_d::Zero(3, 2)),
                       doctest::Contains("acttok::measure_reconstruction: original is 2x2 but reconstruction is 3x2"),
                       acttok::invalid_input);
  acttok::reconstruction_accumulator acc;
  CHECK_THROWS_WITH_AS((void)acc.result(), doctest::Contains("no chunks were added"), acttok::invalid_input);
  acc.add(acttok::matrix_d::Zero(2, 3), acttok::matrix_d::Zero(2, 3));
  CHECK_THROWS_WITH_AS(acc.add(acttok::matrix_d::Zero(2, 2), acttok::matrix_d::Zero(2, 2)),
                       doctest::Contains("the chunk has D = 2 but earlier chunks have D = 3"), acttok::invalid_input);
  auto nan = acttok::matrix_d::Zero(2, 3).eval();
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(acc.add(acttok::matrix_d::Zero(2, 3), nan),
                       doctest::Contains("reconstruction has nan at (t=1, d=2)"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::measure_reconstruction(acttok::matrix_d(0, 2), acttok::matrix_d(0, 2)),
                       doctest::Contains("the chunk is 0x2"), acttok::invalid_input);
}
