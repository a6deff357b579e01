// SPDX-License-Identifier: Apache-2.0
// acttok: trajectory smoothness (A-VI, A-AI), task complexity and policy instability (Stable-FAST eqs. 2-5).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <span>
#include <string_view>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

namespace acttok {

/// Which smoothness metric a complexity or instability is measured with.
enum class smoothness_metric {
  a_vi,  ///< second differences (eq. 2)
  a_ai,  ///< third differences (eq. 3)
};

namespace detail {

/// Refuses empty or non-finite trajectories, naming the position of the first bad value.
template <class Tag = void>
inline void check_trajectory(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& x, std::string_view where, index min_rows) {
  if (x.rows() < min_rows)
    raise<invalid_input>(where, ": the trajectory has N = ", x.rows(), " steps, needs N >= ", min_rows,
                         " (the mean runs over N - ", min_rows - 1, " differences)");
  if (x.cols() == 0) raise<invalid_input>(where, ": the trajectory has D = 0 action dimensions, needs D >= 1");
  for (index t = 0; t < x.rows(); ++t)
    for (index d = 0; d < x.cols(); ++d)
      if (!std::isfinite(x(t, d)))
        raise<invalid_input>(where, ": the trajectory has ", x(t, d), " at (t=", t, ", d=", d,
                             "); values must be finite");
}

/// Mean over t of ‖Δ^order a_t‖₁, with the binomial stencils of eqs. 2 and 3 written out (no temporaries).
template <class Tag = void>
inline double mean_l1_difference(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& x, int order, std::string_view where) {
  check_trajectory(x, where, order + 1);
  double total = 0.0;
  for (index t = order; t < x.rows(); ++t) {
    for (index d = 0; d < x.cols(); ++d) {
      const double v = order == 2 ? x(t, d) - 2.0 * x(t - 1, d) + x(t - 2, d)
                                  : x(t, d) - 3.0 * x(t - 1, d) + 3.0 * x(t - 2, d) - x(t - 3, d);
      total += std::abs(v);
    }
  }
  return total / static_cast<double>(x.rows() - order);
}

}  // namespace detail

/// A-VI (action velocity metric) of one trajectory: the mean over t = 3..N of the L1 norm (sum over the D action
/// dimensions) of the second difference a_t − 2a_{t−1} + a_{t−2}; N − 2 terms.
/// @param trajectory  N×D, one row per timestep
/// @returns           ≥ 0; 0 for piecewise-linear motion at constant velocity
/// @throws invalid_input  if N < 3 (naming N), D = 0, or a value is NaN/Inf (naming its position)
/// @see Stable-FAST, eq. 2, after Valle et al. 2025
template <class Tag = void>
[[nodiscard]] inline double a_vi(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& trajectory) {
  return detail::mean_l1_difference(trajectory, 2, "acttok::a_vi");
}

/// A-AI (action acceleration metric) of one trajectory: the mean over t = 4..N of the L1 norm of the third
/// difference a_t − 3a_{t−1} + 3a_{t−2} − a_{t−3}; N − 3 terms.
/// @param trajectory  N×D, one row per timestep
/// @throws invalid_input  if N < 4 (naming N), D = 0, or a value is NaN/Inf
/// @see Stable-FAST, eq. 3
template <class Tag = void>
[[nodiscard]] inline double a_ai(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& trajectory) {
  return detail::mean_l1_difference(trajectory, 3, "acttok::a_ai");
}

/// A-VI or A-AI of one trajectory, by `metric`.
/// @throws invalid_input  as a_vi / a_ai
template <class Tag = void>
[[nodiscard]] inline double smoothness(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& trajectory,
                                       smoothness_metric metric) {
  return metric == smoothness_metric::a_vi ? a_vi(trajectory) : a_ai(trajectory);
}

/// Action complexity of a task: the mean of A-VI (or A-AI) over its expert demonstrations, each demonstration
/// weighted equally whatever its length.
/// @param demonstrations  the expert trajectories of one task, each N_i×D
/// @throws invalid_input  if there are no demonstrations, or one is too short / non-finite (naming its index)
/// @see Stable-FAST, eq. 4
template <class Tag = void>
[[nodiscard]] inline double task_complexity(std::span<const lazy_t<Tag, matrix_d>> demonstrations,
                                            smoothness_metric metric = smoothness_metric::a_vi) {
  if (demonstrations.empty()) detail::raise<invalid_input>("acttok::task_complexity: no demonstrations given");
  double total = 0.0;
  for (std::size_t i = 0; i < demonstrations.size(); ++i) {
    try {
      total += smoothness(demonstrations[i], metric);
    } catch (const invalid_input& e) {
      detail::raise<invalid_input>("acttok::task_complexity: demonstration ", i, ": ", e.what());
    }
  }
  return total / static_cast<double>(demonstrations.size());
}

/// Action instability of a policy on a task: the mean A-VI (or A-AI) of its rollouts minus the task's expert
/// complexity. Near 0 means as smooth as the expert; negative means smoother than the expert.
/// @param rollouts           the policy's trajectories on the task (Stable-FAST uses successful rollouts only)
/// @param expert_complexity  task_complexity of the expert demonstrations, with the same metric
/// @throws invalid_input  if there are no rollouts, one is too short or non-finite, or expert_complexity is not
///                        finite and ≥ 0
/// @see Stable-FAST, eq. 5
template <class Tag = void>
[[nodiscard]] inline double instability(std::span<const lazy_t<Tag, matrix_d>> rollouts, double expert_complexity,
                                        smoothness_metric metric = smoothness_metric::a_vi) {
  if (!std::isfinite(expert_complexity) || expert_complexity < 0.0)
    detail::raise<invalid_input>("acttok::instability: expert_complexity is ", expert_complexity,
                                 ", expected a finite value >= 0 (a task_complexity)");
  if (rollouts.empty()) detail::raise<invalid_input>("acttok::instability: no rollouts given");
  return task_complexity(rollouts, metric) - expert_complexity;
}

/// Instability of `rollouts` against the expert `demonstrations` of the same task (eq. 5 with eq. 4 inline).
/// @throws invalid_input  as task_complexity, for either set
template <class Tag = void>
[[nodiscard]] inline double instability(std::span<const lazy_t<Tag, matrix_d>> rollouts,
                                        std::span<const lazy_t<Tag, matrix_d>> demonstrations,
                                        smoothness_metric metric = smoothness_metric::a_vi) {
  return instability(rollouts, task_complexity(demonstrations, metric), metric);
}

}  // namespace acttok
