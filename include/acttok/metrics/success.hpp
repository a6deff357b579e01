// SPDX-License-Identifier: Apache-2.0
// acttok: success rate of predicted actions under L1 error thresholds, with Wilson score intervals.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

namespace acttok {

/// The thresholds τ of the continuous-action-heads evaluation: 0.1, 0.2, ..., 0.6 (written as literals, not
/// accumulated, so 0.3 is the double nearest 0.3).
inline constexpr std::array<double, 6> default_l1_thresholds{0.1, 0.2, 0.3, 0.4, 0.5, 0.6};

/// A two-sided confidence interval for a proportion.
struct proportion_interval {
  double lower = 0.0;
  double upper = 1.0;
};

/// Wilson score interval for `successes` out of `trials`:
/// center = (p̂ + z²/2n) / (1 + z²/n), half width = z·sqrt(p̂(1 − p̂)/n + z²/4n²) / (1 + z²/n).
/// The ends are exactly 0 when successes = 0 and exactly 1 when successes = trials (the formula's value, without
/// rounding noise).
/// @param z  standard-normal quantile; the default 1.959963984540054 gives a 95% interval
/// @throws invalid_input  if trials is 0, successes > trials, or z is not finite and > 0
/// @see Wilson, E. B. (1927), "Probable inference, the law of succession, and statistical inference"
template <class = void>
[[nodiscard]] inline proportion_interval wilson_interval(std::size_t successes, std::size_t trials,
                                                         double z = 1.959963984540054) {
  if (trials == 0) detail::raise<invalid_input>("acttok::wilson_interval: trials is 0; a proportion needs trials >= 1");
  if (successes > trials)
    detail::raise<invalid_input>("acttok::wilson_interval: successes = ", successes, " exceeds trials = ", trials);
  if (!std::isfinite(z) || z <= 0.0)
    detail::raise<invalid_input>("acttok::wilson_interval: z = ", z, ", expected a finite value > 0");
  const auto n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double denom = 1.0 + z2 / n;
  const double center = (p + z2 / (2.0 * n)) / denom;
  const double half = z * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n)) / denom;
  proportion_interval ci{center - half, center + half};
  if (successes == 0) ci.lower = 0.0;
  if (successes == trials) ci.upper = 1.0;
  return ci;
}

/// How the per-timestep L1 error is formed from the D absolute errors.
enum class l1_reduction {
  sum,   ///< ‖â_t − a_t‖₁ = Σ_d |â_t,d − a_t,d| (the L1 norm, as the paper writes it; the default)
  mean,  ///< Σ_d |â_t,d − a_t,d| / D (per-dimension mean, comparable across D)
};

/// Success under one threshold.
struct threshold_success {
  double threshold = 0.0;     ///< τ
  std::size_t successes = 0;  ///< timesteps with L1 error < τ
  std::size_t trials = 0;     ///< timesteps evaluated
  double rate = 0.0;          ///< successes / trials
  proportion_interval ci;     ///< Wilson interval of the rate
};

/// Counts, over many predicted/true action pairs (chunks or episodes of any length), the timesteps whose L1 error
/// is below each threshold. Every timestep is one trial, whatever chunk it came from.
/// @see the continuous action heads paper, §3.3: "the per time step L1 error between the predicted 7/14
///      dimensional action and the ground truth action. A prediction is counted as successful if this L1 error is
///      below a threshold τ", τ ∈ {0.1, ..., 0.6}
class success_accumulator {
 public:
  /// @param thresholds  τ values, each finite and ≥ 0 (strictly below τ counts, so τ = 0 never succeeds)
  /// @throws invalid_input  if `thresholds` is empty or has a value that is not finite and ≥ 0 (naming it)
  explicit success_accumulator(std::span<const double> thresholds = default_l1_thresholds,
                               l1_reduction reduction = l1_reduction::sum)
      : thresholds_(thresholds.begin(), thresholds.end()), successes_(thresholds.size(), 0), reduction_(reduction) {
    if (thresholds_.empty()) detail::raise<invalid_input>("acttok::success_accumulator: no thresholds given");
    for (std::size_t k = 0; k < thresholds_.size(); ++k)
      if (!std::isfinite(thresholds_[k]) || thresholds_[k] < 0.0)
        detail::raise<invalid_input>("acttok::success_accumulator: threshold ", k, " is ", thresholds_[k],
                                     ", expected a finite value >= 0");
  }

  /// Adds the timesteps of one prediction.
  /// @param predicted  T×D predicted actions
  /// @param truth      T×D ground-truth actions
  /// @throws invalid_input  if the shapes differ (naming both), D differs from earlier calls, D = 0, or an entry is
  ///                        NaN/Inf (naming the matrix and position)
  void add(const Eigen::Ref<const matrix_d>& predicted, const Eigen::Ref<const matrix_d>& truth) {
    constexpr const char* where = "acttok::success_accumulator::add";
    if (predicted.rows() != truth.rows() || predicted.cols() != truth.cols())
      detail::raise<invalid_input>(where, ": predicted is ", predicted.rows(), "x", predicted.cols(), " but truth is ",
                                   truth.rows(), "x", truth.cols(), "; shapes must match");
    if (predicted.cols() == 0) detail::raise<invalid_input>(where, ": D = 0, expected at least one action dimension");
    if (dims_ != 0 && predicted.cols() != dims_)
      detail::raise<invalid_input>(where, ": D = ", predicted.cols(), " but earlier calls had D = ", dims_);
    dims_ = predicted.cols();
    for (index t = 0; t < predicted.rows(); ++t) {
      double err = 0.0;
      for (index d = 0; d < dims_; ++d) {
        if (!std::isfinite(predicted(t, d)))
          detail::raise<invalid_input>(where, ": predicted has ", predicted(t, d), " at (t=", t, ", d=", d, ")");
        if (!std::isfinite(truth(t, d)))
          detail::raise<invalid_input>(where, ": truth has ", truth(t, d), " at (t=", t, ", d=", d, ")");
        err += std::abs(predicted(t, d) - truth(t, d));
      }
      if (reduction_ == l1_reduction::mean) err /= static_cast<double>(dims_);
      for (std::size_t k = 0; k < thresholds_.size(); ++k) successes_[k] += err < thresholds_[k] ? 1U : 0U;
      ++trials_;
    }
  }

  /// Timesteps added so far.
  [[nodiscard]] std::size_t trials() const noexcept { return trials_; }

  /// One entry per threshold, in the order given.
  /// @param z  standard-normal quantile of the Wilson intervals (default: 95%)
  /// @throws invalid_input  if no timesteps were added, or z is invalid
  [[nodiscard]] std::vector<threshold_success> result(double z = 1.959963984540054) const {
    if (trials_ == 0) detail::raise<invalid_input>("acttok::success_accumulator::result: no timesteps were added");
    std::vector<threshold_success> out;
    out.reserve(thresholds_.size());
    for (std::size_t k = 0; k < thresholds_.size(); ++k)
      out.push_back({thresholds_[k], successes_[k], trials_,
                     static_cast<double>(successes_[k]) / static_cast<double>(trials_),
                     wilson_interval(successes_[k], trials_, z)});
    return out;
  }

 private:
  std::vector<double> thresholds_;
  std::vector<std::size_t> successes_;
  std::size_t trials_ = 0;
  index dims_ = 0;
  l1_reduction reduction_;
};

/// Success rates of one prediction under each threshold (see success_accumulator).
/// @param predicted   T×D predicted actions
/// @param truth       T×D ground-truth actions
/// @param thresholds  τ values (default 0.1 ... 0.6)
/// @throws invalid_input  as success_accumulator (shapes, D, non-finite values, thresholds), or if T = 0
template <class = void>
[[nodiscard]] inline std::vector<threshold_success> success_under_l1(
    const Eigen::Ref<const matrix_d>& predicted, const Eigen::Ref<const matrix_d>& truth,
    std::span<const double> thresholds = default_l1_thresholds, l1_reduction reduction = l1_reduction::sum) {
  success_accumulator acc(thresholds, reduction);
  acc.add(predicted, truth);
  return acc.result();
}

}  // namespace acttok
