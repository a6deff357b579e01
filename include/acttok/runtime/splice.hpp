// SPDX-License-Identifier: Apache-2.0
// acttok: splice policies — how chunk_executor joins a new chunk to the plan it is executing.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/runtime/prefix_projection.hpp"
#include "acttok/transform/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok {

/// What a splice policy sees when a chunk arrives. The chunk's row 0 is for tick `observed`; the ticks
/// observed .. now−1 were executed while it was computed (`frozen`, d = now − observed rows, 0 <= d < chunk rows);
/// `old_plan` holds the actions still planned from tick `now` (possibly none).
struct splice_input {
  const matrix_d& chunk;     ///< n×D, the new chunk, in action units
  const matrix_d& frozen;    ///< d×D, the executed actions of ticks observed .. now−1
  const matrix_d& old_plan;  ///< m×D, the plan from tick now before the splice
  std::int64_t now = 0;      ///< the tick whose action the executor hands out next
};

/// A SplicePolicy turns a splice_input into the new plan from tick `now` (any number of rows; 0 means none). It may
/// keep state across splices (temporal ensembling does), so splice is non-const.
template <class P>
concept SplicePolicy = std::copy_constructible<P> && requires(P p, const splice_input& in) {
  { p.splice(in) } -> std::same_as<matrix_d>;
  { P::name } -> std::convertible_to<std::string_view>;  // for reports
};

namespace detail {
/// Linear crossfade over the first w rows: row k is (1 − α) old + α new with α = (k + 1)/(w + 1).
template <class Tag = void>
inline void crossfade(lazy_t<Tag, matrix_d>& plan, const lazy_t<Tag, matrix_d>& old_plan, index w) {
  const index rows = std::min({w, plan.rows(), old_plan.rows()});
  for (index k = 0; k < rows; ++k) {
    const double a = static_cast<double>(k + 1) / static_cast<double>(w + 1);
    plan.row(k) = (1.0 - a) * old_plan.row(k) + a * plan.row(k);
  }
}
}  // namespace detail

namespace policy {
/// The naive splice: the new chunk's rows d .. n−1 replace the plan; the jump at the splice is whatever the two
/// chunks disagree by.
template <class Tag = void>
struct replace_splice {
  static constexpr std::string_view name = "naive";
  [[nodiscard]] matrix_d splice(const lazy_t<Tag, splice_input>& in) const {
    return in.chunk.bottomRows(in.chunk.rows() - in.frozen.rows());
  }
};

/// The naive splice, then a linear crossfade from the old plan over `window` ticks.
template <class Tag = void>
struct blend_splice {
  static constexpr std::string_view name = "blend";
  index window = 3;
  [[nodiscard]] matrix_d splice(const lazy_t<Tag, splice_input>& in) const {
    lazy_t<Tag, matrix_d> plan = in.chunk.bottomRows(in.chunk.rows() - in.frozen.rows());
    detail::crossfade(plan, in.old_plan, window);
    return plan;
  }
};
}  // namespace policy
using replace_splice = policy::replace_splice<>;
using blend_splice = policy::blend_splice<>;

namespace policy {
/// Real-time chunking for codes: the new chunk is projected onto "its first d actions are the executed ones"
/// (prefix_projection, least weighted change in the transform's coefficients), so it continues from the frozen
/// prefix; then rows d .. n−1 become the plan, optionally crossfaded from the old plan over `blend_window` ticks.
/// Projections are built per (chunk length, d) and kept, so Stable-FAST's variable lengths cost one build each.
template <class Tag = void>
class projection_splice {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;  // the bodies' Eigen work is compiled where a splice is used

 public:
  static constexpr std::string_view name = "projection";

  /// @param synthesis     n ↦ the n×r synthesis matrix of the chunks' transform (see projection_splice::of)
  /// @param smoothness    frequency-weight exponent s (frequency_weights); 0: the Euclidean coefficient norm
  /// @param blend_window  ticks of crossfade from the old plan after the projection (0: none)
  projection_splice(std::function<matrix_d(index)> synthesis, double smoothness = 0.0, index blend_window = 0)
      : synthesis_(std::move(synthesis)), smoothness_(smoothness), blend_window_(blend_window) {
    (void)frequency_weights(1, smoothness);  // validates s
    if (blend_window < 0)
      detail::raise<invalid_input>("projection_splice: blend_window is ", blend_window, ", expected >= 0");
  }

  /// For chunks decoded through `transform` (a copy is kept).
  template <Transform T>
  [[nodiscard]] static projection_splice of(T transform, double smoothness = 0.0, index blend_window = 0) {
    return projection_splice(
        [t = std::move(transform)](index n) { return synthesis_matrix(t, t.rows_for(n), n); }, smoothness,
        blend_window);
  }

  [[nodiscard]] matrix_d splice(const lazy_t<Tag, splice_input>& in) {
    const index n = in.chunk.rows(), d = in.frozen.rows();
    matrix_d plan = in.chunk.bottomRows(n - d);
    if (d > 0) {
      const matrix_d projected = projection(n, d).project_chunk(in.chunk, in.frozen).bottomRows(n - d);
      // A prefix long against the basis makes the continuation an extrapolation that can amplify the residual;
      // executed again as the next prefix, it would grow without bound. Past gain_limit × the prefix residual the
      // naive splice is used instead, and counted.
      const double residual = (in.frozen - in.chunk.topRows(d)).cwiseAbs().maxCoeff();
      const double change = (projected - plan).cwiseAbs().maxCoeff();
      if (std::isfinite(change) && change <= gain_limit * residual + 1e-12) plan = projected;
      else ++fallbacks_;
    }
    detail::crossfade(plan, in.old_plan, blend_window_);
    return plan;
  }

  /// Largest change the projection may make after the prefix, as a multiple of the largest prefix residual. 1 makes
  /// it non-expansive: a correction never exceeds the disagreement it removes, so it cannot compound over splices.
  double gain_limit = 1.0;
  /// Splices that fell back to the naive one because the projection exceeded gain_limit.
  [[nodiscard]] std::int64_t fallbacks() const noexcept { return fallbacks_; }

  /// The projection used for chunks of n rows with d frozen (built on first use).
  [[nodiscard]] const acttok::prefix_projection& projection(index n, index d) {
    const auto key = std::pair{n, d};
    auto it = cache_.find(key);
    if (it == cache_.end()) {
      matrix_d s = synthesis_(n);
      auto w = frequency_weights(s.cols(), smoothness_);
      it = cache_.emplace(key, acttok::prefix_projection(std::move(s), d, w)).first;
    }
    return it->second;
  }

 private:
  std::function<matrix_d(index)> synthesis_;
  double smoothness_ = 0.0;
  index blend_window_ = 0;
  std::int64_t fallbacks_ = 0;
  std::map<std::pair<index, index>, acttok::prefix_projection> cache_;
};
}  // namespace policy
using projection_splice = policy::projection_splice<>;

namespace policy {
/// ACT's temporal ensembling (Zhao et al. 2023): every tick's action is the weighted mean of all predictions made
/// for it, weight exp(−m·i) for the i-th prediction (i = 0 the oldest), so older predictions count more. The frozen
/// prefix is not used (those ticks are past). m = 0 is the plain mean.
template <class Tag = void>
class temporal_ensemble_splice {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;

 public:
  static constexpr std::string_view name = "ensemble";
  explicit temporal_ensemble_splice(double m = 0.1) : m_(m) {
    if (!(m >= 0.0) || !std::isfinite(m))
      detail::raise<invalid_input>("temporal_ensemble_splice: m is ", m, ", expected a finite value >= 0");
  }

  [[nodiscard]] matrix_d splice(const lazy_t<Tag, splice_input>& in) {
    // Drop the ticks already executed; entries_[k] is for tick base_ + k.
    while (!entries_.empty() && base_ < in.now) {
      entries_.pop_front();
      ++base_;
    }
    if (entries_.empty()) base_ = in.now;
    const index d = in.frozen.rows(), fresh = in.chunk.rows() - d, dims = in.chunk.cols();
    while (static_cast<index>(entries_.size()) < fresh) entries_.push_back({Eigen::RowVectorXd::Zero(dims), 0.0, 0});
    for (index k = 0; k < fresh; ++k) {
      entry& e = entries_[static_cast<std::size_t>(k)];
      const double w = std::exp(-m_ * static_cast<double>(e.count));
      e.sum += w * in.chunk.row(d + k);
      e.weight += w;
      ++e.count;
    }
    matrix_d plan(static_cast<index>(entries_.size()), dims);
    for (std::size_t k = 0; k < entries_.size(); ++k) plan.row(static_cast<index>(k)) = entries_[k].sum / entries_[k].weight;
    return plan;
  }

 private:
  struct entry {
    Eigen::RowVectorXd sum;
    double weight = 0.0;
    std::int64_t count = 0;
  };
  double m_ = 0.1;
  std::deque<entry> entries_;
  std::int64_t base_ = 0;
};
}  // namespace policy
using temporal_ensemble_splice = policy::temporal_ensemble_splice<>;

}  // namespace acttok
