// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok compare` — every paradigm fitted on the same data, measured on the same held-out chunks.
#pragma once

#include <acttok/core/types.hpp>
#include <acttok/metrics/reconstruction.hpp>

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace acttok::tool {

/// What compare measured for one paradigm. Per-chunk vectors are over the evaluation chunks in order.
struct paradigm_report {
  std::string name;
  bool discrete = true;
  std::int64_t vocab_size = 0;
  double fit_seconds = 0;
  std::size_t train_chunks = 0;         ///< training windows the chunker cut (sum over training episodes)
  std::vector<double> tokens;           ///< code length per evaluation chunk (token ids, or reals)
  std::vector<double> chunk_lengths;    ///< H per evaluation chunk
  std::vector<double> complexity;       ///< non-zero DCT coefficients (γ = 10) of each normalized chunk
  reconstruction_error error;           ///< normalized space, real rows only (padding excluded)
  double a_vi = 0, a_ai = 0;            ///< mean over evaluation episodes of the stitched reconstruction
  double encode_chunks_per_s = 0, decode_chunks_per_s = 0;
  std::size_t encode_failures = 0, decode_failures = 0;
  std::size_t beyond_alphabet = 0;      ///< evaluation chunks with coefficients beyond FAST's fitted alphabet
  std::string first_failure;            ///< the first failure's message, if any
  std::vector<matrix_d> plotted;        ///< stitched normalized reconstructions of the plotted episodes
};

/// What compare measured on the originals (the reference rows for the table and the plots).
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

/// Registers `acttok compare` on `app`.
void add_compare_command(CLI::App& app);

/// Writes token_lengths.svg, complexity.svg and trajectories.svg into `dir` (created if missing); returns the
/// paths written. @throws acttok::error naming a file that cannot be written
std::vector<std::string> write_compare_plots(const std::string& dir, const dataset_report& data,
                                             const std::vector<paradigm_report>& results);

}  // namespace acttok::tool
