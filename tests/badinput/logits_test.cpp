// SPDX-License-Identifier: Apache-2.0
// Bad-input table, logits: decoding model distributions refuses NaN / infinite logits, a width that does not match
// the bins, and temperatures that are not finite and positive.
#include "acttok/codec/logits.hpp"

#include <doctest/doctest.h>

#include <limits>

#include "badinput_support.hpp"

using namespace acttok;

namespace {
const std::vector<double>& values() {
  static const std::vector<double> v = bin_values(test::fitted_binning().quantizer());
  return v;
}
matrix_d logits(acttok::index rows, acttok::index cols) {
  matrix_d z(rows, cols);
  for (acttok::index r = 0; r < rows; ++r)
    for (acttok::index c = 0; c < cols; ++c)
      z(r, c) = static_cast<double>((r * 31 + c * 17) % 23) / 7.0 + static_cast<double>(c) * 1e-4;  // one maximum
  return z;
}
}  // namespace

TEST_CASE("bad input: logits with NaN or infinity") {
  auto z = logits(2, static_cast<acttok::index>(values().size()));
  z(1, 7) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS((void)logit_argmax(z), "logit_argmax: logit nan at position 1, bin 7 is not finite",
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)logit_expectation(z, values()),
                       "logit_expectation: logit nan at position 1, bin 7 is not finite", invalid_input);
  matrix_f f = logits(1, 4).cast<float>();
  f(0, 2) = std::numeric_limits<float>::infinity();
  CHECK_THROWS_WITH_AS((void)logit_argmax(f), "logit_argmax: logit inf at position 0, bin 2 is not finite",
                       invalid_input);
}

TEST_CASE("bad input: logits of the wrong width") {
  const auto z = logits(3, static_cast<acttok::index>(values().size()) - 1);
  CHECK_THROWS_WITH_AS((void)logit_expectation(z, values()),
                       doctest::Contains(("columns but there are " + std::to_string(values().size()) +
                                          " bin values; need one column per bin")
                                             .c_str()),
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)logit_argmax(matrix_d(2, 0)), "logit_argmax: logits have 0 columns; need one per bin",
                       invalid_input);
  const std::vector<double> bad_values = {0.0, std::numeric_limits<double>::infinity()};
  CHECK_THROWS_WITH_AS((void)logit_expectation(logits(1, 2), bad_values),
                       "logit_expectation: bin value inf at bin 1 is not finite", invalid_input);
}

TEST_CASE("bad input: logit temperature not finite and positive") {
  const auto z = logits(2, static_cast<acttok::index>(values().size()));
  for (const double t :
       {0.0, -1.0, -0.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    CAPTURE(t);
    CHECK_THROWS_WITH_AS((void)logit_expectation(z, values(), t), doctest::Contains("must be finite and > 0"),
                         invalid_input);
  }
  // A tiny but positive temperature is valid and approaches argmax decoding.
  const auto sharp = logit_expectation(z, values(), 1e-6);
  const auto best = logit_argmax(z);
  for (std::size_t r = 0; r < best.size(); ++r)
    CHECK(sharp[r] == doctest::Approx(values()[static_cast<std::size_t>(best[r])]));
}
