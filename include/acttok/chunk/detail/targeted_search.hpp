// SPDX-License-Identifier: Apache-2.0
// acttok: Algorithm 1 of Stable-FAST per start: the literal reference and the fast path on the window counter.
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/chunk/detail/dct_window_counter.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace acttok::detail {

/// Checks that an episode handed to the chunker is non-empty and finite (the tokenizer checks raw data, but the
/// chunker is public on its own). `which` names the episode within a dataset.
template <class Tag = void>
inline void check_targeted_episode(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& episode, const char* where,
                                   std::optional<std::size_t> which = std::nullopt) {
  const std::string name = which ? concat("episode ", *which) : std::string("episode");
  if (episode.rows() < 1 || episode.cols() < 1)
    raise<invalid_input>(where, ": ", name, " is ", episode.rows(), "x", episode.cols(),
                         ", expected at least 1 step and 1 dimension");
  if (const auto at = first_non_finite(episode)) [[unlikely]]
    raise<invalid_input>(where, ": ", name, " row ", at->first, " dim ", at->second, " is ",
                         episode(at->first, at->second), ", expected a finite value");
}

/// Algorithm 1 Part II for one start, given the complexity of the window [t, t + h) as `count(h)`. `bound(h)` is
/// an upper bound on count(h) (never below it); when it is below C the length is skipped without counting, and
/// count(h − 1) is computed later only if h turns out to be the first length to reach C.
template <class Count, class Bound>
[[nodiscard]] index targeted_length(double target, index max_length, Count&& count, Bound&& bound) {
  index previous = 0;  // complexity(0) = 0, Algorithm 1 line 17
  bool previous_known = true;
  for (index h = 1; h <= max_length; ++h) {
    if (static_cast<double>(bound(h)) < target) {
      previous_known = false;  // complexity(h) < C for certain; its value matters only if h + 1 reaches C
      continue;
    }
    const index current = count(h);
    if (static_cast<double>(current) >= target) {
      if (!previous_known) previous = count(h - 1);  // h >= 2 here: h = 1 always has previous_known
      // Strict <: on a tie, H − 1 (the shorter chunk) wins, Algorithm 1 line 29. Never an empty chunk.
      const bool keep = std::abs(static_cast<double>(current) - target) < std::abs(static_cast<double>(previous) - target);
      return keep ? h : std::max<index>(h - 1, 1);
    }
    previous = current;
    previous_known = true;
  }
  return max_length;  // the target is out of reach within max_length rows: the documented cap
}

/// The literal Algorithm 1 Part II, kept as the reference the fast path is tested and benchmarked against: for
/// every start, extract the window of every H = 1, 2, … (padded) and recount its complexity with `measure`.
/// `k` is the complexity_targeted_chunker (its starts, target and max_length; a template parameter because this
/// header comes before the chunker's).
/// @throws invalid_input like complexity_targeted_chunker::windows
template <class Chunker, class F>
[[nodiscard]] std::vector<window> naive_targeted_windows(const Chunker& k,
                                                         const Eigen::Ref<const matrix_d>& episode,
                                                         const F& measure) {
  constexpr const char* where = "complexity_targeted_chunker::windows";
  if (!k.target())
    raise<invalid_input>(where, ": no target complexity (call fit, as the tokenizer does, or give options.target)");
  check_targeted_episode(episode, where);
  const double target = *k.target();
  std::vector<window> out;
  for (const index t : k.starts(episode.rows())) {
    const auto count = [&](index h) {
      const matrix_d chunk = extract_window<double>(episode, {t, h});
      return static_cast<index>(measure(chunk));
    };
    const auto no_bound = [](index) { return std::numeric_limits<index>::max(); };  // never skip a length
    out.push_back({t, targeted_length(target, k.max_length(), count, no_bound)});
  }
  return out;
}

/// The literal Algorithm 1 Part I, summed: the total complexity and the number of the chunks of the initial length
/// at every valid start (exact integers, so sums over parts of a dataset add up to the whole's).
template <class F>
[[nodiscard]] std::pair<std::int64_t, std::int64_t> naive_targeted_calibration_sum(
    index initial_length, const dataset<double>& normalized, const F& measure) {
  std::int64_t sum = 0, n = 0;
  const fixed_chunker calibration(initial_length, 1);
  for (const auto& episode : normalized)
    for (const window w : calibration.windows(episode.rows())) {
      sum += static_cast<std::int64_t>(measure(extract_window<double>(episode, w)));
      ++n;
    }
  return {sum, n};
}

/// The literal Algorithm 1 Part I: mean complexity over the chunks of the initial length at every valid start.
template <class F>
[[nodiscard]] double naive_targeted_calibration(index initial_length, const dataset<double>& normalized,
                                                const F& measure) {
  const auto [sum, n] = naive_targeted_calibration_sum(initial_length, normalized, measure);
  return static_cast<double>(sum) / static_cast<double>(n);
}

/// A measure that exposes the tokenizer's dct2 transform and scale_round quantizer (the tokenizer's
/// complexity_measure), which the fast path needs to bound and count coefficients itself.
template <class F>
concept dct_round_measure = requires(const F& f, const Eigen::Map<const matrix_d>& view) {
  { f.transform() } -> std::convertible_to<const dct2&>;
  { f.quantizer() } -> std::convertible_to<const scale_round&>;
  { f(view) } -> std::convertible_to<index>;
};

/// The fast path: identical windows to naive_targeted_windows for a dct2 (full) + scale_round measure.
/// 1. Per start, the longest prefix of lengths that provably stays below C is found with a few calls to the
///    monotone energy bound (`upper_bound`), searching from the previous start's (neighbours are alike).
/// 2. Level-synchronous growth: the starts are bucketed by the length they are to try next; for H = 1, 2, …, all
///    starts at H are counted together (`count_batch`, one wide product per block of coefficient rows). A start
///    proven below C moves to H + 1 with its count's bracket [lo, hi] (the exact value of count(H) matters only
///    if H + 1 is the first length to reach C); a start that reaches C has its exact count.
/// 3. The tie rule `|count(H) − C| < |count(H − 1) − C|` is monotone in count(H − 1) (rounding is monotone), so the
///    bracket of count(H − 1) decides it unless the bracket straddles the switch; only then is count(H − 1)
///    measured. A window count_batch cannot decide (rounding boundary) is measured too.
/// `k` as in naive_targeted_windows.
template <class Chunker, class F>
[[nodiscard]] std::vector<window> fast_targeted_windows(const Chunker& k,
                                                        const Eigen::Ref<const matrix_d>& episode, const F& measure) {
  const auto starts = k.starts(episode.rows());
  const double target = *k.target();
  const index longest = k.max_length();
  // The counter and the scratch live on in the thread, so that short episodes do not pay for allocations.
  thread_local dct_window_counter counter;
  counter.reset(episode, starts.back() + longest, measure.quantizer().scale());
  const std::size_t n = starts.size();
  std::vector<window> out(n);
  thread_local std::vector<index> prev_lo, prev_hi;  // bracket of count(H − 1) for the length H a start tries next
  prev_lo.assign(n, 0);
  prev_hi.assign(n, 0);
  thread_local std::vector<std::vector<index>> bucket;  // by next length, start positions
  if (bucket.size() < static_cast<std::size_t>(longest + 1)) bucket.resize(static_cast<std::size_t>(longest + 1));
  for (index h = 0; h <= longest; ++h) bucket[static_cast<std::size_t>(h)].clear();  // longer ones are never read
  // A window of h rows has at most h·D non-zero symbols: every h ≤ certain is below C without a look.
  const index d = episode.cols();
  const index certain = std::min(longest, static_cast<index>(std::ceil(target / static_cast<double>(d))) - 1);
  index skip = 0;  // every length ≤ skip provably stays below C (0: none)
  index first_length = longest + 1, pending = 0;  // the shortest length in a bucket; starts in buckets
  for (std::size_t i = 0; i < n; ++i) {
    const index t = starts[i];
    out[i].start = t;
    index bound = 0;
    const auto below = [&](index h) {
      if (h <= certain) {
        bound = h * d;
        return true;
      }
      const index b = counter.upper_bound(t, h, static_cast<index>(std::ceil(target)));
      if (static_cast<double>(b) >= target) return false;
      bound = b;
      return true;
    };
    skip = std::clamp(skip, certain, longest);
    if (below(skip)) {
      while (skip < longest && below(skip + 1)) ++skip;
    } else {
      do --skip;
      while (!below(skip));
    }
    if (skip == longest) {  // C is out of reach within max_length rows: the documented cap
      out[i].length = longest;
      continue;
    }
    if (skip > 0) prev_hi[i] = bound;  // the last length `below` proved is `skip`
    bucket[static_cast<std::size_t>(skip + 1)].push_back(static_cast<index>(i));
    first_length = std::min(first_length, skip + 1);
    ++pending;
  }

  // The starts of one length are counted together (count_batch takes them a lane-full at a time).
  thread_local std::vector<index> ts;
  thread_local std::vector<dct_window_counter::batch_count> counts;
  // Starts that reached C at h whose tie rule needs count(h − 1) exactly: (position, count(h)), counted together.
  thread_local std::vector<std::pair<index, index>> recount;
  // Strict <: on a tie, H − 1 (the shorter chunk) wins, Algorithm 1 line 29 (as targeted_length).
  const auto keep_longer = [target](index current, index previous) {
    return std::abs(static_cast<double>(current) - target) < std::abs(static_cast<double>(previous) - target);
  };
  for (index h = first_length; pending > 0; ++h) {  // a start leaves the buckets once its length is known
    const std::vector<index>& here = bucket[static_cast<std::size_t>(h)];
    pending -= static_cast<index>(here.size());
    recount.clear();
    ts.clear();
    for (const index i : here) ts.push_back(starts[static_cast<std::size_t>(i)]);
    counts.assign(ts.size(), {});
    counter.count_batch(h, ts, target, counts);
    for (std::size_t j = 0; j < here.size(); ++j) {
      const auto i = static_cast<std::size_t>(here[j]);
      auto c = counts[j];
      if (c.unsure) c.lo = c.hi = static_cast<index>(measure(counter.view(ts[j], h)));
      if (static_cast<double>(c.hi) < target) {  // below C for certain
        if (h == longest) {
          out[i].length = longest;
        } else {
          prev_lo[i] = c.lo;
          prev_hi[i] = c.hi;
          bucket[static_cast<std::size_t>(h + 1)].push_back(static_cast<index>(i));
          ++pending;
        }
        continue;
      }
      ACTTOK_ASSERT(c.lo == c.hi);  // count_batch goes on until a window is below C or exact
      if (keep_longer(c.lo, prev_hi[i])) out[i].length = h;                             // for every count(H − 1) ≤ hi
      else if (!keep_longer(c.lo, prev_lo[i])) out[i].length = std::max<index>(h - 1, 1);  // for every one ≥ lo
      else recount.emplace_back(static_cast<index>(i), c.lo);  // h ≥ 2: count(0) is exact
    }
    // The straddling brackets: count(h − 1) exactly, all such starts at once (target 0: every count exact or unsure).
    if (recount.empty()) continue;  // always at h = 1
    ts.clear();
    for (const auto& r : recount) ts.push_back(starts[static_cast<std::size_t>(r.first)]);
    counts.assign(ts.size(), {});
    counter.count_batch(h - 1, ts, 0.0, counts);
    for (std::size_t j = 0; j < recount.size(); ++j) {
      const auto [i, current] = recount[j];
      const auto& c = counts[j];
      const index previous = c.unsure ? static_cast<index>(measure(counter.view(ts[j], h - 1))) : c.lo;
      out[static_cast<std::size_t>(i)].length = keep_longer(current, previous) ? h : h - 1;
    }
  }
  return out;
}

}  // namespace acttok::detail
