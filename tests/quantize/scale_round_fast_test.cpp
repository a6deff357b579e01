// SPDX-License-Identifier: Apache-2.0
// Tests of scale_round's vectorized rounding and fast quantize path against std::nearbyint and the element-wise rules.
#include <doctest/doctest.h>

#include "acttok/quantize/scale_round.hpp"

#include <cfenv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

using acttok::matrix;
using acttok::matrix_d;
using acttok::matrix_f;
using acttok::matrix_i;
using acttok::scale_round;
using idx = acttok::index;

namespace {

template <class S>
bool same_bits(S a, S b) {
  return std::memcmp(&a, &b, sizeof(S)) == 0;
}

// Values where rounding is delicate: ties, neighbours of ties, the 2^52 (2^23) boundary, huge, tiny, signed zeros.
template <class S>
std::vector<S> hard_values() {
  const S big = std::is_same_v<S, float> ? S(8388608.0F) : S(4503599627370496.0);
  std::vector<S> v{S(0), -S(0), S(0.5), S(-0.5), S(1.5), S(2.5), S(-2.5), big, -big, big / 2, big * 2,
                   std::numeric_limits<S>::max(), std::numeric_limits<S>::lowest(), std::numeric_limits<S>::min(),
                   std::numeric_limits<S>::denorm_min(), std::numeric_limits<S>::infinity(),
                   -std::numeric_limits<S>::infinity()};
  for (int k = -40; k <= 40; ++k) {
    const S t = S(k) + S(0.5);
    v.push_back(t);
    v.push_back(std::nextafter(t, S(1e30)));
    v.push_back(std::nextafter(t, S(-1e30)));
  }
  for (S b : {big / 2, big, big * 2})
    for (int k = -3; k <= 3; ++k) {
      v.push_back(b + S(k) + S(0.5));
      v.push_back(-(b + S(k)) - S(0.5));
      v.push_back(std::nextafter(b, S(0)) + S(k));
    }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1000.0, 1000.0);
  for (int i = 0; i < 20000; ++i) v.push_back(static_cast<S>(u(rng)));
  for (int i = 0; i < 2000; ++i) v.push_back(static_cast<S>(std::ldexp(u(rng), static_cast<int>(i % 120) - 60)));
  return v;
}

}  // namespace

TEST_CASE_TEMPLATE("scale_round::round_even equals std::nearbyint bit for bit", S, float, double) {
  REQUIRE(std::fegetround() == FE_TONEAREST);
  for (const S x : hard_values<S>()) {
    CAPTURE(x);
    CHECK(same_bits(scale_round::round_even<S>(x), std::nearbyint(x)));
  }
  CHECK(std::isnan(scale_round::round_even<S>(std::numeric_limits<S>::quiet_NaN())));
}

TEST_CASE_TEMPLATE("scale_round's fast quantize gives the element-wise symbols and count", S, float, double) {
  const scale_round q(10.0, acttok::out_of_range::unchecked);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 3.0);
  for (const idx cols : {1, 7, 14, 33}) {
    matrix<S> x(23, cols);
    for (idx i = 0; i < x.size(); ++i) x.data()[i] = static_cast<S>(g(rng));
    x(0, 0) = S(0.25);  // 10x = 2.5: a tie
    const matrix_i s = q.quantize(x);
    idx nonzero = 0;
    for (idx r = 0; r < x.rows(); ++r)
      for (idx c = 0; c < cols; ++c) {
        const S want = std::nearbyint(static_cast<S>(10.0) * x(r, c));
        CHECK(s(r, c) == static_cast<acttok::symbol>(want));
        nonzero += want != S(0) ? 1 : 0;
      }
    CHECK(q.count_nonzero<S>(x) == nonzero);
  }
}

TEST_CASE("scale_round's fast path reports the first offending coefficient, like the element-wise rule") {
  scale_round q(10.0);
  q.fit(std::vector<matrix_d>{matrix_d::Constant(1, 1, -0.4), matrix_d::Constant(1, 1, 0.4)});  // alphabet [-4, 4]
  matrix_d x = matrix_d::Zero(3, 4);
  x(1, 2) = 0.9;   // symbol 9: the first offender in row-major order
  x(2, 0) = -2.0;  // symbol -20, later
  CHECK_THROWS_WITH_AS((void)q.quantize(x), doctest::Contains("symbol 9 (coefficient row 1, dim 2)"),
                       acttok::invalid_input);
  x(1, 1) = std::numeric_limits<double>::quiet_NaN();  // before the out-of-alphabet symbol: reported first
  CHECK_THROWS_WITH_AS((void)q.quantize(x), doctest::Contains("at flat index 5"), acttok::invalid_input);
  // A strided view (a block of a wider matrix) is read row by row.
  matrix_d wide = matrix_d::Zero(2, 6);
  wide(1, 3) = 0.31;
  const matrix_i s = scale_round(10.0).quantize(wide.block(0, 2, 2, 3));
  CHECK(s(1, 1) == 3);
  CHECK(s.sum() == 3);
}
