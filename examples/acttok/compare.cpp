// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok compare` — the library's comparison engine on a dataset, printed as a table (and JSON, SVG).
#include "compare.hpp"

#include "checks.hpp"
#include "common.hpp"

#include <acttok/compare/engine.hpp>
#include <acttok/compare/json.hpp>
#include <acttok/report/progress.hpp>
#include <acttok/report/table.hpp>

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
  report::text_table t({"paradigm", "code", "tokens/chunk", "chunk len", "MAE", "max err", "A-VI", "A-AI",
                        "encode/s", "decode/s", "fit s"});
  bool any_failure = false;
  for (const auto& r : results) {
    const std::vector<double> ok = detail::encoded_lengths(r);
    t.add_row({r.name, r.discrete ? "tokens" : "reals",
               report::format_mean_std(detail::mean_of(ok), detail::std_of(ok), 1),
               report::format_mean_std(detail::mean_of(r.chunk_lengths), detail::std_of(r.chunk_lengths), 1),
               report::format_sig(r.error.mae, 3), report::format_sig(r.error.max_abs, 3),
               report::format_sig(r.a_vi, 3), report::format_sig(r.a_ai, 3),
               report::format_rate(r.encode_chunks_per_s), report::format_rate(r.decode_chunks_per_s),
               report::format_fixed(r.fit_seconds, 2)});
    any_failure = any_failure || r.encode_failures + r.decode_failures > 0;
  }
  out << t.render();
  out << "\nencode/s, decode/s: chunks per second over the " << (results.empty() ? 0 : results.front().tokens.size())
      << " evaluation chunks (Stable-FAST: its own chunks), "
      << (o.timing_threads == 1 ? std::string("single-threaded") : std::to_string(o.timing_threads) + " threads")
      << "; fit on " << (o.threads == 0 ? std::string("all cores") : std::to_string(o.threads) + " thread(s)") << "\n";
  for (const auto& r : results)
    if (r.beyond_alphabet > 0)
      out << r.name << ": " << r.beyond_alphabet << " of " << r.tokens.size()
          << " evaluation chunks have coefficients beyond the range fitted on the training episodes; "
          << (o.strict_alphabet ? "refused (--strict-alphabet)" : "saturated to it (--strict-alphabet refuses them)")
          << "\n";
  if (any_failure) {
    out << "failures (chunks the tokenizer refused; excluded from the errors):\n";
    for (const auto& r : results)
      if (r.encode_failures + r.decode_failures > 0)
        out << "  " << r.name << ": " << r.encode_failures << " encode, " << r.decode_failures << " decode of "
            << r.tokens.size() << "; first: " << r.first_failure << "\n";
  }
  out << "total " << report::format_fixed(c.seconds, 1) << " s\n";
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
  const labeled_dataset data = load_dataset(o.data, o.synth);
  comparison c;
  {
    report::progress_bar bar("compare", 2 * s.paradigms.size());
    std::size_t shown = 0;
    c = compare(data, s, dataset_source(o.data, o.synth), [&](const std::string& status, std::size_t done, std::size_t) {
      bar.set_status(status);
      if (done > shown) bar.advance(done - shown);
      shown = done;
    });
  }
  print_table(std::cout, c, o);
  if (o.json_path) {
    write_text_file(*o.json_path, to_json(c).dump(2) + "\n", "compare --json");
    std::cout << "wrote " << *o.json_path << "\n";
  }
  if (o.plots_dir)
    for (const auto& f : write_compare_plots(*o.plots_dir, c.dataset, c.paradigms)) std::cout << "wrote " << f << "\n";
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
                  "Comma-separated registered paradigms: fast,stable-fast,vq,binning,fourier-flow,bspline,fast-hf (or all)")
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
  cmd->add_option("--json", o->json_path, "Write the results as JSON to this file");
  cmd->add_option("--plots", o->plots_dir, "Write SVG figures into this directory");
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
