// SPDX-License-Identifier: Apache-2.0
// acttok: deterministic synthetic manipulation demonstrations (reaches, grasps, holds, noise) for tests and demos.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/labeled_dataset.hpp"

namespace acttok {

/// What `generate_synthetic` produces. Defaults: 50 episodes of 100–300 steps of a single 7-D arm at 20 Hz.
///
/// Every episode is one task (round-robin over the first `tasks` of pick_place, push, pick_rotate, wipe) performed
/// by each arm: minimum-jerk reaches between waypoints around randomly placed objects, grasps that toggle the
/// gripper between −1 (open) and +1 (closed) over a short smooth ramp, random pauses (holds), and small additive
/// noise on the pose dimensions. Actions are absolute end-effector targets: x, y, z in metres, roll, pitch, yaw in
/// radians (no wrap-around), then the gripper.
struct synthetic_options {
  std::uint64_t seed = 0x5EED5EEDULL;  ///< episode e uses a stream derived from (seed, e) only
  index episodes = 50;                 ///< count of episodes, ≥ 1
  index min_length = 100;              ///< shortest episode in steps, ≥ 32
  index max_length = 300;              ///< longest episode in steps, ≥ min_length
  double control_hz = 20.0;            ///< control rate; converts time-based features (gripper ramps) to steps
  index arms = 1;                      ///< 1: 7-D (6 EEF + gripper); 2: 14-D (left 7 then right 7)
  index tasks = 4;                     ///< how many of the 4 task programs the episodes cycle through, in [1, 4]
  double noise_std = 0.001;            ///< standard deviation of the pose noise (m and rad), ≥ 0
  double gripper_ramp_s = 0.15;        ///< duration of a gripper toggle in seconds, ≥ 0 (0: one step)

  /// The default single-arm preset: 7-D, 50 episodes.
  [[nodiscard]] static synthetic_options single_arm() { return {}; }
  /// The bimanual preset: 14-D (two arms side by side, mirrored workspaces), otherwise the defaults.
  [[nodiscard]] static synthetic_options bimanual() {
    synthetic_options o;
    o.arms = 2;
    return o;
  }
};

namespace detail {

/// splitmix64 (Steele, Lea, Flood 2014): seeds the generator and derives per-episode streams.
[[nodiscard]] constexpr std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// xoshiro256** (Blackman & Vigna 2018) with hand-written transforms. std::uniform_real_distribution and
/// std::normal_distribution are not specified bit for bit and differ between standard libraries; these use only
/// integer operations, +, −, ×, ÷ and sqrt (all exactly rounded in IEEE 754), so the same seed gives the same bits
/// everywhere, as long as the compiler does not fuse multiply-adds (x86-64 default builds do not).
class xoshiro256ss {
 public:
  explicit xoshiro256ss(std::uint64_t seed) noexcept {
    std::uint64_t s = seed;
    for (auto& word : s_) word = splitmix64(s);
  }
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi].
  index uniform_int(index lo, index hi) noexcept {
    const auto span = static_cast<double>(hi - lo + 1);
    return std::min(hi, lo + static_cast<index>(uniform() * span));
  }
  /// Approximately standard normal: the Irwin–Hall sum of 12 uniforms minus 6 (mean 0, variance 1, tails cut at
  /// ±6). Sensor noise needs no exact tails, and this avoids log/cos, whose results differ between libms.
  double normal() noexcept {
    double sum = 0.0;
    for (int i = 0; i < 12; ++i) sum += uniform();
    return sum - 6.0;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

/// End-effector pose: x, y, z, roll, pitch, yaw.
using synthetic_pose = std::array<double, 6>;

/// One step of a task program.
struct synthetic_phase {
  enum class kind { move, hold, grip } what = kind::hold;
  synthetic_pose target{};  // move: where to go (hold and grip keep the current pose)
  double seconds = 0.0;     // nominal duration before time-scaling to the episode length
  double gripper = -1.0;    // grip: the gripper value to ramp to (−1 open, +1 closed)
};

/// The minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (Flash & Hogan 1985): zero velocity and acceleration at both
/// ends, so consecutive reaches join smoothly.
[[nodiscard]] constexpr double minimum_jerk(double tau) noexcept {
  const double t3 = tau * tau * tau;
  return t3 * (10.0 + tau * (-15.0 + 6.0 * tau));
}

inline constexpr std::array<std::string_view, 4> synthetic_task_names{"pick_place", "push", "pick_rotate", "wipe"};

/// Builds the phases of `task` for one arm whose workspace is centred at lateral offset `y_center`.
template <class = void>
inline std::vector<synthetic_phase> plan_synthetic_task(index task, double y_center, const synthetic_pose& home,
                                                        xoshiro256ss& rng) {
  using kind = synthetic_phase::kind;
  std::vector<synthetic_phase> phases;
  synthetic_pose current = home;
  constexpr double table_z = 0.02;
  const double base_roll = home[3];
  const auto tilt = [&] { return rng.uniform(-0.05, 0.05); };  // small wrist wobble at each waypoint
  const auto pose_at = [&](double x, double y, double z, double yaw) {
    return synthetic_pose{x, y, z, base_roll + tilt(), tilt(), yaw};
  };
  // Reaches take longer for longer distances and larger rotations, with some human-like variation.
  const auto move = [&](const synthetic_pose& target) {
    const double dx = target[0] - current[0];
    const double dy = target[1] - current[1];
    const double dz = target[2] - current[2];
    const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double turn = std::abs(target[5] - current[5]);
    phases.push_back({kind::move, target, (0.5 + dist / 0.25 + turn / 1.5) * rng.uniform(0.85, 1.15), 0.0});
    current = target;
    if (rng.uniform() < 0.3) phases.push_back({kind::hold, current, rng.uniform(0.1, 0.5), 0.0});
  };
  const auto grip = [&](double value) { phases.push_back({kind::grip, current, rng.uniform(0.2, 0.4), value}); };
  const auto place = [&] {  // an object or goal position on the table, in this arm's workspace
    return std::array<double, 2>{rng.uniform(0.40, 0.65), y_center + rng.uniform(-0.15, 0.15)};
  };
  std::array<double, 2> obj = place();
  std::array<double, 2> goal = place();
  for (int tries = 0; tries < 16; ++tries) {  // keep object and goal apart so the transfer is a real motion
    const double gx = goal[0] - obj[0];
    const double gy = goal[1] - obj[1];
    if (gx * gx + gy * gy >= 0.1 * 0.1) break;
    goal = place();
  }
  const double obj_yaw = rng.uniform(-0.8, 0.8);
  const double goal_yaw = rng.uniform(-0.8, 0.8);
  const double hover = rng.uniform(0.10, 0.16);

  switch (task) {
    case 0:  // pick_place: reach, descend, grasp, lift, transfer, descend, release, retreat
      move(pose_at(obj[0], obj[1], table_z + hover, obj_yaw));
      move(pose_at(obj[0], obj[1], table_z + 0.01, obj_yaw));
      grip(1.0);
      move(pose_at(obj[0], obj[1], table_z + hover, obj_yaw));
      move(pose_at(goal[0], goal[1], table_z + hover, goal_yaw));
      move(pose_at(goal[0], goal[1], table_z + 0.03, goal_yaw));
      grip(-1.0);
      move(pose_at(goal[0], goal[1], table_z + hover, goal_yaw));
      move(home);
      break;
    case 1: {  // push: close the fingers, get behind the object, push it in a straight line, lift away
      const double gx = goal[0] - obj[0];
      const double gy = goal[1] - obj[1];
      const double norm = std::sqrt(gx * gx + gy * gy);
      const double ux = gx / norm;
      const double uy = gy / norm;
      grip(1.0);
      move(pose_at(obj[0] - 0.06 * ux, obj[1] - 0.06 * uy, table_z + hover, obj_yaw));
      move(pose_at(obj[0] - 0.06 * ux, obj[1] - 0.06 * uy, table_z + 0.015, obj_yaw));
      move(pose_at(goal[0] - 0.06 * ux, goal[1] - 0.06 * uy, table_z + 0.015, obj_yaw));
      move(pose_at(goal[0] - 0.06 * ux, goal[1] - 0.06 * uy, table_z + hover, obj_yaw));
      move(home);
      break;
    }
    case 2: {  // pick_rotate: grasp, lift a little, turn the wrist, put down, release
      const double turn = (rng.uniform() < 0.5 ? -1.0 : 1.0) * rng.uniform(0.8, 1.5);
      move(pose_at(obj[0], obj[1], table_z + hover, obj_yaw));
      move(pose_at(obj[0], obj[1], table_z + 0.01, obj_yaw));
      grip(1.0);
      move(pose_at(obj[0], obj[1], table_z + 0.05, obj_yaw));
      move(pose_at(obj[0], obj[1], table_z + 0.05, obj_yaw + turn));
      move(pose_at(obj[0], obj[1], table_z + 0.01, obj_yaw + turn));
      grip(-1.0);
      move(pose_at(obj[0], obj[1], table_z + hover, obj_yaw + turn));
      move(home);
      break;
    }
    default: {  // wipe: hold a tool, strokes back and forth on the table, retreat
      const double half = rng.uniform(0.05, 0.09);
      const double ax = rng.uniform(-1.0, 1.0);
      const double ay = rng.uniform(-1.0, 1.0);
      const double an = std::max(std::sqrt(ax * ax + ay * ay), 1e-3);
      const double ux = ax / an;
      const double uy = ay / an;
      const index strokes = rng.uniform_int(3, 5);
      grip(1.0);
      move(pose_at(obj[0] - half * ux, obj[1] - half * uy, table_z + hover, obj_yaw));
      move(pose_at(obj[0] - half * ux, obj[1] - half * uy, table_z + 0.01, obj_yaw));
      for (index s = 0; s < strokes; ++s) {
        const double sign = s % 2 == 0 ? 1.0 : -1.0;
        move(pose_at(obj[0] + sign * half * ux, obj[1] + sign * half * uy, table_z + 0.01, obj_yaw));
      }
      move(pose_at(current[0], current[1], table_z + hover, obj_yaw));
      grip(-1.0);
      move(home);
      break;
    }
  }
  return phases;
}

/// Renders `phases` into columns [col, col + 7) of `out` (rows 1..L−1; row 0 is the start pose), time-scaled so
/// they fill the episode exactly. Gripper ramps keep their physical duration (`ramp_steps`); moves and holds share
/// the remaining steps in proportion to their nominal durations (largest-remainder rounding, at least one step
/// each).
template <class = void>
inline void render_synthetic_arm(std::vector<synthetic_phase> phases, const synthetic_pose& start, index ramp_steps,
                                 matrix_d& out, index col) {
  const index length = out.rows();
  index grips = 0;
  for (const auto& p : phases) grips += p.what == synthetic_phase::kind::grip ? 1 : 0;
  // Short episodes: ramps may take at most a quarter of the steps.
  const index ramp = grips == 0 ? 0 : std::max<index>(1, std::min(ramp_steps, (length / 4) / grips));
  const index available = length - 1 - grips * ramp;  // steps for moves, holds and post-ramp settling
  // Every phase needs a step. Pauses are optional, so a very short episode drops them (with min_length >= 32 and
  // at most 11 moves and grips per program this always leaves enough room).
  if (available < static_cast<index>(phases.size()))
    std::erase_if(phases, [](const synthetic_phase& p) { return p.what == synthetic_phase::kind::hold; });
  const auto n = static_cast<index>(phases.size());
  ACTTOK_ASSERT(available >= n);
  double total_seconds = 0.0;
  for (const auto& p : phases) total_seconds += p.seconds;
  std::vector<index> steps(phases.size(), 1);
  std::vector<std::pair<double, index>> remainders;
  index assigned = n;
  const auto spare = static_cast<double>(available - n);
  for (index i = 0; i < n; ++i) {
    const double share = spare * phases[static_cast<std::size_t>(i)].seconds / total_seconds;
    const auto whole = static_cast<index>(std::floor(share));
    steps[static_cast<std::size_t>(i)] += whole;
    assigned += whole;
    remainders.emplace_back(share - static_cast<double>(whole), i);
  }
  // Largest fractional parts first; ties by phase index keep this deterministic.
  std::sort(remainders.begin(), remainders.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  for (std::size_t k = 0; assigned < available; ++k, ++assigned)
    ++steps[static_cast<std::size_t>(remainders[k].second)];

  synthetic_pose pose = start;
  double gripper = -1.0;
  index row = 0;
  const auto emit = [&](const synthetic_pose& p, double g) {
    for (int d = 0; d < 6; ++d) out(row, col + d) = p[static_cast<std::size_t>(d)];
    out(row, col + 6) = g;
    ++row;
  };
  emit(pose, gripper);
  for (index i = 0; i < n; ++i) {
    const auto& p = phases[static_cast<std::size_t>(i)];
    const index k = steps[static_cast<std::size_t>(i)];
    if (p.what == synthetic_phase::kind::move) {
      const synthetic_pose from = pose;
      for (index j = 1; j <= k; ++j) {
        const double s = minimum_jerk(static_cast<double>(j) / static_cast<double>(k));
        for (std::size_t d = 0; d < 6; ++d) pose[d] = from[d] + (p.target[d] - from[d]) * s;
        emit(pose, gripper);
      }
      pose = p.target;  // exact end point, whatever the rounding of the last step
    } else if (p.what == synthetic_phase::kind::grip) {
      const double from = gripper;
      for (index j = 1; j <= ramp; ++j) {
        const double s = minimum_jerk(static_cast<double>(j) / static_cast<double>(ramp));
        emit(pose, j == ramp ? p.gripper : from + (p.gripper - from) * s);
      }
      gripper = p.gripper;
      for (index j = 0; j < k; ++j) emit(pose, gripper);  // fingers settle: the arm holds still
    } else {
      for (index j = 0; j < k; ++j) emit(pose, gripper);
    }
  }
  ACTTOK_ASSERT(row == length);
}

}  // namespace detail

/// The name of task program `task` (0 pick_place, 1 push, 2 pick_rotate, 3 wipe).
/// @throws invalid_input  if task is outside [0, 4)
template <class = void>
[[nodiscard]] inline std::string synthetic_task_name(index task) {
  if (task < 0 || task >= static_cast<index>(detail::synthetic_task_names.size()))
    detail::raise<invalid_input>("acttok::synthetic_task_name: task ", task, " is outside [0, 4)");
  return std::string(detail::synthetic_task_names[static_cast<std::size_t>(task)]);
}

/// The task of episode `episode` under `options`: tasks are assigned round-robin, episode e does task e % tasks.
template <class = void>
[[nodiscard]] inline index synthetic_task_of(const synthetic_options& options, index episode) noexcept {
  return options.tasks > 0 ? episode % options.tasks : 0;
}

/// Generates synthetic demonstrations (see synthetic_options). Deterministic: the same options give the same bits
/// on every platform and standard library (no std distributions, no transcendental functions); episode e depends
/// only on (seed, e, the length range and the other options), so asking for fewer episodes gives a prefix.
/// @returns  name "synthetic-7d" or "synthetic-14d"; columns x, y, z, roll, pitch, yaw, gripper (prefixed left_ /
///           right_ for two arms); episodes of lengths uniform in [min_length, max_length]
/// @throws invalid_input  naming the option and its value when an option is outside its documented range
template <class = void>
[[nodiscard]] inline labeled_dataset generate_synthetic(const synthetic_options& options = {}) {
  constexpr std::string_view where = "acttok::generate_synthetic";
  const auto& o = options;
  if (o.episodes < 1) detail::raise<invalid_input>(where, ": episodes = ", o.episodes, ", expected >= 1");
  if (o.min_length < 32)
    detail::raise<invalid_input>(where, ": min_length = ", o.min_length, ", expected >= 32 (room for every phase)");
  if (o.max_length < o.min_length)
    detail::raise<invalid_input>(where, ": max_length = ", o.max_length, " is below min_length = ", o.min_length);
  if (!std::isfinite(o.control_hz) || o.control_hz <= 0.0)
    detail::raise<invalid_input>(where, ": control_hz = ", o.control_hz, ", expected a finite value > 0");
  if (o.arms != 1 && o.arms != 2) detail::raise<invalid_input>(where, ": arms = ", o.arms, ", expected 1 or 2");
  if (o.tasks < 1 || o.tasks > 4) detail::raise<invalid_input>(where, ": tasks = ", o.tasks, ", expected 1 to 4");
  if (!std::isfinite(o.noise_std) || o.noise_std < 0.0)
    detail::raise<invalid_input>(where, ": noise_std = ", o.noise_std, ", expected a finite value >= 0");
  if (!std::isfinite(o.gripper_ramp_s) || o.gripper_ramp_s < 0.0 || o.gripper_ramp_s > 10.0)
    detail::raise<invalid_input>(where, ": gripper_ramp_s = ", o.gripper_ramp_s, ", expected a value in [0, 10]");

  const index dims = 7 * o.arms;
  labeled_dataset out;
  out.name = o.arms == 1 ? "synthetic-7d" : "synthetic-14d";
  constexpr std::array<const char*, 7> names{"x", "y", "z", "roll", "pitch", "yaw", "gripper"};
  for (index a = 0; a < o.arms; ++a)
    for (const char* n : names)
      out.columns.push_back(std::string(o.arms == 1 ? "" : (a == 0 ? "left_" : "right_")) + n);
  const auto ramp_steps = std::max<index>(1, static_cast<index>(std::llround(o.gripper_ramp_s * o.control_hz)));

  out.episodes.reserve(static_cast<std::size_t>(o.episodes));
  for (index e = 0; e < o.episodes; ++e) {
    // An independent stream per episode: mixing (seed, e) through splitmix64 decorrelates neighbouring episodes.
    std::uint64_t mix = o.seed ^ (0xD1B54A32D192ED03ULL * static_cast<std::uint64_t>(e + 1));
    detail::xoshiro256ss rng(detail::splitmix64(mix));
    const index length = rng.uniform_int(o.min_length, o.max_length);
    const index task = synthetic_task_of(o, e);
    matrix_d ep(length, dims);
    for (index a = 0; a < o.arms; ++a) {
      // Two arms stand side by side; each works in its own half of the table.
      const double y_center = o.arms == 1 ? 0.0 : (a == 0 ? 0.22 : -0.22);
      const detail::synthetic_pose home{rng.uniform(0.42, 0.48),  y_center + rng.uniform(-0.03, 0.03),
                                        rng.uniform(0.28, 0.34),  3.14159 + rng.uniform(-0.05, 0.05),
                                        rng.uniform(-0.05, 0.05), rng.uniform(-0.3, 0.3)};
      const auto phases = detail::plan_synthetic_task(task, y_center, home, rng);
      detail::render_synthetic_arm(phases, home, ramp_steps, ep, 7 * a);
      if (o.noise_std > 0.0)
        for (index t = 0; t < length; ++t)
          for (index d = 0; d < 6; ++d) ep(t, 7 * a + d) += o.noise_std * rng.normal();
    }
    out.episodes.push_back(std::move(ep));
  }
  return out;
}

}  // namespace acttok
