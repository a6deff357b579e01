// SPDX-License-Identifier: Apache-2.0
// bspline: exact on polynomials of degree <= p, rendering at other lengths, basis properties, errors, files.
#include <doctest/doctest.h>

#include "acttok/transform/bspline.hpp"

#include <cmath>
#include <limits>
#include <random>

using acttok::bspline;
using idx = acttok::index;
using acttok::matrix_d;
using acttok::matrix_f;

namespace {
/// m×D samples of D random polynomials of degree `deg` at t_i = i/(m − 1).
matrix_d polynomials(const std::vector<std::vector<double>>& coef, idx m) {
  matrix_d x(m, static_cast<idx>(coef.size()));
  for (idx i = 0; i < m; ++i) {
    const double t = m == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(m - 1);
    for (std::size_t d = 0; d < coef.size(); ++d) {
      double v = 0.0;
      for (auto it = coef[d].rbegin(); it != coef[d].rend(); ++it) v = v * t + *it;  // Horner
      x(i, static_cast<idx>(d)) = v;
    }
  }
  return x;
}
std::vector<std::vector<double>> random_coefficients(int dims, int deg, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<std::vector<double>> c(static_cast<std::size_t>(dims), std::vector<double>(static_cast<std::size_t>(deg) + 1));
  for (auto& row : c)
    for (auto& v : row) v = u(rng);
  return c;
}
}  // namespace

TEST_CASE("bspline: exact to 1e-9 on polynomials of degree <= p when H >= n, rendered at any length") {
  std::mt19937 rng(17);
  struct config {
    idx p, n;
  };
  for (const config c : {config{4, 10}, config{3, 6}, config{0, 5}, config{1, 2}, config{5, 20}, config{2, 3}}) {
    const bspline s(bspline::options{.degree = c.p, .control_points = c.n});
    for (idx h : {c.n, c.n + 1, idx{16}, idx{50}, idx{200}}) {
      if (h < c.n) continue;
      for (int deg = 0; deg <= c.p; ++deg) {
        CAPTURE(c.p);
        CAPTURE(c.n);
        CAPTURE(h);
        CAPTURE(deg);
        const auto coef = random_coefficients(3, deg, rng);
        const matrix_d ctrl = s.forward(polynomials(coef, h));
        REQUIRE(ctrl.rows() == c.n);
        REQUIRE(ctrl.cols() == 3);
        for (idx m : {idx{1}, idx{2}, idx{7}, h, 2 * h + 3}) {
          const matrix_d out = s.inverse(ctrl, m);
          REQUIRE(out.rows() == m);
          CHECK((out - polynomials(coef, m)).cwiseAbs().maxCoeff() < 1e-9);
        }
      }
    }
  }
}

TEST_CASE("bspline: a degree above p is not reproduced, but fitting is least squares") {
  const bspline s(bspline::options{2, 6, 0.0});
  std::mt19937 rng(3);
  const auto coef = random_coefficients(1, 6, rng);
  const matrix_d x = polynomials(coef, 40);
  const matrix_d ctrl = s.forward(x);
  const matrix_d fit = s.inverse(ctrl, 40);
  CHECK((fit - x).cwiseAbs().maxCoeff() > 1e-6);  // would fail if the test could not tell degrees apart
  // Least squares: the residual is orthogonal to every basis function.
  const matrix_d b = s.basis(40);
  CHECK((b.transpose() * (fit - x)).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("bspline: basis is a partition of unity, clamped at both ends; H = 1 and H < n") {
  const bspline s;  // degree 4, 10 control points
  CHECK(s.rows_for(3) == 10);
  CHECK(s.rows_for(500) == 10);
  CHECK(s.natural_length(10) == 0);
  CHECK(s.knots().size() == 15);
  const matrix_d b = s.basis(33);
  for (idx i = 0; i < 33; ++i) CHECK(b.row(i).sum() == doctest::Approx(1.0).epsilon(1e-14));
  CHECK(b.minCoeff() >= 0.0);
  CHECK(b(0, 0) == 1.0);    // starts at the first control point
  CHECK(b(32, 9) == 1.0);   // ends at the last
  // H = 1: a constant, whatever the output length.
  matrix_d one(1, 2);
  one << 0.3, -0.7;
  const matrix_d c1 = s.forward(one);
  const matrix_d r1 = s.inverse(c1, 25);
  CHECK((r1.rowwise() - one.row(0)).cwiseAbs().maxCoeff() < 1e-15);
  // H < n (under-determined): the minimum-norm fit still interpolates the samples.
  matrix_d few(4, 1);
  few << 0.0, 1.0, -0.5, 0.25;
  const matrix_d back = s.inverse(s.forward(few), 4);
  CHECK((back - few).cwiseAbs().maxCoeff() < 1e-9);
  // Float chunks stay float and match the double path to float precision.
  const matrix_f ff = few.cast<float>();
  const matrix_f cf = s.forward(ff);
  CHECK((cf.cast<double>() - s.forward(matrix_d(ff.cast<double>()))).cwiseAbs().maxCoeff() < 1e-5);
  CHECK(s.inverse(cf, 9).rows() == 9);
}

TEST_CASE("bspline: ridge lambda shrinks the control points") {
  std::mt19937 rng(8);
  const auto coef = random_coefficients(2, 3, rng);
  const matrix_d x = polynomials(coef, 30);
  const matrix_d plain = bspline(bspline::options{3, 8, 0.0}).forward(x);
  const matrix_d ridge = bspline(bspline::options{3, 8, 1e-1}).forward(x);
  CHECK(ridge.norm() < plain.norm());
}

TEST_CASE("bspline: errors and save/load round trip") {
  CHECK_THROWS_WITH_AS(bspline(bspline::options{4, 4, 0.0}),
                       doctest::Contains("control_points 4 is outside [degree + 1 = 5, 4096]"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(bspline(bspline::options{-1, 4, 0.0}), doctest::Contains("degree -1"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(bspline(bspline::options{2, 4, -1e-3}), doctest::Contains("lambda -0.001 must be finite"),
                       acttok::invalid_input);
  const bspline s(bspline::options{3, 7, 1e-8});
  CHECK_THROWS_WITH_AS((void)s.inverse(matrix_d::Zero(6, 2), 10),
                       doctest::Contains("got 6 rows of control points, expected 7"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)s.inverse(matrix_d::Zero(7, 2), 0), doctest::Contains("output length 0"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)s.forward(matrix_d(0, 2)), doctest::Contains("chunk is 0x2"), acttok::invalid_input);
  matrix_d nan = matrix_d::Zero(5, 2);
  nan(4, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)s.forward(nan), doctest::Contains("value nan at row 4, column 1"), acttok::invalid_input);

  const bspline loaded = bspline::from_json(acttok::json::parse(s.to_json().dump()));
  CHECK(loaded.to_json() == s.to_json());
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  matrix_d x(23, 3);
  for (idx i = 0; i < x.size(); ++i) x.data()[i] = g(rng);
  CHECK(loaded.forward(x) == s.forward(x));
  auto j = s.to_json();
  j["control_points"] = 2;
  CHECK_THROWS_WITH_AS((void)bspline::from_json(j), doctest::Contains("bspline::from_json: control_points 2"),
                       acttok::format_error);
}
