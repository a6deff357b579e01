// SPDX-License-Identifier: Apache-2.0
// acttok: a comparison as JSON (what `acttok compare --json` writes and the Python package returns).
#pragma once

#include "acttok/compare/pareto.hpp"
#include "acttok/compare/report.hpp"
#include "acttok/core/serialize.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace acttok {

namespace detail {

/// A number for a JSON report: NaN (nothing measured) becomes null rather than an invalid token.
template <class = void>
[[nodiscard]] json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

template <class = void>
[[nodiscard]] double mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

/// Population standard deviation (numpy's default).
template <class = void>
[[nodiscard]] double std_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean_of(v);
  double s = 0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

/// The code lengths of the chunks that were encoded (refused ones are NaN).
template <class = void>
[[nodiscard]] std::vector<double> encoded_lengths(const paradigm_report& r) {
  std::vector<double> ok;
  for (const double t : r.tokens)
    if (std::isfinite(t)) ok.push_back(t);
  return ok;
}

/// The q-th percentile (q in [0, 100]) with linear interpolation between order statistics (numpy's default);
/// NaN for no values.
template <class = void>
[[nodiscard]] double percentile_of(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q / 100.0 * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

/// Tokens (or reals) per step of data over the encoded evaluation chunks: the code spent per step of motion (an
/// episode's padded tail is not motion). NaN when nothing was encoded.
template <class = void>
[[nodiscard]] double tokens_per_step(const paradigm_report& r) {
  double tokens = 0, steps = 0;
  for (std::size_t i = 0; i < r.tokens.size(); ++i)
    if (std::isfinite(r.tokens[i])) {
      tokens += r.tokens[i];
      steps += i < r.real_steps.size() ? r.real_steps[i] : r.chunk_lengths[i];
    }
  return steps > 0 ? tokens / steps : std::numeric_limits<double>::quiet_NaN();
}

/// How many encoded chunks have a code longer than `budget`.
template <class = void>
[[nodiscard]] std::size_t over_budget(const paradigm_report& r, std::int64_t budget) {
  std::size_t n = 0;
  for (const double t : r.tokens) n += std::isfinite(t) && t > static_cast<double>(budget) ? 1U : 0U;
  return n;
}

}  // namespace detail

/// The trade-off's cost in code: tokens per second of motion when the comparison knows the control rate, else
/// tokens per step.
template <class = void>
[[nodiscard]] double tradeoff_tokens(const comparison& c, const paradigm_report& r) {
  return detail::tokens_per_step(r) * c.settings.rate_hz.value_or(1.0);
}

/// Which reports lie on the Pareto front of tokens (tradeoff_tokens) against reconstruction MAE, both minimized.
template <class = void>
[[nodiscard]] std::vector<bool> tradeoff_front(const comparison& c) {
  std::vector<double> x, y;
  for (const auto& r : c.paradigms) {
    x.push_back(tradeoff_tokens(c, r));
    y.push_back(r.error.mae);
  }
  return pareto_front(x, y);
}

/// The comparison's dataset, settings, originals and one object per paradigm (means, spreads, errors, throughput).
template <class Tag = void>
[[nodiscard]] json to_json(const comparison& c) {
  using json_value = lazy_t<Tag, json>;  // the literal objects below are compiled where this is used
  using detail::finite_or_null;
  const dataset_report& d = c.dataset;
  const comparison_settings& s = c.settings;
  json_value j;
  j["dataset"] = {{"name", d.name},   {"source", d.source}, {"episodes", d.episodes},
                  {"steps", d.steps}, {"dims", d.dims},     {"columns", d.columns}};
  j["settings"] = {{"horizon", d.horizon},
                   {"train_stride", d.stride},
                   {"split", d.held_out ? "held-out episodes" : "train = eval"},
                   {"train_episodes", d.train_episodes.size()},
                   {"eval_episodes", d.eval_episodes.size()},
                   {"eval_episode_indices", d.eval_episodes},
                   {"error_space", "quantile-normalized (q01/q99 -> [-1, 1], fitted on the training episodes)"},
                   {"vocab_size", s.vocab_size},
                   {"beyond_alphabet", s.saturate ? "saturated" : "refused (encode failure)"},
                   {"scale", s.scale},
                   {"fit_threads", s.threads},
                   {"timing_threads", s.timing_threads},
                   {"token_budget", s.token_budget ? json_value(*s.token_budget) : json_value(nullptr)},
                   {"rate_hz", s.rate_hz ? json_value(*s.rate_hz) : json_value(nullptr)},
                   {"tradeoff", {{"tokens", s.rate_hz ? "tokens per second of motion" : "tokens per step"},
                                 {"error", "recon_mae"},
                                 {"pareto", "minimal in both: no other point has fewer tokens and no larger error, "
                                            "or less error and no more tokens"}}}};
  if (!c.sweep.empty()) {
    json_value axes = json_value::array();
    for (const auto& a : c.sweep) axes.push_back({{"option", a.option}, {"values", a.values}});
    j["sweep"] = std::move(axes);
  }
  j["originals"] = {{"a_vi", finite_or_null(d.a_vi)}, {"a_ai", finite_or_null(d.a_ai)},
                    {"episodes", d.smoothness_episodes}};
  json_value list = json_value::array();
  const std::vector<bool> front = tradeoff_front(c);
  for (std::size_t k = 0; k < c.paradigms.size(); ++k) {
    const paradigm_report& r = c.paradigms[k];
    const std::vector<double> ok = detail::encoded_lengths(r);
    double values = 0;
    for (std::size_t i = 0; i < r.tokens.size(); ++i)
      if (std::isfinite(r.tokens[i])) values += r.chunk_lengths[i] * static_cast<double>(d.dims);
    double tokens_total = 0;
    for (const double t : ok) tokens_total += t;
    json_value p = {
        {"name", r.name},
        {"code", r.discrete ? "tokens" : "reals"},
        {"vocab_size", r.vocab_size},
        {"tokens_per_chunk_mean", finite_or_null(detail::mean_of(ok))},
        {"tokens_per_chunk_std", finite_or_null(detail::std_of(ok))},
        {"tokens_per_chunk_min",
         ok.empty() ? json_value(nullptr) : json_value(*std::min_element(ok.begin(), ok.end()))},
        {"tokens_per_chunk_max",
         ok.empty() ? json_value(nullptr) : json_value(*std::max_element(ok.begin(), ok.end()))},
        {"tokens_per_chunk_p50", finite_or_null(detail::percentile_of(ok, 50))},
        {"tokens_per_chunk_p90", finite_or_null(detail::percentile_of(ok, 90))},
        {"tokens_per_chunk_p99", finite_or_null(detail::percentile_of(ok, 99))},
        {"tokens_per_step", finite_or_null(detail::tokens_per_step(r))},
        {"tokens_per_second", s.rate_hz ? finite_or_null(tradeoff_tokens(c, r)) : json_value(nullptr)},
        {"pareto", front[k]},
        {"chunk_length_mean", finite_or_null(detail::mean_of(r.chunk_lengths))},
        {"chunk_length_std", finite_or_null(detail::std_of(r.chunk_lengths))},
        {"compression_ratio", tokens_total > 0 ? finite_or_null(values / tokens_total) : json_value(nullptr)},
        {"recon_mae", finite_or_null(r.error.mae)},
        {"recon_rmse", finite_or_null(r.error.rmse)},
        {"recon_max", finite_or_null(r.error.max_abs)},
        {"recon_dim_mae", r.error.dim_mean_abs},
        {"recon_dim_max", r.error.dim_max_abs},
        {"a_vi", finite_or_null(r.a_vi)},
        {"a_ai", finite_or_null(r.a_ai)},
        {"a_vi_instability", finite_or_null(r.a_vi - d.a_vi)},
        {"a_ai_instability", finite_or_null(r.a_ai - d.a_ai)},
        {"encode_chunks_per_s", finite_or_null(r.encode_chunks_per_s)},
        {"decode_chunks_per_s", finite_or_null(r.decode_chunks_per_s)},
        {"fit_seconds", finite_or_null(r.fit_seconds)},
        {"train_chunks", r.train_chunks},
        {"eval_chunks", r.tokens.size()},
        {"encode_failures", r.encode_failures},
        {"chunks_beyond_alphabet", r.beyond_alphabet},
        {"decode_failures", r.decode_failures},
    };
    if (!r.setting.empty()) {
      p["setting"] = r.setting;
      p["label"] = display_name(r);
    }
    if (s.token_budget) {
      const std::size_t over = detail::over_budget(r, *s.token_budget);
      p["chunks_over_token_budget"] = over;
      p["share_over_token_budget"] =
          ok.empty() ? json_value(nullptr) : json_value(static_cast<double>(over) / static_cast<double>(ok.size()));
    }
    if (!r.first_failure.empty()) p["first_failure"] = r.first_failure;
    list.push_back(std::move(p));
  }
  j["paradigms"] = std::move(list);
  return j;
}

}  // namespace acttok
