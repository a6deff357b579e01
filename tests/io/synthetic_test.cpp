// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/data/synthetic.hpp: determinism, shapes, gripper values, smoothness, option checks.
#include "acttok/data/synthetic.hpp"

#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "acttok/metrics/smoothness.hpp"

namespace {

bool same_bits(const acttok::labeled_dataset& a, const acttok::labeled_dataset& b) {
  if (a.episodes.size() != b.episodes.size()) return false;
  for (std::size_t e = 0; e < a.episodes.size(); ++e) {
    const auto& x = a.episodes[e];
    const auto& y = b.episodes[e];
    if (x.rows() != y.rows() || x.cols() != y.cols()) return false;
    if (std::memcmp(x.data(), y.data(), sizeof(double) * static_cast<std::size_t>(x.size())) != 0) return false;
  }
  return true;
}

/// Gripper toggles of one column: changes between the −1 and +1 plateaus.
int toggles(const acttok::matrix_d& ep, acttok::index col) {
  int count = 0;
  double plateau = ep(0, col);
  for (acttok::index t = 1; t < ep.rows(); ++t) {
    const double g = ep(t, col);
    if ((g == 1.0 || g == -1.0) && g != plateau) {
      ++count;
      plateau = g;
    }
  }
  return count;
}

}  // namespace

TEST_CASE("the default synthetic set: 50 single-arm episodes of 100-300 steps, in milliseconds") {
  const auto start = std::chrono::steady_clock::now();
  const auto data = acttok::generate_synthetic();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  MESSAGE("generated " << data.steps() << " steps x " << data.dims() << " dims in " << ms << " ms");
#ifdef NDEBUG
  CHECK(ms < 50.0);
#endif
  CHECK(data.name == "synthetic-7d");
  CHECK(data.columns == std::vector<std::string>{"x", "y", "z", "roll", "pitch", "yaw", "gripper"});
  REQUIRE(data.episodes.size() == 50);
  acttok::index shortest = 1000, longest = 0;
  for (const auto& ep : data.episodes) {
    CHECK(ep.cols() == 7);
    CHECK(ep.rows() >= 100);
    CHECK(ep.rows() <= 300);
    CHECK(ep.allFinite());
    CHECK(ep.col(2).minCoeff() > 0.0);  // never below the table
    shortest = std::min(shortest, ep.rows());
    longest = std::max(longest, ep.rows());
  }
  CHECK(longest - shortest > 100);  // lengths are spread over the range, not constant
}

TEST_CASE("synthetic generation is deterministic and seeded per episode") {
  const auto a = acttok::generate_synthetic();
  CHECK(same_bits(a, acttok::generate_synthetic()));
  acttok::synthetic_options other;
  other.seed = 7;
  CHECK_FALSE(same_bits(a, acttok::generate_synthetic(other)));
  // Fewer episodes give a prefix: episode e depends only on (seed, e).
  acttok::synthetic_options few;
  few.episodes = 5;
  const auto b = acttok::generate_synthetic(few);
  REQUIRE(b.episodes.size() == 5);
  for (std::size_t e = 0; e < 5; ++e) CHECK(b.episodes[e] == a.episodes[e]);
  // Episodes of the same task differ (random placements), so the set is not one demo repeated.
  CHECK(a.episodes[0].row(20) != a.episodes[4].row(20));
}

TEST_CASE("the bimanual preset has 14 labelled dimensions") {
  const auto data = acttok::generate_synthetic(acttok::synthetic_options::bimanual());
  CHECK(data.name == "synthetic-14d");
  REQUIRE(data.dims() == 14);
  CHECK(data.columns[0] == "left_x");
  CHECK(data.columns[6] == "left_gripper");
  CHECK(data.columns[13] == "right_gripper");
  for (const auto& ep : data.episodes) {
    CHECK(ep.cols() == 14);
    CHECK(ep.col(1).mean() > 0.0);  // the left arm works on the left (+y) half
    CHECK(ep.col(8).mean() < 0.0);  // the right arm on the right half
  }
}

TEST_CASE("gripper values are -1 or +1 except during short ramps, and every program toggles") {
  for (const auto& options : {acttok::synthetic_options::single_arm(), acttok::synthetic_options::bimanual()}) {
    const auto data = acttok::generate_synthetic(options);
    // 0.15 s at 20 Hz → 3-step ramps, of which the last value is already the target: ≤ 2 in-between values each.
    const auto ramp = static_cast<acttok::index>(std::llround(options.gripper_ramp_s * options.control_hz));
    for (std::size_t e = 0; e < data.episodes.size(); ++e) {
      const auto& ep = data.episodes[e];
      const acttok::index task = acttok::synthetic_task_of(options, static_cast<acttok::index>(e));
      for (acttok::index arm = 0; arm < options.arms; ++arm) {
        const acttok::index g = 7 * arm + 6;
        CAPTURE(e);
        CHECK(ep(0, g) == -1.0);  // episodes start with the gripper open
        CHECK(ep.col(g).minCoeff() >= -1.0);
        CHECK(ep.col(g).maxCoeff() <= 1.0);
        acttok::index between = 0;
        for (acttok::index t = 0; t < ep.rows(); ++t) between += (ep(t, g) != 1.0 && ep(t, g) != -1.0) ? 1 : 0;
        const int n = toggles(ep, g);
        CHECK(n == (task == 1 ? 1 : 2));  // push closes once and stays closed; the others grasp and release
        CHECK(between <= n * (ramp - 1));
        CHECK(between >= n * (ramp - 1));  // the ramp is really there (not a jump)
      }
    }
  }
}

TEST_CASE("synthetic arm motion is smooth: A-VI far below white noise of the same spread") {
  const auto data = acttok::generate_synthetic();
  double ratio_sum = 0.0;
  double worst = 0.0;
  acttok::detail::xoshiro256ss rng(123);
  for (const auto& ep : data.episodes) {
    const acttok::matrix_d arm = ep.leftCols(6);
    // White noise with each dimension's own standard deviation.
    acttok::matrix_d noise(arm.rows(), 6);
    for (acttok::index d = 0; d < 6; ++d) {
      const double mean = arm.col(d).mean();
      const double sd = std::sqrt((arm.col(d).array() - mean).square().mean());
      for (acttok::index t = 0; t < arm.rows(); ++t) noise(t, d) = sd * rng.normal();
    }
    const double ratio = acttok::a_vi(arm) / acttok::a_vi(noise);
    ratio_sum += ratio;
    worst = std::max(worst, ratio);
  }
  const double mean_ratio = ratio_sum / static_cast<double>(data.episodes.size());
  MESSAGE("A-VI(synthetic arm) / A-VI(white noise): mean " << mean_ratio << ", worst " << worst);
  CHECK(worst < 0.1);
  // Without sensor noise the motion is smoother still.
  acttok::synthetic_options clean;
  clean.noise_std = 0.0;
  const auto quiet = acttok::generate_synthetic(clean);
  CHECK(acttok::a_vi(quiet.episodes[0].leftCols(6)) < acttok::a_vi(data.episodes[0].leftCols(6)));
}

TEST_CASE("synthetic options are checked, naming the option and its value") {
  acttok::synthetic_options o;
  o.min_length = 10;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("min_length = 10, expected >= 32"),
                       acttok::invalid_input);
  o = {};
  o.max_length = 50;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("max_length = 50 is below min_length"),
                       acttok::invalid_input);
  o = {};
  o.arms = 3;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("arms = 3, expected 1 or 2"),
                       acttok::invalid_input);
  o = {};
  o.control_hz = 0.0;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("control_hz = 0"), acttok::invalid_input);
  o = {};
  o.tasks = 5;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("tasks = 5, expected 1 to 4"),
                       acttok::invalid_input);
  o = {};
  o.noise_std = -1.0;
  CHECK_THROWS_WITH_AS((void)acttok::generate_synthetic(o), doctest::Contains("noise_std = -1"), acttok::invalid_input);
  CHECK(acttok::synthetic_task_name(3) == "wipe");
  CHECK_THROWS_WITH_AS((void)acttok::synthetic_task_name(4), doctest::Contains("task 4 is outside [0, 4)"),
                       acttok::invalid_input);
}

TEST_CASE("short episodes and high control rates still fill every step") {
  acttok::synthetic_options o;
  o.min_length = 32;
  o.max_length = 40;
  o.control_hz = 200.0;  // 30-step ramps requested: squeezed to fit
  o.episodes = 40;
  const auto data = acttok::generate_synthetic(o);
  for (const auto& ep : data.episodes) {
    CHECK(ep.rows() >= 32);
    CHECK(ep.rows() <= 40);
    CHECK(ep.allFinite());
    CHECK(ep.col(6).minCoeff() >= -1.0);
  }
}
