// SPDX-License-Identifier: Apache-2.0
#include <doctest/doctest.h>

#include "../support/data.hpp"
#include "acttok/transform/dct.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>

using acttok::dct2;
using idx = acttok::index;
using acttok::matrix_d;
using acttok::matrix_f;

namespace {

// The O(H²) definition, in long double, written independently of dct2's basis.
matrix_d naive_dct(const matrix_d& x) {
  const idx n = x.rows();
  matrix_d out(n, x.cols());
  for (idx d = 0; d < x.cols(); ++d) {
    for (idx k = 0; k < n; ++k) {
      long double sum = 0;
      for (idx i = 0; i < n; ++i)
        sum += static_cast<long double>(x(i, d)) *
               std::cos(std::numbers::pi_v<long double> * static_cast<long double>(k) *
                        (2.0L * static_cast<long double>(i) + 1.0L) / (2.0L * static_cast<long double>(n)));
      const long double c = std::sqrt((k == 0 ? 1.0L : 2.0L) / static_cast<long double>(n));
      out(k, d) = static_cast<double>(c * sum);
    }
  }
  return out;
}

matrix_d random_chunk(idx h, idx d, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  matrix_d x(h, d);
  for (idx i = 0; i < x.size(); ++i) x.data()[i] = u(rng);
  return x;
}

}  // namespace

TEST_CASE("dct2 matches the O(H^2) definition to 1e-12 in double for H = 1..64") {
  const dct2 t;
  for (idx h = 1; h <= 64; ++h) {
    const matrix_d x = random_chunk(h, 3, static_cast<std::uint64_t>(h));
    const matrix_d want = naive_dct(x);
    const matrix_d got = t.forward(x);
    REQUIRE(got.rows() == h);
    CHECK((got - want).cwiseAbs().maxCoeff() < 1e-12);
  }
}

TEST_CASE("dct2 matches scipy.fft.dct(norm='ortho') from the committed fixture") {
  std::ifstream in(acttok::test::fixture("dct_scipy.json"));
  REQUIRE(in.good());
  const auto fixture = nlohmann::json::parse(in);
  const dct2 t;
  int cases = 0;
  for (const auto& c : fixture.at("cases")) {
    const auto h = c.at("h").get<idx>(), d = c.at("d").get<idx>();
    const auto x = c.at("x").get<std::vector<double>>();
    const auto want = c.at("dct").get<std::vector<double>>();
    const matrix_d got = t.forward(Eigen::Map<const matrix_d>(x.data(), h, d));
    CHECK((got - Eigen::Map<const matrix_d>(want.data(), h, d)).cwiseAbs().maxCoeff() < 1e-12);
    // float32 stays float32 (as scipy does); agreement to float precision.
    const auto x32 = c.at("x32").get<std::vector<double>>();
    const auto want32 = c.at("dct32").get<std::vector<double>>();
    const matrix_f xf = Eigen::Map<const matrix_d>(x32.data(), h, d).cast<float>();
    const matrix_f gotf = t.forward(xf);
    CHECK((gotf.cast<double>() - Eigen::Map<const matrix_d>(want32.data(), h, d)).cwiseAbs().maxCoeff() < 2e-5);
    ++cases;
  }
  CHECK(cases == 39);
}

TEST_CASE("dct2 inverse round-trips and is orthonormal") {
  const dct2 t;
  for (idx h : {1, 2, 5, 10, 33, 50}) {
    const matrix_d x = random_chunk(h, 7, 100 + static_cast<std::uint64_t>(h));
    CHECK((t.inverse(t.forward(x), h) - x).cwiseAbs().maxCoeff() < 1e-12);
    const matrix_d& b = dct2::basis<double>(h);
    CHECK((b * b.transpose() - matrix_d::Identity(h, h)).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(&dct2::basis<double>(h) == &b);  // cached
  }
}

TEST_CASE("lengths past the plan cache (a hostile code's thousands of rows) transform exactly, uncached") {
  // Longer than dct2::max_cached_plan_length: the plan is built for the call and freed, so decoding codes of ever
  // new lengths cannot grow memory; the results are those of the cached path's arithmetic.
  const dct2 t;
  for (const idx h : {dct2::max_cached_plan_length, dct2::max_cached_plan_length + 1, idx{1500}}) {
    CAPTURE(h);
    const matrix_d x = random_chunk(h, 2, 900 + static_cast<std::uint64_t>(h));
    const matrix_d c = t.forward(x);
    CHECK((c - naive_dct(x)).cwiseAbs().maxCoeff() < 1e-11);
    CHECK((t.inverse(c, h) - x).cwiseAbs().maxCoeff() < 1e-11);
    CHECK((t.inverse_batch(c, h, h) - x).cwiseAbs().maxCoeff() < 1e-11);
  }
}

TEST_CASE("rendering at 2H gives the same curve sampled twice as densely") {
  // A cosine series with frequencies below H is reproduced exactly at any length: build samples of
  // f(t) = 0.5 + cos(pi t) - 0.3 cos(3 pi t) at t = (i + 1/2) / n.
  const auto curve = [](idx n) {
    matrix_d x(n, 1);
    for (idx i = 0; i < n; ++i) {
      const double t = (static_cast<double>(i) + 0.5) / static_cast<double>(n);
      x(i, 0) = 0.5 + std::cos(std::numbers::pi * t) - 0.3 * std::cos(3 * std::numbers::pi * t);
    }
    return x;
  };
  const dct2 full;
  const matrix_d coeffs = full.forward(curve(10));
  CHECK((full.inverse(coeffs, 20) - curve(20)).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((full.inverse(coeffs, 7) - curve(7)).cwiseAbs().maxCoeff() < 1e-12);
  // Truncated to K = 4 coefficients referred to length 10: chunks at other rates give the same coefficients.
  const dct2 trunc(4, 10);
  const matrix_d k10 = trunc.forward(curve(10));
  CHECK((trunc.forward(curve(40)) - k10).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((trunc.inverse(k10, 30) - curve(30)).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(trunc.rows_for(25) == 4);
  CHECK(trunc.natural_length(4) == 0);
}

TEST_CASE("dct2 errors name the function, the value and the expected range") {
  const dct2 t;
  CHECK_THROWS_WITH_AS((void)t.forward(matrix_d(0, 3)), "dct2::forward: chunk has 0 rows, expected at least 1",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.inverse(matrix_d::Zero(3, 2), 0),
                       "dct2::inverse: output length 0, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(dct2(0, 10), "dct2: keep is 0, expected at least 1", acttok::invalid_input);
  const dct2 trunc(4, 10);
  CHECK_THROWS_WITH_AS((void)trunc.inverse(matrix_d::Zero(3, 2), 10),
                       "dct2::inverse: coefficients have 3 rows, expected 4 (the kept coefficients)",
                       acttok::invalid_input);
}

TEST_CASE("dct2 saves and loads") {
  const dct2 trunc(5, 50);
  CHECK(dct2::from_json(trunc.to_json()) == trunc);
  CHECK(dct2::from_json(dct2{}.to_json()) == dct2{});
  CHECK_THROWS_WITH_AS((void)dct2::from_json(nlohmann::json{{"kind", "dct2"}, {"keep", 3}}),
                       "dct2::from_json: field 'reference_length' is missing", acttok::format_error);
}
