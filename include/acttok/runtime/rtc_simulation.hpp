// SPDX-License-Identifier: Apache-2.0
// acttok: replaying recorded episodes through chunk_executor with late chunks, and the smoothness at the splices.
#pragma once

#include "acttok/chunk/fixed.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/metrics/smoothness.hpp"
#include "acttok/runtime/chunk_executor.hpp"
#include "acttok/tokenizer.hpp"

#include <algorithm>
#include <cstdint>
#include <deque>
#include <random>
#include <vector>

namespace acttok {

/// When chunks are requested and how late they arrive: the first chunk is computed synchronously at tick 0;
/// afterwards an inference starts every `period` ticks (several may be in flight) and its chunk arrives `delay`
/// ticks after its observation. period = H − d − margin keeps `margin` old actions planned at each arrival and
/// never runs dry while d < H (chunk_executor holds, and counts, when it would).
struct rtc_schedule {
  index delay = 1;   ///< d, ticks from observation to arrival
  index period = 1;  ///< ticks between inference starts, >= 1

  /// The schedule above for chunks of `horizon` rows. @throws invalid_input on a negative delay or margin
  [[nodiscard]] static rtc_schedule for_horizon(index horizon, index delay, index margin = 0) {
    if (delay < 0 || margin < 0)
      detail::raise<invalid_input>("rtc_schedule::for_horizon: delay ", delay, " and margin ", margin,
                                   " must be >= 0");
    return {delay, std::max<index>(1, horizon - delay - margin)};
  }
};

/// One replayed run: the executed actions, the ticks at which a late chunk took effect, the executor's counters.
struct rtc_trace {
  matrix_d executed;                      ///< ticks × D
  std::vector<std::int64_t> splice_ticks; ///< first tick planned by each accepted chunk after the first
  executor_stats stats;
};

/// Runs `ticks` control ticks: `predict(t)` is the chunk computed from the observation of tick t.
/// @throws invalid_input if ticks < 1, period < 1, or as chunk_executor
template <SplicePolicy P, class Predict>
[[nodiscard]] rtc_trace run_rtc(index ticks, index dims, P policy, const rtc_schedule& s, Predict&& predict) {
  if (ticks < 1) detail::raise<invalid_input>("run_rtc: ticks is ", ticks, ", expected at least 1");
  if (s.period < 1) detail::raise<invalid_input>("run_rtc: period is ", s.period, ", expected at least 1");
  chunk_executor<P> ex(dims, std::move(policy), s.delay);
  rtc_trace out;
  out.executed.resize(ticks, dims);
  std::deque<std::int64_t> in_flight;  // observation ticks, oldest first
  ex.submit(predict(std::int64_t{0}), 0);
  for (std::int64_t t = 0; t < ticks; ++t) {
    if (t > 0 && t % s.period == 0) in_flight.push_back(t);
    while (!in_flight.empty() && in_flight.front() + s.delay <= t) {
      const std::int64_t obs = in_flight.front();
      in_flight.pop_front();
      if (ex.submit(predict(obs), obs)) out.splice_ticks.push_back(t);
    }
    out.executed.row(t) = ex.next();
  }
  out.stats = ex.stats();
  return out;
}

/// A-VI and A-AI around the splices (rows [s − half, s + half) of the executed actions for each splice tick s that
/// has them, averaged over splices) and over the whole run.
struct splice_smoothness {
  double a_vi = 0.0, a_ai = 0.0;          ///< at the splices
  double run_a_vi = 0.0, run_a_ai = 0.0;  ///< over every executed tick
  std::int64_t splices = 0;               ///< splices measured
};

/// @throws invalid_input if half < 2 (A-AI needs 4 rows) or the run is shorter than 4 ticks
template <class = void>
[[nodiscard]] inline splice_smoothness measure_splices(const rtc_trace& trace, index half = 3) {
  if (half < 2) detail::raise<invalid_input>("measure_splices: half window ", half, ", expected at least 2");
  splice_smoothness m;
  const index n = trace.executed.rows();
  m.run_a_vi = a_vi(trace.executed);
  m.run_a_ai = a_ai(trace.executed);
  for (const std::int64_t s : trace.splice_ticks) {
    if (s < half || s + half > n) continue;
    const auto rows = trace.executed.middleRows(static_cast<index>(s - half), 2 * half);
    m.a_vi += a_vi(rows);
    m.a_ai += a_ai(rows);
    ++m.splices;
  }
  if (m.splices > 0) {
    m.a_vi /= static_cast<double>(m.splices);
    m.a_ai /= static_cast<double>(m.splices);
  }
  return m;
}

/// A stand-in for a trained policy on a recorded episode: the chunk predicted from the observation of tick t is
/// the recorded future window (padded by repeating the last action, as training chunks are) with a policy error
/// added in normalized units — per inference and dimension an offset and a linear drift drawn from N(0, σ²), the
/// inconsistency between successive inferences that makes splices jump — sent through the tokenizer's encode and
/// decode, so the chunk carries the code's own error too.
template <class Tok>
class roundtrip_predictor {
 public:
  /// @param lengths  chunk length per start tick (Stable-FAST's windows), or empty for the chunker's max_length()
  roundtrip_predictor(const Tok& tok, const matrix_d& episode, double sigma, std::uint64_t seed,
                      std::vector<index> lengths = {})
      : tok_(&tok), episode_(&episode), sigma_(sigma), seed_(seed), lengths_(std::move(lengths)) {}

  [[nodiscard]] matrix_d operator()(std::int64_t t) const {
    const index n = lengths_.empty() ? tok_->chunker().max_length()
                                     : lengths_[static_cast<std::size_t>(std::min<std::int64_t>(
                                           t, static_cast<std::int64_t>(lengths_.size()) - 1))];
    const index start = std::min<index>(static_cast<index>(t), episode_->rows() - 1);
    matrix_d y = tok_->normalizer().normalize(extract_window<double>(*episode_, window{start, n}));
    std::mt19937_64 rng(seed_ ^ (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(t + 1)));
    std::normal_distribution<double> g(0.0, 1.0);
    for (index c = 0; c < y.cols(); ++c) {
      const double offset = sigma_ * g(rng), drift = sigma_ * g(rng);
      for (index k = 0; k < n; ++k) y(k, c) += offset + drift * static_cast<double>(k) / static_cast<double>(n);
    }
    const auto code = tok_->encode(tok_->normalizer().denormalize(y));
    decode_options opt;
    opt.horizon = n;
    opt.render_length = n;
    return tok_->decode(code, opt);
  }

 private:
  const Tok* tok_;
  const matrix_d* episode_;
  double sigma_;
  std::uint64_t seed_;
  std::vector<index> lengths_;
};

/// Splice smoothness of a splice policy over a dataset: every episode (at most `max_episodes`) replayed with
/// roundtrip_predictor (policy error σ, seeds per episode) and rtc_schedule::for_horizon(H, delay, margin), where
/// H is the chunker's max_length(), or for a variable-length chunker (Stable-FAST) the episode's shortest window.
/// Splice A-VI/A-AI are averaged over all measured splices, run A-VI/A-AI over episodes.
/// @throws invalid_input as run_rtc and the tokenizer's encode
template <class Tok, SplicePolicy P>
[[nodiscard]] splice_smoothness replay_dataset(const Tok& tok, const dataset<double>& episodes, const P& policy,
                                               index delay, double sigma, index margin = 2,
                                               std::size_t max_episodes = SIZE_MAX, std::uint64_t seed = 17) {
  splice_smoothness total;
  std::int64_t runs = 0;
  for (std::size_t e = 0; e < episodes.size() && e < max_episodes; ++e) {
    const matrix_d& ep = episodes[e];
    if (ep.rows() < 4) continue;
    std::vector<index> lengths;
    index horizon = tok.chunker().max_length();
    if constexpr (requires { tok.chunker().target(); }) {
      lengths.assign(static_cast<std::size_t>(ep.rows()), horizon);
      for (const window w : tok.windows(ep)) lengths[static_cast<std::size_t>(w.start)] = w.length;
      horizon = *std::min_element(lengths.begin(), lengths.end());
    }
    const roundtrip_predictor<Tok> predict(tok, ep, sigma, seed + e, lengths);
    const auto trace = run_rtc(ep.rows(), ep.cols(), policy, rtc_schedule::for_horizon(horizon, delay, margin), predict);
    const auto m = measure_splices(trace);
    total.a_vi += m.a_vi * static_cast<double>(m.splices);
    total.a_ai += m.a_ai * static_cast<double>(m.splices);
    total.splices += m.splices;
    total.run_a_vi += m.run_a_vi;
    total.run_a_ai += m.run_a_ai;
    ++runs;
  }
  if (total.splices > 0) {
    total.a_vi /= static_cast<double>(total.splices);
    total.a_ai /= static_cast<double>(total.splices);
  }
  if (runs > 0) {
    total.run_a_vi /= static_cast<double>(runs);
    total.run_a_ai /= static_cast<double>(runs);
  }
  return total;
}

}  // namespace acttok
