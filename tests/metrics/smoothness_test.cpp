// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/metrics/smoothness.hpp against hand-computed values.
#include "acttok/metrics/smoothness.hpp"

#include <doctest/doctest.h>

#include <limits>
#include <vector>

namespace {

acttok::matrix_d rows(std::initializer_list<std::initializer_list<double>> r) {
  acttok::matrix_d m(static_cast<acttok::index>(r.size()), static_cast<acttok::index>(r.begin()->size()));
  acttok::index i = 0;
  for (const auto& row : r) {
    acttok::index j = 0;
    for (const double v : row) m(i, j++) = v;
    ++i;
  }
  return m;
}

// a_t = t² for t = 0..4: second differences are all 2 (3 terms), third differences all 0 (2 terms).
const acttok::matrix_d squares = rows({{0}, {1}, {4}, {9}, {16}});
// Constant velocity: every second difference is 0.
const acttok::matrix_d line = rows({{1, -1}, {2, -3}, {3, -5}, {4, -7}});
// Two dimensions, N = 4:
//   Δ² at t=2: a2 − 2a1 + a0 = [0 − 2 + 0, 1 − 0 + 0] = [−2, 1] → L1 3
//   Δ² at t=3: a3 − 2a2 + a1 = [2 − 0 + 1, 3 − 2 + 0] = [3, 1]  → L1 4      ⇒ A-VI = (3 + 4) / 2 = 3.5
//   Δ³ at t=3: a3 − 3a2 + 3a1 − a0 = [2 − 0 + 3 − 0, 3 − 3 + 0 − 0] = [5, 0] ⇒ A-AI = 5 / 1 = 5
const acttok::matrix_d zigzag = rows({{0, 0}, {1, 0}, {0, 1}, {2, 3}});

}  // namespace

TEST_CASE("A-VI and A-AI match hand-computed values") {
  CHECK(acttok::a_vi(squares) == doctest::Approx(2.0));
  CHECK(acttok::a_ai(squares) == doctest::Approx(0.0));
  CHECK(acttok::a_vi(line) == doctest::Approx(0.0));
  CHECK(acttok::a_vi(zigzag) == doctest::Approx(3.5));
  CHECK(acttok::a_ai(zigzag) == doctest::Approx(5.0));
  CHECK(acttok::smoothness(zigzag, acttok::smoothness_metric::a_vi) == doctest::Approx(3.5));
  CHECK(acttok::smoothness(zigzag, acttok::smoothness_metric::a_ai) == doctest::Approx(5.0));
  // Works on a block of a larger matrix (Eigen::Ref): rows 1..3 of `squares` are 1, 4, 9 → one Δ² = 2.
  CHECK(acttok::a_vi(squares.middleRows(1, 3)) == doctest::Approx(2.0));
}

TEST_CASE("A-VI and A-AI refuse short or non-finite trajectories, naming N or the position") {
  CHECK_THROWS_WITH_AS((void)acttok::a_vi(squares.topRows(2)),
                       doctest::Contains("acttok::a_vi: the trajectory has N = 2 steps, needs N >= 3"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::a_ai(squares.topRows(3)),
                       doctest::Contains("acttok::a_ai: the trajectory has N = 3 steps, needs N >= 4"),
                       acttok::invalid_input);
  acttok::matrix_d bad = zigzag;
  bad(2, 1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS((void)acttok::a_vi(bad), doctest::Contains("inf at (t=2, d=1)"), acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::a_vi(acttok::matrix_d(5, 0)), doctest::Contains("D = 0"), acttok::invalid_input);
}

TEST_CASE("task complexity is the mean over demonstrations; instability subtracts it") {
  // A-VI: squares 2, line 0, zigzag 3.5.
  const std::vector<acttok::matrix_d> expert{squares, line};  // complexity (2 + 0) / 2 = 1
  CHECK(acttok::task_complexity(expert) == doctest::Approx(1.0));
  const std::vector<acttok::matrix_d> all{squares, line, zigzag};
  CHECK(acttok::task_complexity(all) == doctest::Approx(5.5 / 3.0));
  // A-AI: squares 0, zigzag 5 → 2.5 (line has N = 4, A-AI 0).
  const std::vector<acttok::matrix_d> aai_set{squares, zigzag, line};
  CHECK(acttok::task_complexity(aai_set, acttok::smoothness_metric::a_ai) == doctest::Approx(5.0 / 3.0));

  const std::vector<acttok::matrix_d> jerky{zigzag};
  CHECK(acttok::instability(jerky, expert) == doctest::Approx(3.5 - 1.0));
  const std::vector<acttok::matrix_d> smooth{line};
  CHECK(acttok::instability(smooth, expert) == doctest::Approx(-1.0));  // smoother than the expert
  CHECK(acttok::instability(jerky, 0.5) == doctest::Approx(3.0));
  CHECK(acttok::instability(jerky, 2.5, acttok::smoothness_metric::a_ai) == doctest::Approx(2.5));
}

TEST_CASE("complexity and instability refuse empty sets and bad members, naming the index") {
  const std::vector<acttok::matrix_d> none;
  CHECK_THROWS_WITH_AS((void)acttok::task_complexity(none), doctest::Contains("no demonstrations"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::instability(none, 1.0), doctest::Contains("no rollouts"), acttok::invalid_input);
  const std::vector<acttok::matrix_d> short_one{squares, squares.topRows(2)};
  CHECK_THROWS_WITH_AS((void)acttok::task_complexity(short_one),
                       doctest::Contains("demonstration 1: acttok::a_vi: the trajectory has N = 2"),
                       acttok::invalid_input);
  const std::vector<acttok::matrix_d> one{squares};
  CHECK_THROWS_WITH_AS((void)acttok::instability(one, -1.0), doctest::Contains("expert_complexity is -1"),
                       acttok::invalid_input);
}
