// SPDX-License-Identifier: Apache-2.0
#include <doctest/doctest.h>

#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/scipy_dct.hpp"

#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

using idx = acttok::index;
using acttok::matrix;
using acttok::scipy_dct2;

namespace {

const nlohmann::json& ties_fixture() {
  static const nlohmann::json j = [] {
    std::ifstream in(std::string(ACTTOK_FIXTURE_DIR) + "/scipy_dct_ties.json");
    REQUIRE_MESSAGE(in.good(), "tests/fixtures/scipy_dct_ties.json is missing (generate_scipy_dct_ties.py)");
    return nlohmann::json::parse(in);
  }();
  return j;
}

// The chunk as numpy parsed it: decimal strings, correctly rounded to S (strtod/strtof round like numpy).
template <class S>
matrix<S> chunk_of(const nlohmann::json& c) {
  const idx h = c["h"].get<idx>(), d = c["d"].get<idx>();
  matrix<S> x(h, d);
  for (idx i = 0; i < h * d; ++i) {
    const auto s = c["x"][static_cast<std::size_t>(i)].get<std::string>();
    x.data()[i] = std::is_same_v<S, float> ? static_cast<S>(std::strtof(s.c_str(), nullptr))
                                           : static_cast<S>(std::strtod(s.c_str(), nullptr));
  }
  return x;
}

template <class S>
matrix<S> scipy_coefficients(const nlohmann::json& c) {
  using bits = std::conditional_t<std::is_same_v<S, float>, std::uint32_t, std::uint64_t>;
  const auto& hex = c[std::is_same_v<S, float> ? "f32" : "f64"];
  matrix<S> out(c["h"].get<idx>(), c["d"].get<idx>());
  for (idx i = 0; i < out.size(); ++i) {
    const std::string text = hex[static_cast<std::size_t>(i)];
    out.data()[i] = std::bit_cast<S>(static_cast<bits>(std::stoull(text, nullptr, 16)));
  }
  return out;
}

template <class S>
auto bits_of(S v) {
  return std::bit_cast<std::conditional_t<std::is_same_v<S, float>, std::uint32_t, std::uint64_t>>(v);
}

template <class S>
void check_bit_identical() {
  const scipy_dct2 t;
  idx coefficients = 0, near_ties = 0, native_differs = 0, native_symbols_differ = 0;
  const acttok::scale_round q(10.0, acttok::out_of_range::unchecked);
  for (const auto& c : ties_fixture()["cases"]) {
    const auto x = chunk_of<S>(c);
    const auto expected = scipy_coefficients<S>(c);
    const matrix<S> got = t.forward(x);
    const matrix<S> native = acttok::dct2{}.forward(x);
    INFO("H = ", x.rows(), (std::is_same_v<S, float> ? " float32" : " float64"));
    idx mismatches = 0;
    for (idx i = 0; i < got.size(); ++i) {
      mismatches += bits_of(got.data()[i]) != bits_of(expected.data()[i]) ? 1 : 0;
      const S scaled = S(10) * expected.data()[i];
      near_ties += std::fabs(std::fabs(scaled - std::trunc(scaled)) - S(0.5)) < S(1e-4) ? 1 : 0;
      native_differs += native.data()[i] != expected.data()[i] ? 1 : 0;
    }
    CHECK_MESSAGE(mismatches == 0, mismatches, " coefficients differ from SciPy's");
    // The ids follow: the symbols of the exact coefficients are SciPy's np.around(10·c) in the same precision.
    CHECK(q.quantize(got) == q.quantize(expected));
    native_symbols_differ += (q.quantize(native).array() != q.quantize(expected).array()).count();
    coefficients += got.size();
  }
  MESSAGE(coefficients, " coefficients, ", near_ties, " within 1e-4 of a rounding tie at scale 10; the native dct2 ",
          "differs from SciPy in the last bits on ", native_differs, " and in the symbol on ", native_symbols_differ);
  CHECK(near_ties >= 10);  // the fixture is tie-prone, so the test can tell an exact DCT from a close one
}

}  // namespace

TEST_CASE("scipy_dct2 reproduces scipy.fft.dct(type=2, norm='ortho') bit for bit on tie-prone chunks, float64") {
  check_bit_identical<double>();
}

TEST_CASE("scipy_dct2 reproduces scipy.fft.dct(type=2, norm='ortho') bit for bit on tie-prone chunks, float32") {
  check_bit_identical<float>();
}

TEST_CASE("scipy_dct2 at H = 1 keeps SciPy's rounding of 2·(1/√2)·(√2/2), which is not exactly the identity") {
  const scipy_dct2 t;
  const auto& first = ties_fixture()["cases"][0];
  REQUIRE(first["h"] == 1);
  CHECK(t.forward(chunk_of<double>(first)) == scipy_coefficients<double>(first));
  // Some x is not mapped to itself (the native dct2 maps every x to x at H = 1).
  bool moved = false;
  for (int i = 1; i < 2000 && !moved; ++i) {
    acttok::matrix_d x(1, 1);
    x(0, 0) = 0.001 * i;
    moved = t.forward(x)(0, 0) != x(0, 0);
  }
  CHECK(moved);
}

TEST_CASE("scipy_dct2 agrees with the native dct2 to rounding, refuses empty chunks, and saves as dct2's full form") {
  acttok::matrix_d x(23, 3);
  for (idx i = 0; i < x.size(); ++i) x.data()[i] = std::sin(0.37 * static_cast<double>(i));
  const scipy_dct2 t;
  CHECK((t.forward(x) - acttok::dct2{}.forward(x)).cwiseAbs().maxCoeff() < 1e-13);
  CHECK((t.inverse(t.forward(x), 23) - x).cwiseAbs().maxCoeff() < 1e-13);
  CHECK_THROWS_WITH_AS((void)t.forward(acttok::matrix_d(0, 3)), doctest::Contains("0 rows"), acttok::invalid_input);
  CHECK(t.to_json() == acttok::dct2{}.to_json());
  CHECK(scipy_dct2::from_json(acttok::dct2{}.to_json()) == t);
  CHECK_THROWS_WITH_AS((void)scipy_dct2::from_json(acttok::dct2(4, 10).to_json()),
                       doctest::Contains("keep is 4 and reference_length 10, expected 0 and 0"), acttok::format_error);
}

TEST_CASE("scipy_dct2::exact_length follows SciPy's choice between FFTPACK and Bluestein") {
  for (idx n = 1; n <= 190; ++n) CHECK(scipy_dct2::exact_length(n));
  CHECK_FALSE(scipy_dct2::exact_length(191));  // the first length SciPy sends through Bluestein (a prime)
  CHECK_FALSE(scipy_dct2::exact_length(199));
  CHECK(scipy_dct2::exact_length(192));
  CHECK(scipy_dct2::exact_length(1024));
  CHECK_FALSE(scipy_dct2::exact_length(0));
}
