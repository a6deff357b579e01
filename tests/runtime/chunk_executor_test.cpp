// SPDX-License-Identifier: Apache-2.0
// chunk_executor: one action per tick at every delay, frozen prefixes, stale chunks, holds counted, splice policies.
#include "acttok/runtime/chunk_executor.hpp"
#include "acttok/runtime/rtc_simulation.hpp"
#include "acttok/transform/dct.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

// The splice policies the library ships satisfy the interface chunk_executor takes (checked here rather than in
// the header, so including it does not compile them).
static_assert(acttok::SplicePolicy<acttok::replace_splice>);
static_assert(acttok::SplicePolicy<acttok::blend_splice>);
static_assert(acttok::SplicePolicy<acttok::projection_splice>);
static_assert(acttok::SplicePolicy<acttok::temporal_ensemble_splice>);

namespace {

using idx = acttok::index;
using acttok::matrix_d;

// A chunk whose row k is (tick + k, −(tick + k)) plus a per-chunk offset: rows say which tick they are for.
matrix_d ramp_chunk(std::int64_t tick, idx rows, double offset = 0.0) {
  matrix_d c(rows, 2);
  for (idx k = 0; k < rows; ++k) {
    const double v = static_cast<double>(tick + k);
    c(k, 0) = v + offset;
    c(k, 1) = -v + offset;
  }
  return c;
}

}  // namespace

TEST_CASE("the executor never lacks an action at any delay 0..H, and holds (counted) only when d = H") {
  const idx h = 10;
  for (idx d = 0; d <= h; ++d) {
    CAPTURE(d);
    const auto schedule = acttok::rtc_schedule::for_horizon(h, d);
    const auto trace = acttok::run_rtc(200, 2, acttok::replace_splice{}, schedule,
                                       [&](std::int64_t t) { return ramp_chunk(t, h); });
    REQUIRE(trace.executed.rows() == 200);
    CHECK(trace.executed.allFinite());
    CHECK(trace.stats.ticks == 200);
    if (d < h) {
      CHECK(trace.stats.held == 0);
      // Every tick got the action planned for it: the ramp's value is the tick.
      for (idx t = 0; t < 200; ++t) REQUIRE(trace.executed(t, 0) == doctest::Approx(static_cast<double>(t)));
    } else {
      CHECK(trace.stats.held > 0);  // every later chunk is all past: the last action is repeated, and counted
      CHECK(trace.stats.stale > 0);
    }
  }
}

TEST_CASE("variable-length chunks (Stable-FAST) with delays below the shortest length never run dry") {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<idx> len(6, 14);
  for (idx d = 0; d < 6; ++d) {
    CAPTURE(d);
    const auto schedule = acttok::rtc_schedule::for_horizon(6, d);
    const auto trace = acttok::run_rtc(300, 2, acttok::replace_splice{}, schedule,
                                       [&](std::int64_t t) { return ramp_chunk(t, len(rng)); });
    CHECK(trace.stats.held == 0);
    for (idx t = 0; t < 300; ++t) REQUIRE(trace.executed(t, 0) == doctest::Approx(static_cast<double>(t)));
  }
}

TEST_CASE("a late chunk's first d rows are frozen: the projection splice starts from the executed actions") {
  acttok::chunk_executor<acttok::projection_splice> ex(2, acttok::projection_splice::of(acttok::dct2{}, 2.0));
  REQUIRE(ex.submit(ramp_chunk(0, 10), 0));
  for (int i = 0; i < 6; ++i) (void)ex.next();
  // Observed at tick 3, arriving at tick 6 (d = 3), with an offset of 1: the projection removes the offset at the
  // prefix and lets the chunk continue from there, so the action after the splice is near tick 6's, not 7.
  matrix_d late = acttok::dct2::basis<double>(10).transpose() * acttok::dct2{}.forward(ramp_chunk(3, 10, 1.0));
  REQUIRE(ex.submit(late, 3));
  const Eigen::RowVectorXd a = ex.next();
  CHECK(std::abs(a(0) - 6.0) < 0.5);
  CHECK(ex.remaining() == 6);

  acttok::chunk_executor<acttok::replace_splice> naive(2);
  REQUIRE(naive.submit(ramp_chunk(0, 10), 0));
  for (int i = 0; i < 6; ++i) (void)naive.next();
  REQUIRE(naive.submit(late, 3));
  CHECK(naive.next()(0) == doctest::Approx(7.0));  // the jump of the offset
}

TEST_CASE("stale and out-of-order chunks are dropped and counted; bad chunks are refused with the numbers") {
  acttok::chunk_executor<> ex(2);
  CHECK_THROWS_WITH_AS((void)ex.next(), doctest::Contains("no chunk yet and no hold action set"),
                       acttok::invalid_input);
  ex.set_hold_action(Eigen::RowVector2d(0.5, -0.5));
  CHECK(ex.next()(0) == 0.5);
  CHECK(ex.stats().held == 1);
  REQUIRE(ex.submit(ramp_chunk(1, 4), 1));
  for (int i = 0; i < 4; ++i) (void)ex.next();
  CHECK_FALSE(ex.submit(ramp_chunk(1, 4), 1));  // d = 4 = rows: nothing left to execute
  CHECK(ex.stats().stale == 1);
  REQUIRE(ex.submit(ramp_chunk(4, 4), 4));
  CHECK_FALSE(ex.submit(ramp_chunk(3, 4), 3));  // older than the last accepted
  CHECK(ex.stats().stale == 2);
  CHECK_THROWS_WITH_AS(ex.submit(ramp_chunk(9, 4), 9), doctest::Contains("observed at tick 9 is after the current tick 5"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(ex.submit(matrix_d::Zero(3, 5), 5), doctest::Contains("chunk is 3x5, expected at least 1x2"),
                       acttok::invalid_input);
  matrix_d bad = ramp_chunk(5, 3);
  bad(1, 1) = std::nan("");
  CHECK_THROWS_WITH_AS(ex.submit(bad, 5), doctest::Contains("non-finite"), acttok::invalid_input);
  acttok::chunk_executor<> small(2, {}, 2);
  REQUIRE(small.submit(ramp_chunk(0, 8), 0));
  for (int i = 0; i < 4; ++i) (void)small.next();
  CHECK_THROWS_WITH_AS(small.submit(ramp_chunk(0, 8), 0), doctest::Contains("delay 4 ticks exceeds max_delay 2"),
                       acttok::invalid_input);
}

TEST_CASE("blend and temporal ensembling splice policies") {
  const matrix_d old_plan = matrix_d::Zero(4, 1), frozen(0, 1);
  const matrix_d chunk = matrix_d::Ones(6, 1);
  const acttok::splice_input in{chunk, frozen, old_plan, 0};
  const matrix_d b = acttok::blend_splice{3}.splice(in);
  REQUIRE(b.rows() == 6);
  CHECK(b(0, 0) == doctest::Approx(0.25));
  CHECK(b(2, 0) == doctest::Approx(0.75));
  CHECK(b(3, 0) == 1.0);

  acttok::temporal_ensemble_splice ens(0.5);
  const matrix_d zeros = matrix_d::Zero(4, 1), none(0, 1);
  (void)ens.splice({zeros, none, none, 0});
  const matrix_d twos = matrix_d::Constant(4, 1, 2.0);
  const matrix_d plan = ens.splice({twos, none, none, 1});  // ticks 1..4; ticks 1..3 have two predictions
  REQUIRE(plan.rows() == 4);
  const double w1 = std::exp(-0.5);
  CHECK(plan(0, 0) == doctest::Approx(2.0 * w1 / (1.0 + w1)));  // the older prediction (0) weighs more
  CHECK(plan(3, 0) == doctest::Approx(2.0));                     // tick 4: only the new one
  CHECK_THROWS_WITH_AS(acttok::temporal_ensemble_splice(-1.0), doctest::Contains("m is -1"), acttok::invalid_input);
}

TEST_CASE("the projection splice falls back to the naive splice, counted, when it would amplify the residual") {
  auto p = acttok::projection_splice::of(acttok::dct2{}, 2.0);
  const matrix_d chunk = ramp_chunk(0, 10, 1.0), frozen = ramp_chunk(0, 3), old_plan(0, 2);
  const matrix_d projected = p.splice({chunk, frozen, old_plan, 3});
  CHECK(p.fallbacks() == 0);
  CHECK(std::abs(projected(0, 0) - 3.0) < 0.9);  // continues from the prefix, not from the offset chunk
  p.gain_limit = 0.0;                             // no change allowed past the prefix
  const matrix_d naive = p.splice({chunk, frozen, old_plan, 3});
  CHECK(p.fallbacks() == 1);
  CHECK(naive == chunk.bottomRows(7));
}
