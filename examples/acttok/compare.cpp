// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok compare` — the library's comparison engine on a dataset, printed as a table (and JSON, SVG).
#include "compare.hpp"

#include "checks.hpp"
#include "common.hpp"

#include <acttok/compare/engine.hpp>
#include <acttok/compare/json.hpp>
#include <acttok/compare/sweep.hpp>
#include <acttok/report/progress.hpp>
#include <acttok/report/table.hpp>
#include <acttok/report/tradeoff.hpp>

#include <filesystem>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace acttok::tool {
namespace {

struct compare_options {
  std::optional<std::string> data;
  synthetic_choice synth;
  index horizon = 10;
  std::string stride = "auto";
  std::string paradigms = "all";
  std::optional<std::string> json_path;
  std::optional<std::string> plots_dir;
  unsigned threads = 0;
  unsigned timing_threads = 1;
  double holdout = 0.2;
  std::int64_t vocab_size = 1024;
  double scale = 10.0;
  double min_time = 0.1;
  bool strict_alphabet = false;
  std::size_t plot_episodes = 3;
  std::vector<std::string> sweep;
  std::optional<std::int64_t> token_budget;
  std::optional<double> rate_hz;
};

/// `--stride`: a positive integer, or "auto" (the engine's automatic stride).
std::optional<index> parse_stride(const std::string& text) {
  if (text == "auto") return std::nullopt;
  index s = 0;
  try {
    std::size_t used = 0;
    s = static_cast<index>(std::stoll(text, &used));
    if (used != text.size()) s = 0;
  } catch (const std::exception&) {
    s = 0;
  }
  if (s < 1) throw usage_error("--stride: '" + text + "' is not a positive integer or 'auto'");
  return s;
}

void print_table(std::ostream& out, const comparison& c, const compare_options& o) {
  const dataset_report& d = c.dataset;
  const std::vector<paradigm_report>& results = c.paradigms;
  const index stride = d.stride;
  out << "acttok compare: " << d.name << " (" << d.episodes << " episodes, " << d.steps << " steps, " << d.dims
      << " dims)\n";
  out << "  data:   " << d.source << "\n";
  if (d.held_out)
    out << "  split:  fit on " << d.train_episodes.size() << " episodes, measured on " << d.eval_episodes.size()
        << " held-out episodes (--holdout " << report::format_sig(o.holdout, 2)
        << ", spread evenly through the file)\n";
  else
    out << "  split:  one episode or --holdout 0: fitted and measured on the same " << d.eval_episodes.size()
        << " episode(s)\n";
  out << "  chunks: horizon " << d.horizon << " (Stable-FAST: initial length), training stride " << stride
      << "; measured on non-overlapping chunks tiling each episode\n";
  out << "  errors, A-VI, A-AI: quantile-normalized space (q01/q99 -> [-1, 1]); originals A-VI "
      << report::format_sig(d.a_vi, 3) << ", A-AI " << report::format_sig(d.a_ai, 3) << "\n\n";
  const std::string per = c.settings.rate_hz ? "tokens/s" : "tokens/step";
  std::vector<std::string> header{"paradigm", "code", "tokens/chunk", "p50/p90/p99/max", "chunk len", per, "MAE",
                                  "max err", "A-VI", "A-AI", "encode/s", "decode/s", "fit s"};
  if (c.settings.token_budget) header.insert(header.begin() + 4, "> " + std::to_string(*c.settings.token_budget));
  if (!c.sweep.empty()) header.emplace_back("Pareto");
  report::text_table t(header);
  const std::vector<bool> front = tradeoff_front(c);
  bool any_failure = false;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const paradigm_report& r = results[k];
    const std::vector<double> ok = detail::encoded_lengths(r);
    std::vector<std::string> row{
        display_name(r), r.discrete ? "tokens" : "reals",
        report::format_mean_std(detail::mean_of(ok), detail::std_of(ok), 1),
        report::format_fixed(detail::percentile_of(ok, 50), 0) + "/" + report::format_fixed(detail::percentile_of(ok, 90), 0) +
            "/" + report::format_fixed(detail::percentile_of(ok, 99), 0) + "/" +
            report::format_fixed(ok.empty() ? std::nan("") : *std::max_element(ok.begin(), ok.end()), 0),
        report::format_mean_std(detail::mean_of(r.chunk_lengths), detail::std_of(r.chunk_lengths), 1),
        report::format_sig(tradeoff_tokens(c, r), 3), report::format_sig(r.error.mae, 3),
        report::format_sig(r.error.max_abs, 3), report::format_sig(r.a_vi, 3), report::format_sig(r.a_ai, 3),
        report::format_rate(r.encode_chunks_per_s), report::format_rate(r.decode_chunks_per_s),
        report::format_fixed(r.fit_seconds, 2)};
    if (c.settings.token_budget)
      row.insert(row.begin() + 4, ok.empty() ? std::string("-")
                                             : report::format_fixed(100.0 * static_cast<double>(detail::over_budget(
                                                                                r, *c.settings.token_budget)) /
                                                                        static_cast<double>(ok.size()),
                                                                    1) +
                                                   "%");
    if (!c.sweep.empty()) row.emplace_back(front[k] ? "*" : "");
    t.add_row(row);
    any_failure = any_failure || r.encode_failures + r.decode_failures > 0;
  }
  out << t.render();
  out << "\np50/p90/p99/max: percentiles of the tokens per chunk; " << per
      << (c.settings.rate_hz ? ": code spent per second of data" : ": code spent per step of data") << " (padded episode ends excluded)"
      << (c.settings.rate_hz ? " at " + report::format_sig(*c.settings.rate_hz, 4) + " Hz" : std::string()) << "\n";
  if (c.settings.token_budget)
    out << "> " << *c.settings.token_budget << ": share of encoded chunks whose code is longer than the token budget\n";
  if (!c.sweep.empty())
    out << "Pareto: * on the front of " << per << " against MAE (no other point has both fewer tokens and less "
        << "error); encode/decode rates measured while the points ran in parallel\n";
  out << "encode/s, decode/s: chunks per second over the " << (results.empty() ? 0 : results.front().tokens.size())
      << " evaluation chunks (Stable-FAST: its own chunks), "
      << (o.timing_threads == 1 ? std::string("single-threaded") : std::to_string(o.timing_threads) + " threads")
      << "; fit on " << (o.threads == 0 ? std::string("all cores") : std::to_string(o.threads) + " thread(s)") << "\n";
  for (const auto& r : results)
    if (r.beyond_alphabet > 0)
      out << display_name(r) << ": " << r.beyond_alphabet << " of " << r.tokens.size()
          << " evaluation chunks have coefficients beyond the range fitted on the training episodes; "
          << (o.strict_alphabet ? "refused (--strict-alphabet)" : "saturated to it (--strict-alphabet refuses them)")
          << "\n";
  if (any_failure) {
    out << "failures (chunks the tokenizer refused; excluded from the errors):\n";
    for (const auto& r : results)
      if (r.encode_failures + r.decode_failures > 0)
        out << "  " << display_name(r) << ": " << r.encode_failures << " encode, " << r.decode_failures << " decode of "
            << r.tokens.size() << "; first: " << r.first_failure << "\n";
  }
  out << "total " << report::format_fixed(c.seconds, 1) << " s\n";
}

/// tradeoff.svg: tokens against reconstruction error of every paradigm (or point of a sweep), the front marked.
std::string write_tradeoff_plot(const std::string& dir, const comparison& c) {
  std::vector<report::tradeoff_point> points;
  const std::vector<bool> front = tradeoff_front(c);
  for (std::size_t k = 0; k < c.paradigms.size(); ++k) {
    const paradigm_report& r = c.paradigms[k];
    std::string label;
    for (auto it = r.setting.begin(); it != r.setting.end(); ++it)
      label += (label.empty() ? "" : ", ") + (it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
    points.push_back({r.name, label, tradeoff_tokens(c, r), r.error.mae, front[k]});
  }
  std::string swept;
  for (const auto& a : c.sweep) swept += (swept.empty() ? "; swept: " : ", ") + a.option;
  const report::figure_text text{
      "Code spent against reconstruction error", c.dataset.name + ", H = " + std::to_string(c.dataset.horizon) + swept +
                                                     "; ringed: the Pareto front",
      c.settings.rate_hz ? "tokens per second of motion" : "tokens per step of motion",
      "reconstruction MAE (normalized space)"};
  const auto path = (std::filesystem::path(dir) / "tradeoff.svg").string();
  report::tradeoff_chart(text, points).save(path);
  return path;
}

void run_compare(const compare_options& o) {
  comparison_settings s;
  s.paradigms = parse_paradigms(o.paradigms);
  if (o.horizon < 1) throw usage_error("--horizon: " + std::to_string(o.horizon) + ", expected at least 1");
  if (!(o.holdout >= 0.0 && o.holdout < 1.0))
    throw usage_error("--holdout: " + std::to_string(o.holdout) + ", expected a fraction in [0, 1)");
  s.horizon = o.horizon;
  s.stride = parse_stride(o.stride);
  s.holdout = o.holdout;
  s.vocab_size = o.vocab_size;
  s.scale = o.scale;
  s.saturate = !o.strict_alphabet;
  s.threads = o.threads;
  s.timing_threads = o.timing_threads;
  s.min_time = o.min_time;
  s.plot_episodes = o.plot_episodes;
  s.token_budget = o.token_budget;
  s.rate_hz = o.rate_hz;
  std::vector<sweep_axis> axes;
  try {
    for (const auto& spec : o.sweep) axes.push_back(parse_sweep_axis(spec));
    (void)detail::sweep_points<builtin_paradigms>(s.paradigms, axes);  // a bad sweep is a usage error, before loading
  } catch (const invalid_input& e) {
    throw usage_error(e.what());
  }
  const labeled_dataset data = load_dataset(o.data, o.synth, o.threads);
  comparison c;
  {
    const std::size_t points = axes.empty() ? s.paradigms.size() : detail::sweep_points<builtin_paradigms>(s.paradigms, axes).size();
    report::progress_bar bar("compare", 2 * points);
    std::size_t shown = 0;
    const comparison_progress show = [&](const std::string& status, std::size_t done, std::size_t) {
      bar.set_status(status);
      if (done > shown) bar.advance(done - shown);
      shown = done;
    };
    const std::string source = dataset_source(o.data, o.synth);
    c = axes.empty() ? compare(data, s, source, show) : compare_sweep(data, s, axes, source, show);
  }
  print_table(std::cout, c, o);
  if (o.json_path) {
    write_text_file(*o.json_path, to_json(c).dump(2) + "\n", "compare --json");
    std::cout << "wrote " << *o.json_path << "\n";
  }
  if (o.plots_dir) {
    for (const auto& f : write_compare_plots(*o.plots_dir, c.dataset, c.paradigms)) std::cout << "wrote " << f << "\n";
    std::cout << "wrote " << write_tradeoff_plot(*o.plots_dir, c) << "\n";
  }
}

}  // namespace

void add_compare_command(CLI::App& app) {
  auto o = std::make_shared<compare_options>();
  CLI::App* cmd = app.add_subcommand(
      "compare", "Fit every paradigm on the same data and print one row per paradigm: tokens per chunk, chunk "
                 "length, reconstruction error, A-VI/A-AI of the reconstructions, throughput");
  cmd->add_option("--data", o->data,
                  "Dataset file: .csv (episode,t,a0,...), .npy, .npz, .h5/.hdf5 (data/demo_*/actions); default: the "
                  "built-in synthetic demonstrations");
  cmd->add_option("--synthetic", o->synth.preset, "Built-in dataset preset when there is no --data: 7d or 14d")
      ->capture_default_str();
  cmd->add_option("--horizon", o->horizon, "Chunk length H for every paradigm (Stable-FAST: its initial length)")
      ->capture_default_str()
      ->check(positive_up_to(limits{}.chunk_length));
  cmd->add_option("--stride", o->stride,
                  "Training windows start every S steps; auto: 1 up to 10k training steps, sparser above")
      ->capture_default_str();
  cmd->add_option("--paradigms", o->paradigms,
                  "Comma-separated registered paradigms: " + registered_paradigms(",") + " (or all)")
      ->capture_default_str();
  cmd->add_option("--holdout", o->holdout, "Fraction of episodes held out for measuring (0: measure on the training episodes)")
      ->capture_default_str();
  cmd->add_option("--vocab-size", o->vocab_size, "BPE vocabulary of fast and stable-fast")
      ->capture_default_str()
      ->check(positive_up_to(limits{}.vocab_size));
  cmd->add_option("--scale", o->scale, "DCT coefficient scale gamma of fast and stable-fast")
      ->capture_default_str()
      ->check(positive_real());
  cmd->add_flag("--strict-alphabet", o->strict_alphabet,
               "fast, stable-fast, bspline: refuse held-out chunks whose coefficients lie beyond the range fitted on "
               "the training episodes (counted as encode failures) instead of saturating them");
  cmd->add_option("--sweep", o->sweep,
                  "Sweep an option: name=v1,v2,... (registry option names, e.g. vocab_size, scale, horizon, codes, "
                  "layers, bins); each paradigm is fitted once per setting of the options it has, several --sweep "
                  "flags form a grid, the points run in parallel")
      ->expected(1)
      ->take_all();
  cmd->add_option("--token-budget", o->token_budget,
                  "Report the share of chunks whose code is longer than this many tokens")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--rate", o->rate_hz, "Control rate of the data in Hz: report tokens per second of motion "
                                        "(default: tokens per step)")
      ->check(positive_real());
  cmd->add_option("--json", o->json_path, "Write the results as JSON to this file");
  cmd->add_option("--plots", o->plots_dir,
                  "Write SVG figures into this directory (tradeoff.svg: tokens against error, the Pareto front marked)");
  cmd->add_option("--threads", o->threads, "Threads for fitting (0: all cores)")->capture_default_str();
  cmd->add_option("--timing-threads", o->timing_threads, "Threads for the timed encode/decode passes")
      ->capture_default_str()
      ->check(positive_up_to(1024));
  cmd->add_option("--min-time", o->min_time, "Repeat each timed pass until it took at least this many seconds")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->callback([o] { run_compare(*o); });
}

}  // namespace acttok::tool
