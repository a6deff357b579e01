// SPDX-License-Identifier: Apache-2.0
// acttok: the token-targeted chunker's measure — the BPE token count of a window, and the count model's fit.
#pragma once

#include "acttok/chunk/detail/targeted_search.hpp"
#include "acttok/codec/bpe.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/types.hpp"
#include "acttok/core/window.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace acttok::detail {

/// One episode's windows, per episode of a dataset.
using episode_windows = std::vector<std::vector<window>>;

/// Counts the BPE tokens of windows of one normalized episode: the window's rows (past the end, copies of the last
/// row, as extract_window pads) → the tokenizer's own dct2 → round(γ·x) (scale_round without an alphabet, the
/// tokenizer's rounding) → the count model's tokens. A symbol outside the count model's alphabet counts as the
/// nearest symbol of it: what out_of_range::saturate encodes, and a chunk the error mode refuses anyway.
/// Buffers are reused across calls (one counter per thread). (A template only so that a translation unit that does
/// not count compiles none of it.)
template <class = void>
class token_window_counter {
 public:
  /// Prepares the episode padded to `rows` rows (at least its own).
  void reset(const Eigen::Ref<const matrix_d>& episode, index rows, const dct2& transform, double scale,
             const bpe& model) {
    const index n = episode.rows(), d = episode.cols();
    rows = std::max(rows, n);
    padded_.resize(rows, d);
    padded_.topRows(n) = episode;
    for (index r = n; r < rows; ++r) padded_.row(r) = episode.row(n - 1);
    transform_ = &transform;
    scale_ = scale;
    model_ = &model;
  }

  /// Tokens of the window [t, t + h) (t + h ≤ the rows given to reset).
  [[nodiscard]] index tokens(index t, index h) {
    coefficients_ = transform_->forward(padded_.middleRows(t, h));
    // round(γ·x) as scale_round rounds it (ties to even), clamped to the alphabet before the conversion, so that a
    // coefficient beyond int32 counts as the alphabet's end like any other one beyond the alphabet
    const symbol_range range = model_->alphabet();
    const double lo = range.lo, hi = range.hi;
    const index n = coefficients_.size();
    base_.resize(static_cast<std::size_t>(n));
    const double* c = coefficients_.data();
    for (index i = 0; i < n; ++i) {
      const double s = std::clamp(scale_round::round_even<double>(scale_ * c[i]), lo, hi);
      base_[static_cast<std::size_t>(i)] = static_cast<token_id>(s - lo);
    }
    out_.clear();
    model_->model().encode(base_, out_);
    return static_cast<index>(out_.size());
  }

 private:
  matrix_d padded_;
  matrix_d coefficients_;
  const dct2* transform_ = nullptr;
  double scale_ = 10.0;
  const bpe* model_ = nullptr;
  std::vector<token_id> base_, out_;
};

/// The symbols of every window (the tokenizer's own dct2 and rounding, no alphabet), in episode then window order,
/// with their range: what the tokenizer's quantizer fit and codec fit see for these windows.
/// @throws invalid_input if a rounded coefficient is beyond int32 (as scale_round::quantize)
template <class = void>
[[nodiscard]] std::vector<std::vector<symbol>> window_symbols(const dataset<double>& normalized,
                                                              const episode_windows& windows, const dct2& transform,
                                                              double scale, unsigned threads, symbol_range& range) {
  std::vector<std::pair<std::size_t, window>> all;
  for (std::size_t e = 0; e < normalized.size(); ++e)
    for (const window w : windows[e]) all.emplace_back(e, w);
  std::vector<std::vector<symbol>> out(all.size());
  const scale_round round(scale, out_of_range::unchecked);
  parallel_for(all.size(), threads, [&](std::size_t j) {
    const matrix_i s = round.quantize(transform.forward(extract_window<double>(normalized[all[j].first], all[j].second)));
    out[j].assign(s.data(), s.data() + s.size());
  });
  symbol lo = std::numeric_limits<symbol>::max(), hi = std::numeric_limits<symbol>::min();
  for (const auto& s : out)
    for (const symbol v : s) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  range = symbol_range{lo, hi};
  return out;
}

/// The count model for a set of windows: a BPE with `settings`, fitted on the windows' symbols with their range as
/// the alphabet — the codec the tokenizer fits on those windows (the same data, the same deterministic training).
/// @throws invalid_input like bpe::fit (an alphabet wider than the vocabulary)
template <class = void>
[[nodiscard]] bpe fit_count_model(const dataset<double>& normalized, const episode_windows& windows,
                                  const dct2& transform, double scale, const bpe::options& settings,
                                  unsigned threads) {
  symbol_range range{};
  const auto sequences = window_symbols(normalized, windows, transform, scale, threads, range);
  bpe model(settings);
  model.fit(sequences, codec_fit_context{normalized.front().cols(), range, threads});
  return model;
}

/// The mean token count under `model` of every window of `length` rows that fits inside an episode (stride 1; a
/// shorter episode gives its one padded window). With FAST's BPE, FAST's mean: the token target.
template <class = void>
[[nodiscard]] double mean_fixed_tokens(const dataset<double>& normalized, index length, const dct2& transform,
                                       double scale, const bpe& model, unsigned threads) {
  std::vector<std::int64_t> sums(normalized.size()), counts(normalized.size());
  const fixed_chunker calibration(length, 1);
  parallel_for(normalized.size(), threads, [&](std::size_t e) {
    thread_local token_window_counter<> counter;
    const auto ws = calibration.windows(normalized[e].rows());
    counter.reset(normalized[e], ws.back().start + length, transform, scale, model);
    for (const window w : ws) sums[e] += counter.tokens(w.start, w.length);
    counts[e] = static_cast<std::int64_t>(ws.size());
  });
  std::int64_t sum = 0, n = 0;
  for (std::size_t e = 0; e < normalized.size(); ++e) {
    sum += sums[e];
    n += counts[e];
  }
  return static_cast<double>(sum) / static_cast<double>(n);
}

/// The length of the window at one start whose token count is closest to `target`, by Stable-FAST's rules on
/// tokens(h): a crossing h (tokens(h − 1) < T ≤ tokens(h), tokens(0) = 0) is found from the guess `h0` — down from
/// it while the shorter window still reaches T, or up from it until a window reaches T — and then H = h if
/// |tokens(h) − T| < |tokens(h − 1) − T| (strict: a tie keeps h − 1, the shorter chunk; never an empty chunk),
/// else h − 1; max_length when no window up to max_length rows reaches T. Where tokens grow with h (the common
/// case) there is one crossing and this is Algorithm 1's first one, whatever the guess; where a merge makes them
/// dip, the crossing next to the guess is taken. `tokens(h)` is asked at most once per h.
/// `crossing` receives h (max_length when there is none), the next start's guess.
template <class Tokens>
[[nodiscard]] index token_targeted_length(double target, index max_length, index h0, Tokens&& tokens,
                                          index& crossing) {
  h0 = std::clamp<index>(h0, 1, max_length);
  const auto reaches = [&](index h) { return static_cast<double>(tokens(h)) >= target; };
  index h = h0;  // the crossing: reaches(h) and (h == 1 or !reaches(h − 1))
  if (reaches(h)) {
    while (h > 1 && reaches(h - 1)) --h;
  } else {
    do {
      if (h == max_length) {  // the target is out of reach within max_length rows
        crossing = max_length;
        return max_length;
      }
      ++h;
    } while (!reaches(h));
  }
  crossing = h;
  const double current = static_cast<double>(tokens(h));
  const double previous = h > 1 ? static_cast<double>(tokens(h - 1)) : 0.0;
  return std::abs(current - target) < std::abs(previous - target) ? h : std::max<index>(h - 1, 1);
}

/// token_targeted_length start by start over one episode: each start guesses the previous start's crossing h
/// (neighbouring windows are alike, so usually two or three lengths are encoded per start; the first start guesses
/// `first_guess`) and encodes each of its lengths at most once. Deterministic: a start's length depends on the
/// episode and the starts asked before it alone. One per thread: the buffers are reused across episodes. (A template
/// for the same reason as token_window_counter.)
template <class = void>
class token_length_search {
 public:
  /// Prepares the episode; windows may reach `rows` rows (past its end: copies of the last row).
  void reset(const Eigen::Ref<const matrix_d>& episode, index rows, double target, index max_length,
             index first_guess, const dct2& transform, double scale, const bpe& model) {
    counter_.reset(episode, rows, transform, scale, model);
    target_ = target;
    max_length_ = max_length;
    guess_ = first_guess;
  }

  /// The length of the window at start t (t + max_length ≤ the rows given to reset).
  [[nodiscard]] index length_at(index t) {
    known_.assign(static_cast<std::size_t>(max_length_ + 1), -1);  // tokens(h) at this start; -1: not yet encoded
    const auto tokens = [&](index h) {
      index& k = known_[static_cast<std::size_t>(h)];
      if (k < 0) k = counter_.tokens(t, h);
      return k;
    };
    return token_targeted_length(target_, max_length_, guess_, tokens, guess_);
  }

 private:
  token_window_counter<> counter_;
  std::vector<index> known_;
  double target_ = 0.0;
  index max_length_ = 1;
  index guess_ = 1;
};

/// The window at every start of one episode (token_length_search).
template <class Tag = void>
[[nodiscard]] std::vector<window> token_targeted_windows(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& episode,
                                                         const std::vector<index>& starts, double target,
                                                         index max_length, index first_guess, const dct2& transform,
                                                         double scale, const bpe& model) {
  thread_local token_length_search<> search;
  search.reset(episode, starts.back() + max_length, target, max_length, first_guess, transform, scale, model);
  std::vector<window> out;
  out.reserve(starts.size());
  for (const index t : starts) out.push_back({t, search.length_at(t)});
  return out;
}

/// The consecutive tiles of one episode, as a runtime cuts it: from t = 0, the tile at t has the length
/// token_length_search finds there, and the next tile starts where it ends.
template <class Tag = void>
[[nodiscard]] std::vector<window> token_targeted_tiles(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& episode,
                                                       double target, index max_length, index first_guess,
                                                       const dct2& transform, double scale, const bpe& model) {
  thread_local token_length_search<> search;
  const index n = episode.rows();
  search.reset(episode, n - 1 + max_length, target, max_length, first_guess, transform, scale, model);
  std::vector<window> out;
  for (index t = 0; t < n;) {
    const index h = search.length_at(t);
    out.push_back({t, h});
    t += h;
  }
  return out;
}

}  // namespace acttok::detail
