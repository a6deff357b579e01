// SPDX-License-Identifier: Apache-2.0
// acttok: token-length statistics (mean, spread, percentiles, histogram) and compression ratio.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

namespace acttok {

/// The q-th percentile of `values` with NumPy's default rule (`np.percentile(x, q)`, method "linear"): sort, take
/// the fractional rank h = (n − 1)·q/100, and interpolate linearly between the order statistics at ⌊h⌋ and ⌈h⌉.
/// @param values  n ≥ 1 finite values, in any order (copied and sorted)
/// @param q       percentile in [0, 100]
/// @throws invalid_input  if `values` is empty or has NaN/Inf (naming the index), or q is outside [0, 100]
/// @see numpy.percentile, method='linear' (Hyndman & Fan 1996, definition 7)
template <class = void>
[[nodiscard]] inline double percentile(std::span<const double> values, double q) {
  if (values.empty()) detail::raise<invalid_input>("acttok::percentile: no values given");
  if (!(q >= 0.0 && q <= 100.0)) detail::raise<invalid_input>("acttok::percentile: q = ", q, " is outside [0, 100]");
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      detail::raise<invalid_input>("acttok::percentile: value ", i, " is ", values[i], "; values must be finite");
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  // NumPy's exact arithmetic (numpy/lib/function_base.py, _quantile and _lerp), so results match it bit for bit:
  // h = (n − 1)·(q/100), γ = h − ⌊h⌋, and a + (b − a)·γ for γ < 0.5 but b − (b − a)·(1 − γ) for γ ≥ 0.5.
  const double h = static_cast<double>(sorted.size() - 1) * (q / 100.0);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double gamma = h - static_cast<double>(lo);
  const double a = sorted[lo];
  const double b = sorted[hi];
  return gamma >= 0.5 ? b - (b - a) * (1.0 - gamma) : a + (b - a) * gamma;
}

/// Statistics of token-sequence lengths (or any non-negative integer counts).
struct length_stats {
  std::size_t count = 0;  ///< number of sequences
  double mean = 0.0;      ///< mean length
  double stddev = 0.0;    ///< population standard deviation (divide by n, numpy's default ddof = 0)
  std::int64_t min = 0;   ///< shortest length
  std::int64_t max = 0;   ///< longest length
  double p5 = 0.0;        ///< 5th percentile, NumPy linear rule (see `percentile`)
  double p50 = 0.0;       ///< median, NumPy linear rule
  double p95 = 0.0;       ///< 95th percentile, NumPy linear rule
  /// histogram[i] = number of sequences of length min + i, for i in [0, max − min] (integer bins of width 1).
  std::vector<std::size_t> histogram;
};

/// Largest max − min + 1 a length histogram may span (guards against absurd inputs allocating gigabytes).
inline constexpr std::int64_t max_histogram_bins = std::int64_t{1} << 24;

/// Token-length statistics of `lengths`.
/// @param lengths  n ≥ 1 non-negative counts
/// @throws invalid_input  if `lengths` is empty, has a negative entry (naming its index), or spans more than
///                        max_histogram_bins distinct values
template <class = void>
[[nodiscard]] inline length_stats token_length_stats(std::span<const std::int64_t> lengths) {
  constexpr const char* where = "acttok::token_length_stats";
  if (lengths.empty()) detail::raise<invalid_input>(where, ": no lengths given");
  length_stats s;
  s.count = lengths.size();
  s.min = lengths[0];
  s.max = lengths[0];
  double sum = 0.0;
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    if (lengths[i] < 0) detail::raise<invalid_input>(where, ": length ", i, " is ", lengths[i], ", expected >= 0");
    s.min = std::min(s.min, lengths[i]);
    s.max = std::max(s.max, lengths[i]);
    sum += static_cast<double>(lengths[i]);
  }
  const auto n = static_cast<double>(s.count);
  s.mean = sum / n;
  double ss = 0.0;  // two-pass variance: exact enough for integers, no cancellation
  for (const auto v : lengths) ss += (static_cast<double>(v) - s.mean) * (static_cast<double>(v) - s.mean);
  s.stddev = std::sqrt(ss / n);
  std::vector<double> as_double(lengths.begin(), lengths.end());
  s.p5 = percentile(as_double, 5.0);
  s.p50 = percentile(as_double, 50.0);
  s.p95 = percentile(as_double, 95.0);
  if (s.max - s.min >= max_histogram_bins)
    detail::raise<invalid_input>(where, ": lengths span [", s.min, ", ", s.max, "], more than ", max_histogram_bins,
                                 " histogram bins");
  s.histogram.assign(static_cast<std::size_t>(s.max - s.min + 1), 0);
  for (const auto v : lengths) ++s.histogram[static_cast<std::size_t>(v - s.min)];
  return s;
}

/// Token-length statistics of encoded sequences (their sizes).
/// @throws invalid_input  if `codes` is empty
template <class T>
[[nodiscard]] length_stats token_length_stats(const std::vector<std::vector<T>>& codes) {
  std::vector<std::int64_t> lengths;
  lengths.reserve(codes.size());
  for (const auto& c : codes) lengths.push_back(static_cast<std::int64_t>(c.size()));
  return token_length_stats(std::span<const std::int64_t>(lengths));
}

/// Compression ratio: input symbols or scalar values per output token (FAST reports scalar action values in per
/// token out; > 1 means compression).
/// @param values_in   count of input values (e.g. H·D per chunk, summed)
/// @param tokens_out  count of tokens produced
/// @throws invalid_input  if tokens_out is 0 (the ratio is undefined)
template <class = void>
[[nodiscard]] inline double compression_ratio(std::size_t values_in, std::size_t tokens_out) {
  if (tokens_out == 0)
    detail::raise<invalid_input>("acttok::compression_ratio: tokens_out is 0 (values_in = ", values_in,
                                 "); the ratio needs at least one token");
  return static_cast<double>(values_in) / static_cast<double>(tokens_out);
}

/// Compression ratio of chunks and their codes: Σ H_i·D over Σ |code_i|.
/// @throws invalid_input  if the counts differ, or the codes hold no tokens at all
template <class T>
[[nodiscard]] double compression_ratio(std::span<const matrix_d> chunks, const std::vector<std::vector<T>>& codes) {
  if (chunks.size() != codes.size())
    detail::raise<invalid_input>("acttok::compression_ratio: ", chunks.size(), " chunks but ", codes.size(),
                                 " codes; expected one code per chunk");
  std::size_t values = 0;
  std::size_t tokens = 0;
  for (const auto& c : chunks) values += static_cast<std::size_t>(c.size());
  for (const auto& c : codes) tokens += c.size();
  return compression_ratio(values, tokens);
}

}  // namespace acttok
