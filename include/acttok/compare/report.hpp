// SPDX-License-Identifier: Apache-2.0
// acttok: what a comparison of paradigms measured — per paradigm, and on the original episodes.
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/metrics/reconstruction.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace acttok {

/// How a comparison is run (the `acttok compare` flags; the Python package's keyword arguments).
struct comparison_settings {
  std::vector<std::string> paradigms;  ///< registered names; empty: every registered paradigm
  index horizon = 10;                  ///< H of every paradigm (Stable-FAST: its initial length)
  std::optional<index> stride;         ///< training windows start every `stride` steps; unset: automatic (see below)
  double holdout = 0.2;                ///< fraction of episodes held out for measuring; 0: measure on the training ones
  std::int64_t vocab_size = 1024;      ///< of the paradigms that have a vocabulary option
  double scale = 10.0;                 ///< γ of the paradigms that have one
  bool saturate = true;                ///< clamp held-out symbols beyond the fitted range instead of refusing them
  unsigned threads = 0;                ///< threads for fitting (0: all)
  unsigned timing_threads = 1;         ///< threads for the timed encode / decode passes
  double min_time = 0.1;               ///< each timed pass repeats until it took this many seconds
  std::size_t plot_episodes = 3;       ///< evaluation episodes whose stitched reconstructions are kept for plots
  /// Chunks whose code is longer than this many tokens are counted as over the budget (a model's action-token
  /// budget); unset: not counted.
  std::optional<std::int64_t> token_budget;
  /// Control rate of the data in Hz, for tokens per second of motion; unset: reports give tokens per step.
  std::optional<double> rate_hz;
};

/// One option of a sweep: its registry name (as in the paradigms' option sets) and the values tried.
struct sweep_axis {
  std::string option;
  std::vector<json> values;
};

/// What a comparison measured for one paradigm. Per-chunk vectors are over the evaluation chunks in order.
struct paradigm_report {
  std::string name;
  json setting = json::object();        ///< the swept options of this point of a sweep (empty: not swept)
  bool discrete = true;
  std::int64_t vocab_size = 0;
  double fit_seconds = 0;
  std::size_t train_chunks = 0;         ///< training windows the chunker cut (sum over training episodes)
  std::vector<double> tokens;           ///< code length per evaluation chunk (token ids, or reals); NaN if refused
  std::vector<double> chunk_lengths;    ///< H per evaluation chunk
  std::vector<double> real_steps;       ///< steps of data per evaluation chunk (an episode's last one may be padded)
  std::vector<double> complexity;       ///< non-zero DCT coefficients (γ = 10) of each normalized chunk
  reconstruction_error error;           ///< normalized space, real rows only (padding excluded)
  double a_vi = 0, a_ai = 0;            ///< mean over evaluation episodes of the stitched reconstruction
  double encode_chunks_per_s = 0, decode_chunks_per_s = 0;
  std::size_t encode_failures = 0, decode_failures = 0;
  std::size_t beyond_alphabet = 0;      ///< evaluation chunks with symbols beyond the fitted range
  std::string first_failure;            ///< the first failure's message, if any
  std::vector<matrix_d> plotted;        ///< stitched normalized reconstructions of the plotted episodes
};

/// What a comparison measured on the originals (the reference rows for the table and the plots).
struct dataset_report {
  std::string name, source;
  std::size_t episodes = 0, steps = 0, dims = 0;
  std::vector<std::string> columns;
  std::vector<std::size_t> train_episodes, eval_episodes;
  bool held_out = true;                 ///< false: evaluated on the training episodes
  double a_vi = 0, a_ai = 0;            ///< mean over evaluation episodes (normalized space)
  std::size_t smoothness_episodes = 0;  ///< evaluation episodes long enough for A-AI (N >= 4)
  std::vector<std::size_t> plotted_episodes;  ///< indices into eval_episodes
  std::vector<matrix_d> plotted;        ///< normalized originals of the plotted episodes
  index horizon = 0, stride = 0;
};

/// A whole comparison: the settings it ran with (stride resolved), the dataset and one report per paradigm, or per
/// point of a sweep (then `sweep` lists the swept options).
struct comparison {
  comparison_settings settings;
  dataset_report dataset;
  std::vector<paradigm_report> paradigms;
  std::vector<sweep_axis> sweep;
  double seconds = 0;
};

/// A report's name for tables and legends: the paradigm, followed by its swept options ("fast vocab_size=256").
template <class = void>
[[nodiscard]] std::string display_name(const std::string& paradigm, const json& setting) {
  std::string s = paradigm;
  for (auto it = setting.begin(); it != setting.end(); ++it)
    s += " " + it.key() + "=" + (it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
  return s;
}
template <class = void>
[[nodiscard]] std::string display_name(const paradigm_report& r) { return display_name(r.name, r.setting); }

}  // namespace acttok
