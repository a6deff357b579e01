// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok stable-fast-study` — FAST vs Stable-FAST token-length statistics (Stable-FAST §4, App. D).
#include "cmd_stable_fast_study.hpp"

#include "usage.hpp"

#include <acttok/chunk/complexity_targeted.hpp>
#include <acttok/io/reader.hpp>
#include <acttok/metrics/correlation.hpp>
#include <acttok/metrics/token_stats.hpp>
#include <acttok/paradigms.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

using acttok::index;
using acttok::json;
using acttok::matrix_d;

/// One row of the table: a tokenizer fitted on a dataset, and what its training chunks look like.
struct study_row {
  std::string name;      // "FAST", "Stable-FAST L2", "FAST-C L3", "FAST-L L4"
  std::string chunking;  // "H = 10" or "C = 18.84 (H0 = 10)"
  std::size_t chunks = 0;
  double token_mean = 0, token_std = 0;
  double length_mean = 0, length_std = 0;
  double nonzero_mean = 0;
  std::optional<double> correlation;  // Pearson r(non-zero count, token count); none if either is constant
  std::int64_t vocab = 0;             // vocabulary the BPE reached (training stops early on small data)
  index capped = 0;                   // Stable-FAST windows that hit max_length below the target
};

struct mean_std {
  double mean = 0, std = 0;
};

// Population mean and standard deviation (numpy's default), via the metrics helper.
mean_std stats_of(const std::vector<std::int64_t>& v) {
  const auto s = acttok::token_length_stats(v);
  return {s.mean, s.stddev};
}

std::string fixed(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

struct study_options {
  std::vector<std::string> files;
  std::string json_out;
  index stride = 1;
  std::int64_t vocab = 1024;
};

// Fits `tok` on the episodes and measures its training chunks: the windows its chunker cuts from every episode.
template <class Tok>
study_row measure(Tok tok, const acttok::dataset<double>& episodes, std::string name, std::string chunking) {
  tok.fit(episodes);
  std::vector<std::int64_t> tokens, lengths, nonzero;
  study_row row;
  for (const auto& episode : episodes) {
    for (const auto& chunk : tok.chunk(episode)) {
      tokens.push_back(static_cast<std::int64_t>(tok.encode(chunk).size()));
      lengths.push_back(chunk.rows());
      nonzero.push_back(tok.complexity(tok.normalizer().normalize(chunk)));
    }
  }
  row.name = std::move(name);
  row.chunking = std::move(chunking);
  row.chunks = tokens.size();
  const auto t = stats_of(tokens), l = stats_of(lengths), z = stats_of(nonzero);
  row.token_mean = t.mean;
  row.token_std = t.std;
  row.length_mean = l.mean;
  row.length_std = l.std;
  row.nonzero_mean = z.mean;
  row.vocab = tok.vocab_size();
  std::vector<double> x(nonzero.begin(), nonzero.end()), y(tokens.begin(), tokens.end());
  if (x.size() >= 2 && z.std > 0 && t.std > 0) row.correlation = acttok::pearson_correlation(x, y);
  if constexpr (std::same_as<typename Tok::chunker_type, acttok::complexity_targeted_chunker>) {
    const double c = *tok.chunker().target();
    row.chunking = "C = " + fixed(c) + row.chunking;
    for (std::size_t i = 0; i < lengths.size(); ++i)
      if (lengths[i] == tok.chunker().max_length() && static_cast<double>(nonzero[i]) < c) ++row.capped;
  }
  return row;
}

std::vector<study_row> study_dataset(const acttok::labeled_dataset& data, const study_options& o) {
  std::vector<study_row> rows;
  const acttok::bpe::options codec{o.vocab, 2};
  const auto fast_at = [&](index h) {
    acttok::fast_options f;
    f.horizon = h;
    f.stride = o.stride;
    f.vocab_size = codec.vocab_size;
    f.min_frequency = codec.min_frequency;
    return acttok::make_fast(f);
  };
  rows.push_back(measure(fast_at(10), data.episodes, "FAST", "H = 10"));
  static constexpr acttok::complexity_level levels[] = {acttok::complexity_level::level1, acttok::complexity_level::level2,
                                                        acttok::complexity_level::level3, acttok::complexity_level::level4};
  std::vector<study_row> stable, fast_c, fast_l;
  for (const auto level : levels) {
    const int l = static_cast<int>(level);
    acttok::stable_fast_options s;
    s.chunker = acttok::complexity_targeted_chunker::options::at_level(level);
    s.chunker.stride = o.stride;
    s.vocab_size = codec.vocab_size;
    s.min_frequency = codec.min_frequency;
    auto tok = acttok::make_stable_fast(s);
    const index h0 = s.chunker.initial_length;
    // measure() labels the row with the calibrated target once fitted.
    study_row row = measure(tok, data.episodes, "Stable-FAST L" + std::to_string(l), " (H0 = " + std::to_string(h0) + ")");
    stable.push_back(row);
    // FAST-C: the fixed length whose mean complexity is the target (by construction, H = the initial length).
    fast_c.push_back(measure(fast_at(h0), data.episodes, "FAST-C L" + std::to_string(l), "H = " + std::to_string(h0)));
    // FAST-L: the fixed length matched to Stable-FAST's mean chunk length (rounded, as the paper's 6, 11, 36, 63).
    const auto hl = std::max<index>(1, static_cast<index>(std::lround(row.length_mean)));
    fast_l.push_back(measure(fast_at(hl), data.episodes, "FAST-L L" + std::to_string(l), "H = " + std::to_string(hl)));
  }
  for (auto* group : {&stable, &fast_c, &fast_l})
    for (auto& r : *group) rows.push_back(std::move(r));
  return rows;
}

void print_table(const std::string& dataset, index steps, index dims, const std::vector<study_row>& rows,
                 std::ostream& out) {
  out << "\n### " << dataset << " (" << steps << " steps, D = " << dims << ")\n\n";
  out << "| tokenizer | chunking | chunks | tokens mean | tokens σ | chunk length mean | chunk length σ | "
         "non-zero mean | r(non-zero, tokens) | vocab |\n";
  out << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    out << "| " << r.name << " | " << r.chunking << " | " << r.chunks << " | " << fixed(r.token_mean) << " | "
        << fixed(r.token_std) << " | " << fixed(r.length_mean) << " | " << fixed(r.length_std) << " | "
        << fixed(r.nonzero_mean) << " | " << (r.correlation ? fixed(*r.correlation, 3) : std::string("n/a")) << " | "
        << r.vocab << " |\n";
  }
  index capped = 0;
  for (const auto& r : rows) capped += r.capped;
  if (capped > 0)
    out << "\nStable-FAST windows that reached max_length (4 × H0) below the target: " << capped << "\n";
}

json row_json(const study_row& r) {
  json j = {{"tokenizer", r.name},          {"chunking", r.chunking},       {"chunks", r.chunks},
            {"token_mean", r.token_mean},   {"token_std", r.token_std},     {"length_mean", r.length_mean},
            {"length_std", r.length_std},   {"nonzero_mean", r.nonzero_mean}, {"vocab", r.vocab},
            {"capped", r.capped}};
  j["correlation"] = r.correlation ? json(*r.correlation) : json(nullptr);
  return j;
}

// The four shared datasets, when the shared folder is present (the tool's default data for this study).
std::vector<std::string> default_files() {
  std::vector<std::string> out;
#ifdef ACTTOK_SHARED_DATA_DIR
  for (const char* name : {"bridge_octo_debug", "pusht", "robosuite_panda_osc", "unitree_g1_inspire_pick_bottle"}) {
    const auto file = std::filesystem::path(ACTTOK_SHARED_DATA_DIR) / name / "actions.csv";
    if (std::filesystem::is_regular_file(file)) out.push_back(file.string());
  }
#endif
  return out;
}

void run_study(const study_options& o) {
  if (o.stride < 1) throw acttok::tool::usage_error("stable-fast-study: --stride is " + std::to_string(o.stride) +
                                                    ", expected at least 1");
  if (o.vocab < 2) throw acttok::tool::usage_error("stable-fast-study: --vocab is " + std::to_string(o.vocab) +
                                                   ", expected at least 2");
  auto files = o.files.empty() ? default_files() : o.files;
  if (files.empty())
    throw acttok::tool::usage_error("stable-fast-study: no --data given and the shared datasets are absent");
  std::cout << "## Stable-FAST study: FAST vs Stable-FAST (complexity levels 1-4) and the FAST-C / FAST-L baselines\n\n"
            << "Every row: quantile normalization (q01/q99 → [-1, 1]) fitted on the dataset, DCT-II, γ = 10, BPE with "
               "vocabulary "
            << o.vocab << " and min frequency 2 (training stops earlier on small data; the reached size is in 'vocab'),"
            << " training chunks at stride " << o.stride << ". Token and chunk statistics are over all training chunks; "
               "σ is the population standard deviation.\n";
  json all = json::array();
  for (const auto& file : files) {
    const auto data = acttok::read_dataset(file);
    const auto rows = study_dataset(data, o);
    print_table(data.name, data.steps(), data.dims(), rows, std::cout);
    json rj = json::array();
    for (const auto& r : rows) rj.push_back(row_json(r));
    all.push_back({{"dataset", data.name}, {"file", file}, {"steps", data.steps()}, {"dims", data.dims()},
                   {"vocab", o.vocab}, {"stride", o.stride}, {"rows", rj}});
  }
  std::cout << "\nPaper (LIBERO, Table 1): token-length σ FAST 5.20 → Stable-FAST 2.21; mean 14.74 → 14.87.\n";
  if (!o.json_out.empty()) {
    std::ofstream out(o.json_out);
    out << all.dump(1) << "\n";
    if (!out) throw acttok::format_error("stable-fast-study: cannot write '" + o.json_out + "'");
  }
}

}  // namespace

void add_stable_fast_study_command(CLI::App& app) {
  auto opts = std::make_shared<study_options>();
  CLI::App* cmd = app.add_subcommand(
      "stable-fast-study",
      "FAST vs Stable-FAST at the four complexity levels, with the FAST-C / FAST-L baselines (Stable-FAST App. D): "
      "token-length and chunk-length mean and σ, and r(non-zero coefficients, BPE tokens) per dataset");
  cmd->add_option("--data", opts->files, "episode file(s) (CSV, .npy, .npz, HDF5); default: the four shared datasets");
  cmd->add_option("--json", opts->json_out, "also write the numbers to this JSON file");
  cmd->add_option("--stride", opts->stride, "training chunks start every S steps (default 1, as the paper)");
  cmd->add_option("--vocab", opts->vocab, "BPE vocabulary size for every row (default 1024)");
  cmd->callback([opts] { run_study(*opts); });
}
