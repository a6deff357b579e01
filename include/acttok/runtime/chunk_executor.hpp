// SPDX-License-Identifier: Apache-2.0
// acttok: chunk_executor — one action per control tick from chunks that arrive late (asynchronous inference).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/runtime/splice.hpp"

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

namespace acttok {

/// Counters a runtime logs.
struct executor_stats {
  std::int64_t ticks = 0;         ///< actions handed out
  std::int64_t held = 0;          ///< ticks with no planned action: the last action was repeated
  std::int64_t accepted = 0;      ///< chunks spliced into the plan
  std::int64_t stale = 0;         ///< chunks dropped: every row already past (d >= rows), or older than the last one
  friend bool operator==(const executor_stats&, const executor_stats&) = default;
};

/// Executes action chunks computed asynchronously. Time is counted in control ticks; next() hands out the action of
/// tick now() and advances. A chunk computed from the observation of tick t (its row 0 is meant for tick t) that
/// arrives at tick now() has a delay d = now() − t: its first d rows are for ticks already executed, so the executed
/// actions of ticks t .. now()−1 are the frozen prefix, and the splice policy (replace_splice, blend_splice,
/// projection_splice, temporal_ensemble_splice) decides the plan from tick now(). Chunks may have any number of
/// rows (Stable-FAST's variable lengths): a chunk is stale only when d >= its rows.
/// Running dry: when the plan is exhausted (a chunk arrived too late, or d = H left no fresh rows), next() holds
/// the last action handed out and counts it in stats().held: never an undefined action, never a silent one.
/// Keeps the last `max_delay` executed actions for the frozen prefix.
template <SplicePolicy P = replace_splice>
class chunk_executor {
 public:
  /// @param dims       action dimension D
  /// @param max_delay  the largest delay a chunk may arrive with (ticks of history kept)
  /// @throws invalid_input if dims < 1 or max_delay < 0
  explicit chunk_executor(index dims, P policy = {}, index max_delay = 1024)
      : dims_(dims), max_delay_(max_delay), policy_(std::move(policy)), plan_(0, dims) {
    if (dims < 1) detail::raise<invalid_input>("chunk_executor: dims is ", dims, ", expected at least 1");
    if (max_delay < 0) detail::raise<invalid_input>("chunk_executor: max_delay is ", max_delay, ", expected >= 0");
  }

  /// The action held before any chunk arrives (e.g. the robot's current pose). Without it, next() before the first
  /// chunk throws. @throws invalid_input on a wrong size or non-finite values
  void set_hold_action(const Eigen::Ref<const Eigen::RowVectorXd>& action) {
    if (action.size() != dims_ || !action.allFinite())
      detail::raise<invalid_input>("chunk_executor::set_hold_action: action has ", action.size(),
                                   " values (or non-finite ones), expected ", dims_, " finite values");
    last_ = action;
  }

  /// Splices a chunk computed from the observation of tick `observed`.
  /// @returns whether it was used (false: stale, counted in stats().stale)
  /// @throws invalid_input if observed > now() (a chunk from the future), the delay exceeds max_delay, or the chunk
  ///         has no rows, the wrong D or non-finite values
  bool submit(const Eigen::Ref<const matrix_d>& chunk, std::int64_t observed) {
    constexpr const char* where = "chunk_executor::submit";
    if (observed > now_)
      detail::raise<invalid_input>(where, ": chunk observed at tick ", observed, " is after the current tick ", now_);
    if (observed < 0) detail::raise<invalid_input>(where, ": observed tick ", observed, " is negative");
    const std::int64_t delay = now_ - observed;
    if (delay > max_delay_)
      detail::raise<invalid_input>(where, ": delay ", delay, " ticks exceeds max_delay ", max_delay_);
    if (chunk.rows() < 1 || chunk.cols() != dims_)
      detail::raise<invalid_input>(where, ": chunk is ", chunk.rows(), "x", chunk.cols(), ", expected at least 1x",
                                   dims_);
    if (!chunk.allFinite()) detail::raise<invalid_input>(where, ": chunk has non-finite values");
    if ((last_observed_ && observed < *last_observed_) || delay >= chunk.rows()) {
      ++stats_.stale;
      return false;
    }
    const auto d = static_cast<index>(delay);
    matrix_d frozen(d, dims_);
    for (index k = 0; k < d; ++k) frozen.row(k) = history_[history_.size() - static_cast<std::size_t>(d - k)];
    const matrix_d new_chunk = chunk;
    const matrix_d old_plan = plan_.bottomRows(remaining());
    const splice_input in{new_chunk, frozen, old_plan, now_};
    plan_ = policy_.splice(in);
    ACTTOK_ASSERT(plan_.cols() == dims_);
    cursor_ = 0;
    last_observed_ = observed;
    ++stats_.accepted;
    return true;
  }

  /// The action of tick now(), then now() advances. Holds the last action when nothing is planned.
  /// @throws invalid_input if nothing was ever planned nor set_hold_action called
  [[nodiscard]] Eigen::RowVectorXd next() {
    if (cursor_ < plan_.rows()) {
      last_ = plan_.row(cursor_++);
    } else {
      if (!last_) detail::raise<invalid_input>("chunk_executor::next: no chunk yet and no hold action set");
      ++stats_.held;
    }
    history_.push_back(*last_);
    if (static_cast<index>(history_.size()) > max_delay_) history_.pop_front();
    ++now_;
    ++stats_.ticks;
    return *last_;
  }

  /// The tick whose action next() hands out.
  [[nodiscard]] std::int64_t now() const noexcept { return now_; }
  /// Planned actions from now() on.
  [[nodiscard]] index remaining() const noexcept { return plan_.rows() - cursor_; }
  /// Whether a chunk requested now, arriving after `expected_delay` ticks, is needed to avoid running dry, keeping
  /// `margin` planned actions of overlap (what a blend or ensemble works on).
  [[nodiscard]] bool needs_chunk(index expected_delay, index margin = 0) const noexcept {
    return remaining() <= expected_delay + margin;
  }
  [[nodiscard]] const executor_stats& stats() const noexcept { return stats_; }
  [[nodiscard]] const P& policy() const noexcept { return policy_; }

 private:
  index dims_;
  index max_delay_;
  P policy_;
  matrix_d plan_;
  index cursor_ = 0;
  std::int64_t now_ = 0;
  std::optional<std::int64_t> last_observed_;
  std::optional<Eigen::RowVectorXd> last_;
  std::deque<Eigen::RowVectorXd> history_;
  executor_stats stats_;
};

}  // namespace acttok
