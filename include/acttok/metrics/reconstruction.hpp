// SPDX-License-Identifier: Apache-2.0
// acttok: reconstruction error of decoded actions against the originals (overall and per dimension).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

namespace acttok {

/// Error statistics of a reconstruction. Overall figures pool every entry; per-dimension figures are over the
/// absolute errors |x̂ − x| of one action dimension across all timesteps. Standard deviations are population ones
/// (divide by n), matching numpy's default `std`.
struct reconstruction_error {
  index rows = 0;                    ///< timesteps compared (summed over chunks)
  index dims = 0;                    ///< D
  double mae = 0.0;                  ///< mean |x̂ − x| over all rows × D entries
  double rmse = 0.0;                 ///< sqrt(mean (x̂ − x)²) over all entries
  double max_abs = 0.0;              ///< max |x̂ − x| over all entries
  std::vector<double> dim_mean_abs;  ///< per dimension: mean |x̂ − x|
  std::vector<double> dim_std_abs;   ///< per dimension: population std of |x̂ − x|
  std::vector<double> dim_max_abs;   ///< per dimension: max |x̂ − x|
};

template <class = void>
[[nodiscard]] inline reconstruction_error measure_reconstruction(const Eigen::Ref<const matrix_d>& original,
                                                                 const Eigen::Ref<const matrix_d>& reconstruction);

/// Aggregates reconstruction errors over many chunks of different lengths (same D), so that every timestep counts
/// once: the result equals reconstruction error of all chunks stacked into one matrix. Uses Welford's update for the
/// per-dimension spread, so long runs do not lose precision to cancellation.
class reconstruction_accumulator {
 public:
  /// Adds one chunk and its reconstruction.
  /// @param original        H×D actions
  /// @param reconstruction  H×D decoded actions
  /// @throws invalid_input  if the shapes differ (naming both), D differs from earlier chunks, the chunk is empty,
  ///                        or an entry is NaN/Inf (naming the matrix and the position)
  void add(const Eigen::Ref<const matrix_d>& original, const Eigen::Ref<const matrix_d>& reconstruction) {
    add_impl(original, reconstruction, "acttok::reconstruction_accumulator::add");
  }

  /// Timesteps added so far.
  [[nodiscard]] index rows() const noexcept { return rows_; }

  /// The statistics of everything added.
  /// @throws invalid_input  if nothing was added
  [[nodiscard]] reconstruction_error result() const;

 private:
  template <class>
  friend reconstruction_error measure_reconstruction(const Eigen::Ref<const matrix_d>&,
                                                     const Eigen::Ref<const matrix_d>&);

  // `where` names the public entry point in messages.
  void add_impl(const Eigen::Ref<const matrix_d>& original, const Eigen::Ref<const matrix_d>& reconstruction,
                const char* where) {
    if (original.rows() != reconstruction.rows() || original.cols() != reconstruction.cols())
      detail::raise<invalid_input>(where, ": original is ", original.rows(), "x", original.cols(),
                                   " but reconstruction is ", reconstruction.rows(), "x", reconstruction.cols(),
                                   "; shapes must match");
    if (original.rows() == 0 || original.cols() == 0)
      detail::raise<invalid_input>(where, ": the chunk is ", original.rows(), "x", original.cols(),
                                   ", expected at least one row and one column");
    if (dims_ != 0 && original.cols() != dims_)
      detail::raise<invalid_input>(where, ": the chunk has D = ", original.cols(),
                                   " but earlier chunks have D = ", dims_);
    for (index t = 0; t < original.rows(); ++t)
      for (index d = 0; d < original.cols(); ++d) {
        if (!std::isfinite(original(t, d)))
          detail::raise<invalid_input>(where, ": original has ", original(t, d), " at (t=", t, ", d=", d, ")");
        if (!std::isfinite(reconstruction(t, d)))
          detail::raise<invalid_input>(where, ": reconstruction has ", reconstruction(t, d), " at (t=", t, ", d=", d,
                                       ")");
      }
    if (dims_ == 0) {
      dims_ = original.cols();
      const auto n = static_cast<std::size_t>(dims_);
      mean_.assign(n, 0.0);
      m2_.assign(n, 0.0);
      max_.assign(n, 0.0);
    }
    for (index t = 0; t < original.rows(); ++t) {
      ++rows_;
      const auto count = static_cast<double>(rows_);
      for (index d = 0; d < dims_; ++d) {
        const auto k = static_cast<std::size_t>(d);
        const double e = reconstruction(t, d) - original(t, d);
        const double a = std::abs(e);
        sum_sq_ += e * e;
        const double delta = a - mean_[k];
        mean_[k] += delta / count;
        m2_[k] += delta * (a - mean_[k]);
        max_[k] = std::max(max_[k], a);
      }
    }
  }

  index dims_ = 0;
  index rows_ = 0;
  double sum_sq_ = 0.0;
  std::vector<double> mean_;  // running mean of |e| per dimension
  std::vector<double> m2_;    // running sum of squared deviations of |e| per dimension
  std::vector<double> max_;
};

inline reconstruction_error reconstruction_accumulator::result() const {
  if (rows_ == 0) detail::raise<invalid_input>("acttok::reconstruction_accumulator::result: no chunks were added");
  reconstruction_error r;
  r.rows = rows_;
  r.dims = dims_;
  r.dim_mean_abs = mean_;
  r.dim_max_abs = max_;
  r.dim_std_abs.resize(mean_.size());
  double sum_mean = 0.0;
  for (std::size_t k = 0; k < mean_.size(); ++k) {
    r.dim_std_abs[k] = std::sqrt(std::max(0.0, m2_[k] / static_cast<double>(rows_)));
    sum_mean += mean_[k];
    r.max_abs = std::max(r.max_abs, max_[k]);
  }
  // Every dimension has the same count, so the pooled mean is the mean of the per-dimension means.
  r.mae = sum_mean / static_cast<double>(dims_);
  r.rmse = std::sqrt(sum_sq_ / (static_cast<double>(rows_) * static_cast<double>(dims_)));
  return r;
}

/// Reconstruction error of one chunk (or one stacked set of chunks).
/// @param original        N×D actions
/// @param reconstruction  N×D decoded actions
/// @returns  MAE, RMSE and max |error| over all entries; mean, population std and max |error| per dimension
/// @throws invalid_input  if the shapes differ (naming both shapes), the input is empty, or an entry is NaN/Inf
/// @see the continuous action heads paper, §3.3 (per-dimension mean, std and max absolute error)
template <class>
[[nodiscard]] inline reconstruction_error measure_reconstruction(const Eigen::Ref<const matrix_d>& original,
                                                                 const Eigen::Ref<const matrix_d>& reconstruction) {
  reconstruction_accumulator acc;
  acc.add_impl(original, reconstruction, "acttok::measure_reconstruction");
  return acc.result();
}

}  // namespace acttok
