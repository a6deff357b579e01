// SPDX-License-Identifier: Apache-2.0
// Tests of dct2's batch forms and of the folded SIMD kernels behind every form.
#include <doctest/doctest.h>

#include "acttok/transform/dct.hpp"

#include <random>

using acttok::dct2;
using acttok::matrix;
using acttok::matrix_d;
using acttok::matrix_f;
using idx = acttok::index;
namespace detail = acttok::detail;

namespace {

template <class S>
matrix<S> random_rows(idx rows, idx cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  matrix<S> x(rows, cols);
  for (idx i = 0; i < x.size(); ++i) x.data()[i] = static_cast<S>(u(rng));
  return x;
}

// Restores the detected instruction set when a test that lowers it ends (also on failure).
struct simd_guard {
  ~simd_guard() { detail::set_simd_level(detail::detected_simd_level()); }
};

constexpr idx lengths[] = {1, 2, 3, 4, 5, 7, 8, 10, 16, 31, 32, 50, 64, 100};
constexpr idx widths[] = {1, 3, 7, 14, 17, 32};

}  // namespace

TEST_CASE_TEMPLATE("dct2::forward_batch and inverse_batch equal the single forms chunk by chunk, bit for bit", S,
                   float, double) {
  const dct2 t;
  for (const idx h : lengths) {
    for (const idx d : widths) {
      CAPTURE(h);
      CAPTURE(d);
      const idx count = 5;
      const matrix<S> x = random_rows<S>(count * h, d, static_cast<std::uint64_t>(h * 100 + d));
      const matrix<S> y = t.forward_batch(x, h);
      REQUIRE(y.rows() == count * h);
      const matrix<S> back = t.inverse_batch(y, h, h);
      REQUIRE(back.rows() == count * h);
      for (idx c = 0; c < count; ++c) {
        const matrix<S> one = t.forward(x.middleRows(c * h, h));
        CHECK(one == y.middleRows(c * h, h));
        CHECK(t.inverse(one, h) == back.middleRows(c * h, h));
      }
      // The inverse undoes the forward transform to rounding.
      const double tol = std::is_same_v<S, float> ? 1e-5 : 1e-13;
      CHECK((back - x).cwiseAbs().maxCoeff() < tol);
    }
  }
}

TEST_CASE("dct2 gives the dense product basis(H)·chunk on every instruction set the CPU runs") {
  const simd_guard guard;
  const dct2 t;
  for (const auto level : {detail::simd_level::baseline, detail::simd_level::avx2, detail::simd_level::avx512}) {
    if (detail::set_simd_level(level) != level) continue;  // not on this CPU
    CAPTURE(static_cast<int>(level));
    for (const idx h : lengths) {
      for (const idx d : widths) {
        CAPTURE(h);
        CAPTURE(d);
        const matrix_d x = random_rows<double>(h, d, static_cast<std::uint64_t>(h * 7 + d));
        const matrix_d& b = dct2::basis<double>(h);
        const matrix_d want = b * x;
        CHECK((t.forward(x) - want).cwiseAbs().maxCoeff() < 1e-13);
        CHECK((t.inverse(want, h) - b.transpose() * want).cwiseAbs().maxCoeff() < 1e-13);
        const matrix_f xf = x.cast<float>();
        const matrix_f wantf = dct2::basis<float>(h) * xf;
        CHECK((t.forward(xf) - wantf).cwiseAbs().maxCoeff() < 2e-5F);
      }
    }
  }
}

TEST_CASE("dct2 reads chunks with a row stride (a block of a wider matrix)") {
  const dct2 t;
  const matrix_d wide = random_rows<double>(3 * 10, 9, 11);
  const matrix_d block = wide.block(0, 2, 30, 5);  // compact copy
  CHECK(t.forward(wide.block(10, 2, 10, 5)) == t.forward(matrix_d(block.middleRows(10, 10))));
  CHECK(t.forward_batch(wide.block(0, 2, 30, 5), 10) == t.forward_batch(block, 10));
}

TEST_CASE("truncated dct2 batches equal the single forms") {
  const dct2 t(4, 10);
  for (const idx h : {3, 10, 20}) {
    const matrix_d x = random_rows<double>(6 * h, 7, static_cast<std::uint64_t>(h));
    const matrix_d y = t.forward_batch(x, h);
    REQUIRE(y.rows() == 6 * 4);
    const matrix_d r = t.inverse_batch(y, 4, h);
    REQUIRE(r.rows() == 6 * h);
    for (idx c = 0; c < 6; ++c) {
      CHECK(t.forward(x.middleRows(c * h, h)) == y.middleRows(c * 4, 4));
      CHECK(t.inverse(y.middleRows(c * 4, 4), h) == r.middleRows(c * h, h));
    }
  }
}

TEST_CASE("empty batches give empty results") {
  const dct2 t;
  CHECK(t.forward_batch(matrix_d(0, 7), 10).rows() == 0);
  CHECK(t.inverse_batch(matrix_d(0, 7), 10, 10).rows() == 0);
  CHECK(t.forward_batch(matrix_d(20, 0), 10).rows() == 20);
}

TEST_CASE("dct2 batch forms reject shapes that are not whole chunks") {
  const dct2 t;
  const matrix_d x = random_rows<double>(25, 3, 5);
  CHECK_THROWS_WITH_AS((void)t.forward_batch(x, 10), doctest::Contains("25 rows are not a whole number of chunks of 10"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.forward_batch(x, 0), doctest::Contains("chunk length 0"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.inverse_batch(x, 10, 10), doctest::Contains("not a whole number of codes of 10"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)t.inverse_batch(x, 5, 0), doctest::Contains("output length 0"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)dct2(4, 10).inverse_batch(x, 5, 10), doctest::Contains("expected 4"),
                       acttok::invalid_input);
}
