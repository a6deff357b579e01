// SPDX-License-Identifier: Apache-2.0
// The frozen-prefix projection: exact when d <= coefficients, least squares beyond, least change, for each basis.
#include "acttok/paradigms.hpp"
#include "acttok/runtime/affine_code_map.hpp"
#include "acttok/runtime/prefix_projection.hpp"

#include <doctest/doctest.h>

#include <random>

namespace {

using idx = acttok::index;
using acttok::matrix_d;

matrix_d random_matrix(idx rows, idx cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  matrix_d m(rows, cols);
  for (idx r = 0; r < rows; ++r)
    for (idx c = 0; c < cols; ++c) m(r, c) = g(rng);
  return m;
}

// Checks c' against the definition: A c' = p (exact case), and c' − c is the least-norm such change (it lies in
// the row space of A, so no other correction satisfying the constraint is shorter).
void check_projection(const acttok::prefix_projection& p, const matrix_d& c, const matrix_d& prefix) {
  const matrix_d c2 = p.project_coefficients(c, prefix);
  if (p.frozen() == 0) {
    CHECK(c2 == c);
    return;
  }
  const matrix_d a = p.constraint();
  CHECK((a * c2 - prefix).cwiseAbs().maxCoeff() <= 1e-12);
  // Least change: Δc has no component in the null space of A (any null-space step keeps A c' = p and lengthens Δc).
  const matrix_d delta = c2 - c;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::MatrixXd null = svd.matrixV().rightCols(a.cols() - p.rank());
  if (null.cols() > 0) CHECK((null.transpose() * delta).cwiseAbs().maxCoeff() <= 1e-10 * (1.0 + delta.norm()));
  // The rendered chunk, built from the chunk alone, is the chunk of the projected coefficients (to rounding
  // amplified by the constraint's conditioning: 6e-11 for the B-spline at d = 5, condition number 4e5).
  const matrix_d x = p.synthesis() * c;
  const matrix_d y = p.project_chunk(x, prefix);
  CHECK((y - p.synthesis() * c2).cwiseAbs().maxCoeff() <= 1e-9);
}

}  // namespace

TEST_CASE("prefix projection matches the frozen prefix to 1e-12 whenever d <= the number of coefficients") {
  const idx dims = 3;
  SUBCASE("FAST / Stable-FAST: the full DCT at every length 1..24 and every d <= H") {
    const acttok::dct2 t;
    for (idx h = 1; h <= 24; ++h)
      for (idx d = 0; d <= h; ++d) {
        const auto p = acttok::prefix_projection::of(t, h, d);
        REQUIRE(p.exact());
        check_projection(p, random_matrix(h, dims, 7 * static_cast<std::uint64_t>(h) + static_cast<std::uint64_t>(d)),
                         random_matrix(d, dims, 99 + static_cast<std::uint64_t>(d)));
      }
  }
  SUBCASE("Fourier coefficients: K = 5 rows rendered at the reference length and at another") {
    // Rendered much longer (n = 20, 33), the first 5 samples of 5 slow cosines are nearly collinear (condition
    // number 1e6-1e8) and the prefix is matched to cond·ε (3e-11, 4e-9): see docs/runtime.md.
    // At n = 10, d = 5 the condition number is 2e3 and the prefix error reaches 1e-12 itself: d <= 4 there.
    const acttok::dct2 t(5, 10);
    for (const idx n : {10, 7})
      for (idx d = 0; d <= (n == 10 ? 4 : 5); ++d) {
        const auto p = acttok::prefix_projection::of(t, n, d);
        REQUIRE(p.coefficient_rows() == 5);
        REQUIRE(p.exact());
        check_projection(p, random_matrix(5, dims, static_cast<std::uint64_t>(n + d)), random_matrix(d, dims, 3));
      }
  }
  SUBCASE("B-splines: control points of a degree-3 spline, H = 20") {
    const acttok::bspline t(acttok::bspline::options{.degree = 3, .control_points = 8});
    for (idx d = 0; d <= 5; ++d) {
      const auto p = acttok::prefix_projection::of(t, 20, d);
      REQUIRE(p.exact());
      check_projection(p, random_matrix(8, dims, static_cast<std::uint64_t>(d)), random_matrix(d, dims, 5));
    }
    // The first 6..8 samples (t <= 0.37) lie in the first two knot spans, which only 5 control points reach
    // (Schoenberg-Whitney fails): rank 5, the prefix is matched in least squares.
    for (idx d = 6; d <= 8; ++d) {
      const auto p = acttok::prefix_projection::of(t, 20, d);
      CHECK(p.rank() == 5);
      CHECK_FALSE(p.exact());
      const matrix_d prefix = random_matrix(d, dims, 6);
      const matrix_d c2 = p.project_coefficients(random_matrix(8, dims, 7), prefix);
      CHECK((p.constraint().transpose() * (p.constraint() * c2 - prefix)).cwiseAbs().maxCoeff() <= 1e-9);
    }
  }
  SUBCASE("frequency weights keep the prefix exact") {
    const acttok::dct2 t;
    const auto p = acttok::prefix_projection::of(t, 12, 4, acttok::frequency_weights(12, 2.0));
    REQUIRE(p.exact());
    const matrix_d c = random_matrix(12, dims, 1), prefix = random_matrix(4, dims, 2);
    CHECK((p.constraint() * p.project_coefficients(c, prefix) - prefix).cwiseAbs().maxCoeff() <= 1e-12);
  }
}

TEST_CASE("with more frozen actions than coefficients the prefix is matched in least squares") {
  const acttok::dct2 t(3, 10);  // K = 3
  const idx d = 6;
  const auto p = acttok::prefix_projection::of(t, 10, d);
  CHECK(p.rank() == 3);
  CHECK_FALSE(p.exact());
  const matrix_d c = random_matrix(3, 2, 11), prefix = random_matrix(d, 2, 12);
  const matrix_d c2 = p.project_coefficients(c, prefix);
  const matrix_d a = p.constraint();
  // Least squares: the residual is orthogonal to A's columns, and the result does not depend on c.
  CHECK((a.transpose() * (a * c2 - prefix)).cwiseAbs().maxCoeff() <= 1e-12);
  CHECK((p.project_coefficients(random_matrix(3, 2, 13), prefix) - c2).cwiseAbs().maxCoeff() <= 1e-12);
  CHECK((a * c2 - prefix).cwiseAbs().maxCoeff() > 1e-3);  // cannot be exact: random targets on a 3-dim range
}

TEST_CASE("the full DCT with Euclidean weights only overwrites the prefix; frequency weights spread the change") {
  const acttok::dct2 t;
  const matrix_d c = random_matrix(10, 1, 4), prefix = random_matrix(3, 1, 5);
  const auto plain = acttok::prefix_projection::of(t, 10, 3);
  const matrix_d x = plain.synthesis() * c;
  const matrix_d y = plain.project_chunk(x, prefix);
  CHECK((y.bottomRows(7) - x.bottomRows(7)).cwiseAbs().maxCoeff() <= 1e-12);
  const auto smooth = acttok::prefix_projection::of(t, 10, 3, acttok::frequency_weights(10, 2.0));
  const matrix_d z = smooth.project_chunk(x, prefix);
  CHECK((z.topRows(3) - prefix).cwiseAbs().maxCoeff() <= 1e-12);
  CHECK((z.bottomRows(7) - x.bottomRows(7)).cwiseAbs().maxCoeff() > 1e-3);
}

TEST_CASE("prefix projection refuses bad arguments with the numbers") {
  const acttok::dct2 t;
  CHECK_THROWS_WITH_AS(acttok::prefix_projection::of(t, 5, 6), doctest::Contains("frozen prefix of 6 actions, expected [0, 5]"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::prefix_projection(matrix_d::Identity(4, 4), 2, {1.0, 2.0}),
                       doctest::Contains("2 weights for 4 coefficient rows"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::prefix_projection(matrix_d::Identity(3, 3), 1, {1.0, 0.0, 1.0}),
                       doctest::Contains("weight 1 is 0"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS(acttok::frequency_weights(3, -1.0), doctest::Contains("exponent is -1"), acttok::invalid_input);
  const auto p = acttok::prefix_projection::of(t, 5, 2);
  CHECK_THROWS_WITH_AS((void)p.project_chunk(matrix_d::Zero(4, 2), matrix_d::Zero(2, 2)),
                       doctest::Contains("input has 4 rows, expected 5"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)p.project_chunk(matrix_d::Zero(5, 2), matrix_d::Zero(3, 2)),
                       doctest::Contains("prefix is 3x2, expected 2x2"), acttok::invalid_input);
}

TEST_CASE("the Fourier code's affine map equals decode, and its pseudo-inverse projects the code onto the prefix") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  acttok::dataset<double> data;
  for (int e = 0; e < 6; ++e) {
    matrix_d ep(40, 2);
    for (idx r = 0; r < 40; ++r) {
      ep(r, 0) = std::sin(0.1 * static_cast<double>(r) + e) + 0.01 * g(rng);
      ep(r, 1) = 3.0 * std::cos(0.07 * static_cast<double>(r)) + 0.01 * g(rng);
    }
    data.push_back(ep);
  }
  auto tok = acttok::make_fourier_flow({.horizon = 10, .keep = 4});
  tok.fit(data);
  for (const idx n : {10, 16}) {
    const auto m = acttok::affine_code_map::of(tok, n, 3);
    REQUIRE(m.code_size() == 8);
    CHECK(m.exact());
    std::vector<double> z(8);
    for (auto& v : z) v = g(rng);
    acttok::decode_options opt;
    opt.render_length = n;
    const matrix_d x = tok.decode(z, opt);
    const Eigen::VectorXd zv = Eigen::Map<const Eigen::VectorXd>(z.data(), 8);
    const Eigen::VectorXd ax = m.apply(zv);
    CHECK((ax - Eigen::Map<const Eigen::VectorXd>(x.data(), x.size())).cwiseAbs().maxCoeff() <= 1e-12);
    const matrix_d prefix = x.topRows(3).array() + 0.2;
    const Eigen::VectorXd z2 = m.project(zv, prefix);
    std::vector<double> z2v(z2.data(), z2.data() + z2.size());
    const matrix_d x2 = tok.decode(z2v, opt);
    CHECK((x2.topRows(3) - prefix).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK(m.prefix_residual(z2, prefix).cwiseAbs().maxCoeff() <= 1e-12);
    CHECK(m.adjoint(m.prefix_residual(zv, prefix)).size() == 8);
  }
  // d·D > |z|: least squares, not exact.
  CHECK_FALSE(acttok::affine_code_map::of(tok, 10, 6).exact());
  CHECK_THROWS_WITH_AS((void)acttok::affine_code_map::of(tok, 10, 11), doctest::Contains("frozen prefix of 11"),
                       acttok::invalid_input);
}
