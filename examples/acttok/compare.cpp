// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok compare` — fit every paradigm on the same episodes, measure them on the same held-out chunks.
#include "compare.hpp"

#include "checks.hpp"
#include "common.hpp"

#include <acttok/any_tokenizer.hpp>
#include <acttok/core/parallel.hpp>
#include <acttok/metrics/smoothness.hpp>
#include <acttok/metrics/token_stats.hpp>
#include <acttok/normalize/quantile.hpp>
#include <acttok/quantize/scale_round.hpp>
#include <acttok/report/progress.hpp>
#include <acttok/report/table.hpp>
#include <acttok/transform/dct.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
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

/// Training windows start every `stride` steps. "auto" keeps the training set near 10,000 windows: stride 1 (FAST's
/// every-step windows) for datasets up to that size, sparser for larger ones, so fitting the learned codecs (BPE,
/// residual VQ) stays within seconds on the largest shared dataset.
index resolve_stride(const std::string& text, std::size_t train_steps, index horizon) {
  if (text == "auto") {
    constexpr std::size_t target = 10000;
    const auto s = static_cast<index>((train_steps + target - 1) / target);
    return std::clamp<index>(s, 1, std::max<index>(1, horizon));
  }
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

/// Held-out episodes: `fraction` of them (at least one, never all), spread evenly through the file because files
/// are often ordered by task. Empty when there is only one episode or fraction is 0.
std::vector<std::size_t> held_out_episodes(std::size_t n, double fraction) {
  if (n < 2 || fraction <= 0.0) return {};
  const auto k = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n))), 1,
                                         n - 1);
  std::vector<std::size_t> out;
  for (std::size_t j = 0; j < k; ++j)
    out.push_back(static_cast<std::size_t>((static_cast<double>(j) + 0.5) * static_cast<double>(n) /
                                           static_cast<double>(k)));
  return out;
}

/// Non-overlapping windows that tile an episode of `n` steps, taken from the tokenizer's own windows `all` (sorted by
/// start; its chunker decides the lengths: fixed H, or Stable-FAST's variable ones): from step 0, each tile is the
/// window that starts where the previous tile ended. Where no window starts there (a training stride > 1, or the
/// end of an episode past the chunker's last start), the tile takes the length of the next window that starts later
/// (or of the last window). For fixed chunkers this is exactly fixed_chunker(H, H); stitching the tiles' decodes
/// gives the trajectory a policy executing the chunks one after another would produce.
std::vector<window> tile(const std::vector<window>& all, index n) {
  std::vector<window> out;
  if (all.empty()) return out;
  std::size_t i = 0;
  for (index next = 0; next < n;) {
    while (i < all.size() && all[i].start < next) ++i;
    const index length = i < all.size() ? all[i].length : all.back().length;
    out.push_back({next, length});
    next += length;
  }
  return out;
}

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double std_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean_of(v);
  double s = 0;
  for (const double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size()));  // population std, as numpy's default
}

/// Runs `pass` (which processes `count` chunks) until at least `min_time` seconds have passed; chunks per second.
template <class F>
double throughput(std::size_t count, double min_time, F&& pass) {
  std::size_t reps = 0;
  const stopwatch sw;
  do {
    pass();
    ++reps;
  } while (sw.seconds() < min_time && reps < 1000);
  const double t = sw.seconds();
  return t > 0 ? static_cast<double>(count * reps) / t : std::numeric_limits<double>::infinity();
}

struct eval_context {
  const labeled_dataset* data = nullptr;
  dataset<double> train;
  std::vector<std::size_t> eval;            // episode indices
  std::vector<matrix_d> eval_normalized;    // common-normalized evaluation episodes
  quantile_normalizer common;               // the space errors are measured in
  std::vector<std::size_t> plotted;         // indices into eval
};

paradigm_report evaluate(const std::string& name, const paradigm_options& po, const eval_context& ctx,
                         const compare_options& o, report::progress_bar& bar) {
  paradigm_report r;
  r.name = name;
  any_tokenizer tok = make_paradigm(name, po, !o.strict_alphabet);
  bar.set_status(name + ": fitting");
  const stopwatch fit_clock;
  try {
    tok.fit(ctx.train, fit_options{o.threads});
  } catch (const acttok::error& e) {
    detail::raise<invalid_input>("compare: fitting ", name, " on ", ctx.data->name, " failed: ", e.what());
  }
  r.fit_seconds = fit_clock.seconds();
  r.discrete = tok.is_discrete();
  r.vocab_size = tok.vocab_size();
  bar.advance();
  bar.set_status(name + ": evaluating");

  // Evaluation chunks: the tiling windows of every held-out episode, in raw space.
  struct item {
    std::size_t episode;  // index into ctx.eval
    window w;
  };
  std::vector<item> items;
  for (std::size_t k = 0; k < ctx.eval.size(); ++k) {
    const matrix_d& ep = ctx.data->episodes[ctx.eval[k]];
    for (const window w : tile(tok.windows(ep), ep.rows())) items.push_back({k, w});
  }
  for (std::size_t e = 0; e < ctx.train.size(); ++e) r.train_chunks += tok.windows(ctx.train[e]).size();
  std::vector<matrix_d> chunks(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    chunks[i] = extract_window<double>(ctx.data->episodes[ctx.eval[items[i].episode]], items[i].w);
    r.beyond_alphabet += symbols_beyond_alphabet(tok, chunks[i]) > 0 ? 1U : 0U;
  }

  // Timed encode. A chunk the tokenizer refuses (e.g. a held-out coefficient beyond FAST's fitted alphabet) is
  // counted and reported, not hidden: the table shows the count, the JSON the first message.
  std::vector<std::optional<any_code>> codes(items.size());
  std::mutex failure_mutex;
  const auto note_failure = [&](const std::string& what) {
    const std::lock_guard lock(failure_mutex);
    if (r.first_failure.empty()) r.first_failure = what;
  };
  r.encode_chunks_per_s = throughput(items.size(), o.min_time, [&] {
    detail::parallel_for(items.size(), o.timing_threads, [&](std::size_t i) {
      try {
        codes[i] = tok.encode(chunks[i]);
      } catch (const acttok::error& e) {
        codes[i].reset();
        note_failure(std::string("encode: ") + e.what());
      }
    });
  });
  for (const auto& c : codes) r.encode_failures += c ? 0U : 1U;

  // Timed decode of the codes that exist, each at its own chunk length.
  std::vector<std::optional<matrix_d>> recon(items.size());
  std::size_t decodable = 0;
  for (const auto& c : codes) decodable += c ? 1U : 0U;
  r.decode_chunks_per_s = throughput(decodable, o.min_time, [&] {
    detail::parallel_for(items.size(), o.timing_threads, [&](std::size_t i) {
      if (!codes[i]) return;
      decode_options d;
      d.horizon = items[i].w.length;
      auto res = tok.try_decode(*codes[i], d);
      if (res) recon[i] = std::move(res).value();
      else {
        recon[i].reset();
        note_failure("decode: " + res.reason());
      }
    });
  });
  for (std::size_t i = 0; i < items.size(); ++i) r.decode_failures += codes[i] && !recon[i] ? 1U : 0U;

  // Errors on the real rows (the padded tail of an episode's last window repeats the last action and is not data),
  // in the common normalized space; the reconstructions are stitched per episode for A-VI / A-AI and the plots.
  const dct2 dct{};
  const scale_round gamma(10.0);
  reconstruction_accumulator acc;
  std::vector<matrix_d> stitched(ctx.eval.size());
  std::vector<bool> complete(ctx.eval.size(), true);
  for (std::size_t k = 0; k < ctx.eval.size(); ++k)
    stitched[k] = matrix_d::Constant(ctx.data->episodes[ctx.eval[k]].rows(), ctx.data->episodes[ctx.eval[k]].cols(),
                                     std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < items.size(); ++i) {
    const auto& [k, w] = items[i];
    const index n = ctx.data->episodes[ctx.eval[k]].rows();
    const index real = std::min(w.length, n - w.start);
    const matrix_d normalized_chunk = ctx.common.normalize(chunks[i]);
    r.chunk_lengths.push_back(static_cast<double>(w.length));
    r.complexity.push_back(static_cast<double>(gamma.count_nonzero<double>(dct.forward(normalized_chunk))));
    r.tokens.push_back(codes[i] ? static_cast<double>(any_tokenizer::size(*codes[i]))
                                : std::numeric_limits<double>::quiet_NaN());
    if (!recon[i] || recon[i]->rows() < real || recon[i]->cols() != normalized_chunk.cols()) {
      complete[k] = false;
      continue;
    }
    const matrix_d rec = ctx.common.normalize(recon[i]->topRows(real));
    acc.add(normalized_chunk.topRows(real), rec);
    stitched[k].middleRows(w.start, real) = rec;
  }
  if (acc.rows() > 0) {
    r.error = acc.result();
  } else {
    r.error.mae = r.error.rmse = r.error.max_abs = std::numeric_limits<double>::quiet_NaN();
  }
  std::vector<matrix_d> smooth_rollouts;
  for (std::size_t k = 0; k < ctx.eval.size(); ++k)
    if (complete[k] && stitched[k].rows() >= 4 && stitched[k].allFinite()) smooth_rollouts.push_back(stitched[k]);
  if (!smooth_rollouts.empty()) {
    r.a_vi = task_complexity(smooth_rollouts, smoothness_metric::a_vi);
    r.a_ai = task_complexity(smooth_rollouts, smoothness_metric::a_ai);
  } else {
    r.a_vi = r.a_ai = std::numeric_limits<double>::quiet_NaN();
  }
  for (const std::size_t k : ctx.plotted) r.plotted.push_back(stitched[k]);
  bar.advance();
  return r;
}

/// A number for the JSON report: NaN (nothing measured) becomes null rather than an invalid token.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json to_json(const dataset_report& d, const std::vector<paradigm_report>& results, const compare_options& o,
                       index stride) {
  nlohmann::json j;
  j["dataset"] = {{"name", d.name},         {"source", d.source},   {"episodes", d.episodes},
                  {"steps", d.steps},       {"dims", d.dims},       {"columns", d.columns}};
  j["settings"] = {{"horizon", d.horizon},
                   {"train_stride", stride},
                   {"split", d.held_out ? "held-out episodes" : "train = eval"},
                   {"train_episodes", d.train_episodes.size()},
                   {"eval_episodes", d.eval_episodes.size()},
                   {"eval_episode_indices", d.eval_episodes},
                   {"error_space", "quantile-normalized (q01/q99 -> [-1, 1], fitted on the training episodes)"},
                   {"vocab_size", o.vocab_size},
                   {"beyond_alphabet", o.strict_alphabet ? "refused (encode failure)" : "saturated"},
                   {"scale", o.scale},
                   {"fit_threads", o.threads},
                   {"timing_threads", o.timing_threads}};
  j["originals"] = {{"a_vi", num(d.a_vi)}, {"a_ai", num(d.a_ai)}, {"episodes", d.smoothness_episodes}};
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : results) {
    std::vector<double> ok_tokens;
    for (const double t : r.tokens)
      if (std::isfinite(t)) ok_tokens.push_back(t);
    double values = 0;
    for (std::size_t i = 0; i < r.tokens.size(); ++i)
      if (std::isfinite(r.tokens[i])) values += r.chunk_lengths[i] * static_cast<double>(d.dims);
    double tokens_total = 0;
    for (const double t : ok_tokens) tokens_total += t;
    nlohmann::json p = {
        {"name", r.name},
        {"code", r.discrete ? "tokens" : "reals"},
        {"vocab_size", r.vocab_size},
        {"tokens_per_chunk_mean", num(mean_of(ok_tokens))},
        {"tokens_per_chunk_std", num(std_of(ok_tokens))},
        {"tokens_per_chunk_min", ok_tokens.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::min_element(ok_tokens.begin(), ok_tokens.end()))},
        {"tokens_per_chunk_max", ok_tokens.empty() ? nlohmann::json(nullptr) : nlohmann::json(*std::max_element(ok_tokens.begin(), ok_tokens.end()))},
        {"chunk_length_mean", num(mean_of(r.chunk_lengths))},
        {"chunk_length_std", num(std_of(r.chunk_lengths))},
        {"compression_ratio", tokens_total > 0 ? num(values / tokens_total) : nlohmann::json(nullptr)},
        {"recon_mae", num(r.error.mae)},
        {"recon_rmse", num(r.error.rmse)},
        {"recon_max", num(r.error.max_abs)},
        {"recon_dim_mae", r.error.dim_mean_abs},
        {"recon_dim_max", r.error.dim_max_abs},
        {"a_vi", num(r.a_vi)},
        {"a_ai", num(r.a_ai)},
        {"a_vi_instability", num(r.a_vi - d.a_vi)},
        {"a_ai_instability", num(r.a_ai - d.a_ai)},
        {"encode_chunks_per_s", num(r.encode_chunks_per_s)},
        {"decode_chunks_per_s", num(r.decode_chunks_per_s)},
        {"fit_seconds", num(r.fit_seconds)},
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

void print_table(std::ostream& out, const dataset_report& d, const std::vector<paradigm_report>& results,
                 const compare_options& o, index stride, double total_seconds) {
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
    std::vector<double> ok;
    for (const double v : r.tokens)
      if (std::isfinite(v)) ok.push_back(v);
    t.add_row({r.name, r.discrete ? "tokens" : "reals", report::format_mean_std(mean_of(ok), std_of(ok), 1),
               report::format_mean_std(mean_of(r.chunk_lengths), std_of(r.chunk_lengths), 1),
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
  out << "total " << report::format_fixed(total_seconds, 1) << " s\n";
}

void run_compare(const compare_options& o) {
  const stopwatch total;
  const auto names = parse_paradigms(o.paradigms);
  if (o.horizon < 1) throw usage_error("--horizon: " + std::to_string(o.horizon) + ", expected at least 1");
  if (!(o.holdout >= 0.0 && o.holdout < 1.0))
    throw usage_error("--holdout: " + std::to_string(o.holdout) + ", expected a fraction in [0, 1)");
  const labeled_dataset data = load_dataset(o.data, o.synth);

  eval_context ctx;
  ctx.data = &data;
  dataset_report d;
  d.name = data.name;
  d.source = dataset_source(o.data, o.synth);
  d.episodes = data.episodes.size();
  d.steps = static_cast<std::size_t>(data.steps());
  d.dims = static_cast<std::size_t>(data.dims());
  d.columns = data.columns;
  d.horizon = o.horizon;
  ctx.eval = held_out_episodes(data.episodes.size(), o.holdout);
  d.held_out = !ctx.eval.empty();
  std::size_t train_steps = 0;
  for (std::size_t e = 0; e < data.episodes.size(); ++e) {
    if (d.held_out && std::find(ctx.eval.begin(), ctx.eval.end(), e) != ctx.eval.end()) continue;
    ctx.train.push_back(data.episodes[e]);
    d.train_episodes.push_back(e);
    train_steps += static_cast<std::size_t>(data.episodes[e].rows());
  }
  if (!d.held_out) ctx.eval = d.train_episodes;
  d.eval_episodes = ctx.eval;
  const index stride = resolve_stride(o.stride, train_steps, o.horizon);
  d.stride = stride;

  // The common space for errors: every paradigm here normalizes with the same quantiles of the same training
  // episodes, so measuring all of them through one normalizer compares like with like (and binning's clipping to
  // [-1, 1] shows up as error instead of being normalized away).
  ctx.common.fit(ctx.train);
  std::vector<matrix_d> originals;
  for (const std::size_t e : ctx.eval) {
    ctx.eval_normalized.push_back(ctx.common.normalize(data.episodes[e]));
    if (data.episodes[e].rows() >= 4) originals.push_back(ctx.eval_normalized.back());
  }
  d.smoothness_episodes = originals.size();
  d.a_vi = originals.empty() ? std::numeric_limits<double>::quiet_NaN()
                             : task_complexity(originals, smoothness_metric::a_vi);
  d.a_ai = originals.empty() ? std::numeric_limits<double>::quiet_NaN()
                             : task_complexity(originals, smoothness_metric::a_ai);
  // Plot the first few evaluation episodes.
  for (std::size_t k = 0; k < std::min(o.plot_episodes, ctx.eval.size()); ++k) {
    ctx.plotted.push_back(k);
    d.plotted_episodes.push_back(ctx.eval[k]);
    d.plotted.push_back(ctx.eval_normalized[k]);
  }

  paradigm_options po;
  po.horizon = o.horizon;
  po.stride = stride;
  po.vocab_size = o.vocab_size;
  po.scale = o.scale;
  std::vector<paradigm_report> results;
  {
    report::progress_bar bar("compare", 2 * names.size());
    for (const auto& name : names) results.push_back(evaluate(name, po, ctx, o, bar));
  }
  print_table(std::cout, d, results, o, stride, total.seconds());
  if (o.json_path) {
    write_text_file(*o.json_path, to_json(d, results, o, stride).dump(2) + "\n", "compare --json");
    std::cout << "wrote " << *o.json_path << "\n";
  }
  if (o.plots_dir)
    for (const auto& f : write_compare_plots(*o.plots_dir, d, results)) std::cout << "wrote " << f << "\n";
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
                  "Comma-separated: fast,stable-fast,vq,binning,fourier-flow,bspline (or all)")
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
