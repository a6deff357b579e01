// SPDX-License-Identifier: Apache-2.0
// acttok: a comparison as JSON (what `acttok compare --json` writes and the Python package returns).
#pragma once

#include "acttok/compare/report.hpp"
#include "acttok/core/serialize.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace acttok {

namespace detail {

/// A number for a JSON report: NaN (nothing measured) becomes null rather than an invalid token.
[[nodiscard]] inline json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

[[nodiscard]] inline double mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

/// Population standard deviation (numpy's default).
[[nodiscard]] inline double std_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean_of(v);
  double s = 0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));
}

/// The code lengths of the chunks that were encoded (refused ones are NaN).
[[nodiscard]] inline std::vector<double> encoded_lengths(const paradigm_report& r) {
  std::vector<double> ok;
  for (const double t : r.tokens)
    if (std::isfinite(t)) ok.push_back(t);
  return ok;
}

}  // namespace detail

/// The comparison's dataset, settings, originals and one object per paradigm (means, spreads, errors, throughput).
template <class = void>
[[nodiscard]] json to_json(const comparison& c) {
  using detail::finite_or_null;
  const dataset_report& d = c.dataset;
  const comparison_settings& s = c.settings;
  json j;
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
                   {"timing_threads", s.timing_threads}};
  j["originals"] = {{"a_vi", finite_or_null(d.a_vi)}, {"a_ai", finite_or_null(d.a_ai)},
                    {"episodes", d.smoothness_episodes}};
  json list = json::array();
  for (const auto& r : c.paradigms) {
    const std::vector<double> ok = detail::encoded_lengths(r);
    double values = 0;
    for (std::size_t i = 0; i < r.tokens.size(); ++i)
      if (std::isfinite(r.tokens[i])) values += r.chunk_lengths[i] * static_cast<double>(d.dims);
    double tokens_total = 0;
    for (const double t : ok) tokens_total += t;
    json p = {
        {"name", r.name},
        {"code", r.discrete ? "tokens" : "reals"},
        {"vocab_size", r.vocab_size},
        {"tokens_per_chunk_mean", finite_or_null(detail::mean_of(ok))},
        {"tokens_per_chunk_std", finite_or_null(detail::std_of(ok))},
        {"tokens_per_chunk_min", ok.empty() ? json(nullptr) : json(*std::min_element(ok.begin(), ok.end()))},
        {"tokens_per_chunk_max", ok.empty() ? json(nullptr) : json(*std::max_element(ok.begin(), ok.end()))},
        {"chunk_length_mean", finite_or_null(detail::mean_of(r.chunk_lengths))},
        {"chunk_length_std", finite_or_null(detail::std_of(r.chunk_lengths))},
        {"compression_ratio", tokens_total > 0 ? finite_or_null(values / tokens_total) : json(nullptr)},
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
    if (!r.first_failure.empty()) p["first_failure"] = r.first_failure;
    list.push_back(std::move(p));
  }
  j["paradigms"] = std::move(list);
  return j;
}

}  // namespace acttok
