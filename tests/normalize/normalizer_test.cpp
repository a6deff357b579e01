// SPDX-License-Identifier: Apache-2.0
#include <doctest/doctest.h>

#include "acttok/normalize/identity.hpp"
#include "acttok/normalize/mean_std.hpp"
#include "acttok/normalize/quantile.hpp"

#include <cmath>

using acttok::matrix_d;

namespace {
// One episode, dimension 0 = 0..100, dimension 1 constant 5.
acttok::dataset<double> ramp() {
  matrix_d ep(101, 2);
  for (int t = 0; t <= 100; ++t) ep.row(t) << t, 5.0;
  return {ep};
}
}  // namespace

TEST_CASE("quantile normalizer: numpy's linear quantiles map to [-1, 1]; constant dimensions map to 0") {
  acttok::quantile_normalizer n;
  n.fit(ramp());
  // np.quantile(np.arange(101), [0.01, 0.99]) == [1, 99]
  CHECK(n.lower()[0] == doctest::Approx(1.0));
  CHECK(n.upper()[0] == doctest::Approx(99.0));
  matrix_d x(3, 2);
  x << 1, 5, 99, 5, 50, 5;
  const matrix_d y = n.normalize(x);
  CHECK(y(0, 0) == doctest::Approx(-1.0));
  CHECK(y(1, 0) == doctest::Approx(1.0));
  CHECK(y(2, 0) == doctest::Approx(0.0));
  CHECK(y.col(1).cwiseAbs().maxCoeff() == 0.0);
  CHECK((n.denormalize(y) - x).cwiseAbs().maxCoeff() < 1e-12);
  // Beyond the quantiles: not clipped by default, clipped when asked.
  const matrix_d far = matrix_d::Constant(1, 2, 200.0);
  CHECK(n.normalize(far)(0, 0) > 1.0);
  acttok::quantile_normalizer clip({.clip = true});
  clip.fit(ramp());
  CHECK(clip.normalize(far)(0, 0) == 1.0);
  // Interpolated quantile: np.quantile([0, 10], 0.25) == 2.5
  acttok::quantile_normalizer q25({.lower = 0.25, .upper = 0.75});
  q25.fit({(matrix_d(2, 1) << 0, 10).finished()});
  CHECK(q25.lower()[0] == doctest::Approx(2.5));
  CHECK(q25.upper()[0] == doctest::Approx(7.5));
}

TEST_CASE("mean/std normalizer and identity normalizer") {
  acttok::mean_std_normalizer n;
  n.fit(ramp());
  CHECK(n.mean()[0] == doctest::Approx(50.0));
  CHECK(n.stddev()[0] == doctest::Approx(std::sqrt(850.0)));  // population variance of 0..100 = (101² − 1)/12
  CHECK(n.stddev()[1] == 0.0);
  const matrix_d x = ramp()[0];
  CHECK((n.denormalize(n.normalize(x)) - x).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(n.normalize(x).col(1).cwiseAbs().maxCoeff() == 0.0);
  acttok::identity_normalizer id;
  id.fit(ramp());
  CHECK(id.dims() == 2);
  CHECK(id.normalize(x) == x);
}

TEST_CASE("normalizers save, load, and refuse bad input") {
  acttok::quantile_normalizer n;
  n.fit(ramp());
  const auto back = acttok::quantile_normalizer::from_json(n.to_json());
  CHECK(back.to_json() == n.to_json());
  acttok::dataset<double> bad = ramp();
  bad[0](7, 1) = INFINITY;
  CHECK_THROWS_WITH_AS(n.fit(bad), "quantile_normalizer::fit: episode 0 step 7 dim 1 is inf, expected a finite value",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)n.normalize(matrix_d::Zero(2, 3)),
                       "quantile_normalizer::normalize: input has 3 dimensions, expected 2 (fitted)",
                       acttok::invalid_input);
  auto j = n.to_json();
  j["upper"] = {1.0};
  CHECK_THROWS_WITH_AS((void)acttok::quantile_normalizer::from_json(j),
                       "quantile_normalizer::from_json: field 'upper' has 1 entries, expected 2", acttok::format_error);
  CHECK_THROWS_WITH_AS(acttok::quantile_normalizer({.lower = 0.5, .upper = 0.5}),
                       doctest::Contains("expected 0 <= lower < upper <= 1"), acttok::invalid_input);
}
