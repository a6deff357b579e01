// SPDX-License-Identifier: Apache-2.0
// acttok: the comparison engine — every paradigm fitted on the same episodes, measured on the same held-out chunks.
#pragma once

#include "acttok/any_tokenizer.hpp"
#include "acttok/compare/json.hpp"
#include "acttok/compare/report.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/stopwatch.hpp"
#include "acttok/io/labeled_dataset.hpp"
#include "acttok/metrics/reconstruction.hpp"
#include "acttok/metrics/smoothness.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace acttok {

/// Told what a comparison is doing: a status line, and how many of `total` steps (a fit and a measurement per
/// paradigm) are done.
using comparison_progress = std::function<void(const std::string& status, std::size_t done, std::size_t total)>;

namespace detail {

/// Training windows start every `stride` steps by default so that the training set stays near 10,000 windows:
/// stride 1 (FAST's every-step windows) for datasets up to that size, sparser for larger ones, so fitting the
/// learned codecs (BPE, residual VQ) stays within seconds on large datasets.
template <class = void>
[[nodiscard]] index automatic_stride(std::size_t train_steps, index horizon) noexcept {
  constexpr std::size_t target = 10000;
  const auto s = static_cast<index>((train_steps + target - 1) / target);
  return std::clamp<index>(s, 1, std::max<index>(1, horizon));
}

/// Held-out episodes: `fraction` of them (at least one, never all), spread evenly through the file because files
/// are often ordered by task. Empty when there is only one episode or fraction is 0.
template <class = void>
[[nodiscard]] std::vector<std::size_t> held_out_episodes(std::size_t n, double fraction) {
  if (n < 2 || fraction <= 0.0) return {};
  const auto k = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n))), 1,
                                         n - 1);
  std::vector<std::size_t> out;
  for (std::size_t j = 0; j < k; ++j)
    out.push_back(static_cast<std::size_t>((static_cast<double>(j) + 0.5) * static_cast<double>(n) /
                                           static_cast<double>(k)));
  return out;
}

/// Runs `pass` (which processes `count` chunks) until at least `min_time` seconds have passed; chunks per second.
template <class F>
[[nodiscard]] double throughput(std::size_t count, double min_time, F&& pass) {
  std::size_t reps = 0;
  const stopwatch sw;
  do {
    pass();
    ++reps;
  } while (sw.seconds() < min_time && reps < 1000);
  const double t = sw.seconds();
  return t > 0 ? static_cast<double>(count * reps) / t : std::numeric_limits<double>::infinity();
}

/// The evaluation data every paradigm of a comparison shares.
struct comparison_context {
  const labeled_dataset* data = nullptr;
  dataset<double> train;
  std::vector<std::size_t> eval;          ///< episode indices
  std::vector<matrix_d> eval_normalized;  ///< common-normalized evaluation episodes
  quantile_normalizer common;             ///< the space errors are measured in
  std::vector<std::size_t> plotted;       ///< indices into eval
  std::size_t train_steps = 0;
  bool automatic_stride = true;           ///< the stride was not given: each horizon gets its automatic one
};

/// The comparison's settings as options (each paradigm takes those it has), with the options of `setting` (a
/// point of a sweep) in their place. A swept horizon gets its own automatic stride unless a stride was given.
template <class Tag = void>
[[nodiscard]] lazy_t<Tag, json> comparison_options(const comparison_settings& s, index stride,
                                                   const comparison_context& ctx, const lazy_t<Tag, json>& setting) {
  lazy_t<Tag, json> o = {{"horizon", s.horizon}, {"stride", stride}, {"vocab_size", s.vocab_size}, {"scale", s.scale}};
  if (s.saturate) o["symbols"] = "saturate";
  for (auto it = setting.begin(); it != setting.end(); ++it) o[it.key()] = it.value();
  if (ctx.automatic_stride && !setting.contains("stride") && o["horizon"].is_number_integer())
    o["stride"] = automatic_stride(ctx.train_steps, std::max<index>(1, o["horizon"].template get<index>()));
  return o;
}

/// Fits one paradigm (with the swept options `setting`, an empty object for none) on the training episodes and
/// measures it on the evaluation chunks.
template <class List>
[[nodiscard]] paradigm_report measure_paradigm(const std::string& name, const json& setting,
                                               const comparison_settings& s, index stride,
                                               const comparison_context& ctx, const std::function<void()>& fitted) {
  paradigm_report r;
  r.name = name;
  r.setting = setting;
  any_tokenizer tok = any_tokenizer::make_with<List>(name, comparison_options(s, stride, ctx, setting));
  const stopwatch fit_clock;
  try {
    tok.fit(ctx.train, fit_options{s.threads});
  } catch (const acttok::error& e) {
    raise<invalid_input>("compare: fitting ", display_name(r), " on ", ctx.data->name, " failed: ", e.what());
  }
  r.fit_seconds = fit_clock.seconds();
  r.discrete = tok.is_discrete();
  r.vocab_size = tok.vocab_size();
  if (fitted) fitted();

  // Evaluation chunks: every held-out episode cut as a runtime cuts it, one chunk after another (tokenizer::tiles),
  // in raw space.
  struct item {
    std::size_t episode;  // index into ctx.eval
    window w;
  };
  std::vector<item> items;
  for (std::size_t k = 0; k < ctx.eval.size(); ++k) {
    const matrix_d& ep = ctx.data->episodes[ctx.eval[k]];
    for (const window w : tok.tiles(ep)) items.push_back({k, w});
  }
  for (std::size_t e = 0; e < ctx.train.size(); ++e) r.train_chunks += tok.windows(ctx.train[e]).size();
  std::vector<matrix_d> chunks(items.size());
  for (std::size_t i = 0; i < items.size(); ++i) {
    chunks[i] = extract_window<double>(ctx.data->episodes[ctx.eval[items[i].episode]], items[i].w);
    r.beyond_alphabet += tok.out_of_range_symbols(chunks[i]) > 0 ? 1U : 0U;
  }

  // Timed encode. A chunk the tokenizer refuses (e.g. a held-out coefficient beyond FAST's fitted alphabet) is
  // counted and reported, not hidden: the table shows the count, the JSON the first message.
  std::vector<std::optional<any_code>> codes(items.size());
  std::mutex failure_mutex;
  const auto note_failure = [&](const std::string& what) {
    const std::lock_guard lock(failure_mutex);
    if (r.first_failure.empty()) r.first_failure = what;
  };
  r.encode_chunks_per_s = throughput(items.size(), s.min_time, [&] {
    parallel_for(items.size(), s.timing_threads, [&](std::size_t i) {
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
  r.decode_chunks_per_s = throughput(decodable, s.min_time, [&] {
    parallel_for(items.size(), s.timing_threads, [&](std::size_t i) {
      if (!codes[i]) return;
      decode_options d;
      d.horizon = items[i].w.length;
      auto res = tok.try_decode(*codes[i], d);
      if (res) {
        recon[i] = std::move(res).value();
      } else {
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
    r.real_steps.push_back(static_cast<double>(real));
    r.complexity.push_back(static_cast<double>(gamma.template count_nonzero<double>(dct.forward(normalized_chunk))));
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
  return r;
}

/// Checks the settings, splits `data` into training and evaluation episodes and measures the originals: the part
/// of a comparison every paradigm (and every point of a sweep) shares. Fills `out.dataset` and resolves the stride.
/// @throws invalid_input for an unknown paradigm, horizon < 1, holdout outside [0, 1), a stride < 1 or no episodes
template <class List>
void prepare_comparison(const labeled_dataset& data, comparison_settings& settings, std::string source,
                        comparison& out, comparison_context& ctx) {
  if (settings.paradigms.empty()) settings.paradigms = any_tokenizer::names<List>();
  for (const auto& name : settings.paradigms) (void)any_tokenizer::paradigm<List>(name);  // unknown names fail first
  if (settings.horizon < 1) raise<invalid_input>("compare: horizon is ", settings.horizon, ", expected >= 1");
  if (!(settings.holdout >= 0.0 && settings.holdout < 1.0))
    raise<invalid_input>("compare: holdout is ", settings.holdout, ", expected a fraction in [0, 1)");
  if (settings.token_budget && *settings.token_budget < 0)
    raise<invalid_input>("compare: token budget is ", *settings.token_budget, ", expected >= 0");
  if (settings.rate_hz && !(std::isfinite(*settings.rate_hz) && *settings.rate_hz > 0.0))
    raise<invalid_input>("compare: rate is ", *settings.rate_hz, " Hz, expected a positive finite number");
  if (data.episodes.empty()) raise<invalid_input>("compare: ", data.name, " has no episodes");

  ctx.data = &data;
  dataset_report& d = out.dataset;
  d.name = data.name;
  d.source = source.empty() ? data.name : std::move(source);
  d.episodes = data.episodes.size();
  d.steps = static_cast<std::size_t>(data.steps());
  d.dims = static_cast<std::size_t>(data.dims());
  d.columns = data.columns;
  d.horizon = settings.horizon;
  ctx.eval = held_out_episodes(data.episodes.size(), settings.holdout);
  d.held_out = !ctx.eval.empty();
  for (std::size_t e = 0; e < data.episodes.size(); ++e) {
    if (d.held_out && std::find(ctx.eval.begin(), ctx.eval.end(), e) != ctx.eval.end()) continue;
    ctx.train.push_back(data.episodes[e]);
    d.train_episodes.push_back(e);
    ctx.train_steps += static_cast<std::size_t>(data.episodes[e].rows());
  }
  if (!d.held_out) ctx.eval = d.train_episodes;
  d.eval_episodes = ctx.eval;
  ctx.automatic_stride = !settings.stride.has_value();
  const index stride = settings.stride.value_or(automatic_stride(ctx.train_steps, settings.horizon));
  if (stride < 1) raise<invalid_input>("compare: stride is ", stride, ", expected >= 1");
  settings.stride = stride;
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
  for (std::size_t k = 0; k < std::min(settings.plot_episodes, ctx.eval.size()); ++k) {
    ctx.plotted.push_back(k);
    d.plotted_episodes.push_back(ctx.eval[k]);
    d.plotted.push_back(ctx.eval_normalized[k]);
  }
}

}  // namespace detail

/// Fits every paradigm of `settings` (all registered ones by default) on the same training episodes of `data` and
/// measures each on the same held-out chunks, in one normalized space: tokens per chunk, chunk lengths,
/// reconstruction error, A-VI / A-AI of the stitched reconstructions, encode / decode throughput, fit time.
/// Deterministic but for the timings. `source` says where the data came from (for reports).
/// @throws invalid_input for an unknown paradigm, horizon < 1, holdout outside [0, 1), a negative token budget, a
///         rate that is not positive, an empty dataset, or a paradigm whose fit refuses the data (naming it and the
///         dataset)
template <class List = builtin_paradigms>
[[nodiscard]] comparison compare(const labeled_dataset& data, comparison_settings settings, std::string source = {},
                                 const comparison_progress& progress = {}) {
  const stopwatch total;
  comparison out;
  detail::comparison_context ctx;
  detail::prepare_comparison<List>(data, settings, std::move(source), out, ctx);
  const index stride = *settings.stride;
  const std::size_t steps = 2 * settings.paradigms.size();
  std::size_t done = 0;
  for (const auto& name : settings.paradigms) {
    if (progress) progress(name + ": fitting", done, steps);
    out.paradigms.push_back(detail::measure_paradigm<List>(name, json::object(), settings, stride, ctx, [&] {
      ++done;
      if (progress) progress(name + ": evaluating", done, steps);
    }));
    ++done;
    if (progress) progress(name + ": done", done, steps);
  }
  out.settings = std::move(settings);
  out.seconds = total.seconds();
  return out;
}

}  // namespace acttok
