// SPDX-License-Identifier: Apache-2.0
#include <doctest/doctest.h>

#include "acttok/quantize/scale_round.hpp"

using acttok::matrix_d;
using acttok::matrix_f;
using acttok::matrix_i;
using acttok::scale_round;

TEST_CASE("scale_round rounds half to even like np.around, in double and in float") {
  const scale_round q(1.0);
  matrix_d x(1, 8);
  x << 0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 3.5;
  matrix_i want(1, 8);
  want << 0, 2, 2, 0, -2, -2, 0, 4;  // np.around([0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 3.5])
  CHECK(q.quantize(x) == want);
  CHECK(q.quantize(matrix_f(x.cast<float>())) == want);
}

TEST_CASE("scale_round multiplies in the input's precision") {
  // x = float32(0.05) = 0.05000000074505806. In double, 10x = 0.5000000074505806 → 1; in float32, 10x rounds to
  // 0.5f exactly → 0 (ties to even). numpy: np.around(x * 10) == 1.0, np.around(np.float32(x) * np.float32(10)) == 0.0.
  const scale_round q(10.0);
  CHECK(q.quantize(matrix_d::Constant(1, 1, static_cast<double>(0.05f)))(0, 0) == 1);
  CHECK(q.quantize(matrix_f::Constant(1, 1, 0.05f))(0, 0) == 0);
  CHECK(q.count_nonzero<double>(matrix_d::Constant(2, 2, 0.04)) == 0);
  CHECK(q.count_nonzero<double>(matrix_d::Constant(2, 2, 0.06)) == 4);
}

TEST_CASE("scale_round fits its alphabet and refuses symbols outside it unless told to saturate") {
  scale_round q(10.0);
  const std::vector<matrix_d> coeffs{matrix_d::Constant(2, 2, 0.3), matrix_d::Constant(1, 3, -1.2)};
  q.fit(coeffs);
  REQUIRE(q.alphabet());
  CHECK(q.alphabet()->lo == -12);
  CHECK(q.alphabet()->hi == 3);
  matrix_d x = matrix_d::Zero(2, 2);
  x(1, 0) = 0.5;
  CHECK_THROWS_WITH_AS((void)q.quantize(x),
                       "scale_round::quantize: symbol 5 (coefficient row 1, dim 0) is outside the fitted alphabet "
                       "[-12, 3]; refit on wider data or construct with out_of_range::saturate",
                       acttok::invalid_input);
  scale_round sat(10.0, acttok::out_of_range::saturate);
  sat.fit(coeffs);
  CHECK(sat.quantize(x)(1, 0) == 3);
  scale_round unchecked(10.0, acttok::out_of_range::unchecked);
  unchecked.fit(coeffs);
  CHECK(unchecked.quantize(x)(1, 0) == 5);
  CHECK(scale_round::from_json(sat.to_json()).to_json() == sat.to_json());
}

TEST_CASE("scale_round errors") {
  CHECK_THROWS_WITH_AS(scale_round(0.0), "scale_round: scale is 0, expected a finite value > 0", acttok::invalid_input);
  const scale_round q(10.0);
  CHECK_THROWS_WITH_AS((void)q.quantize(matrix_d::Constant(1, 1, 3e8)),
                       doctest::Contains("outside the int32 symbol range"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)q.quantize(matrix_f::Constant(1, 1, 2.2e8f)),
                       doctest::Contains("outside the int32 symbol range"), acttok::invalid_input);
  scale_round empty;
  CHECK_THROWS_WITH_AS(empty.fit(std::vector<matrix_d>{}),
                       "scale_round::fit: no coefficients to fit on (empty dataset)", acttok::invalid_input);
  CHECK(q.dequantize(matrix_i::Constant(1, 1, 7))(0, 0) == 0.7);
}
