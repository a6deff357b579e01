// SPDX-License-Identifier: Apache-2.0
// acttok: decoding model logits over action bins (argmax, and the logit-weighted expectation of bin values).
#pragma once

#include "acttok/codec/direct.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/uniform_bins.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string_view>
#include <vector>

namespace acttok {

/// The value each logit column stands for, in symbol order: column j is symbol alphabet().lo + j, valued
/// `q.value_of(symbol)`. For OpenVLA's bins that is 256 columns (symbols 1..256), the last two sharing the last
/// center, exactly like the reference's decode.
template <class = void>
[[nodiscard]] inline std::vector<double> bin_values(const uniform_bins& q) {
  const symbol_range a = *q.alphabet();
  std::vector<double> v;
  v.reserve(static_cast<std::size_t>(a.size()));
  for (symbol s = a.lo; s <= a.hi; ++s) v.push_back(q.value_of(s));
  return v;
}

/// The value each logit column stands for when the columns are the codec's action ids in ascending id order
/// (a slice `logits[:, first_id:last_id+1]` of a language model's output): column j is token first_id() + j.
/// With OpenVLA's from-the-end ids this is the reverse of the symbol order.
/// @throws invalid_input  if the codec is unfitted or its alphabet differs from the quantizer's
template <class = void>
[[nodiscard]] inline std::vector<double> bin_values(const uniform_bins& q, const direct& codec) {
  constexpr std::string_view where = "bin_values";
  if (!codec.alphabet()) detail::raise<invalid_input>(where, ": the direct codec is not fitted (no alphabet)");
  const symbol_range qa = *q.alphabet();
  const symbol_range ca = *codec.alphabet();
  if (!(qa == ca))
    detail::raise<invalid_input>(where, ": codec alphabet [", ca.lo, ", ", ca.hi, "] differs from the bins' [", qa.lo,
                                 ", ", qa.hi, "]");
  std::vector<token_id> ids;
  for (std::int64_t id = codec.first_id(); id <= codec.last_id(); ++id) ids.push_back(static_cast<token_id>(id));
  const std::vector<symbol> symbols = codec.decode(ids);
  std::vector<double> v;
  v.reserve(symbols.size());
  for (const symbol s : symbols) v.push_back(q.value_of(s));
  return v;
}

namespace detail {

template <Real S>
void check_logits(std::string_view where, const Eigen::Ref<const matrix<S>>& logits) {
  if (logits.cols() == 0) raise<invalid_input>(where, ": logits have 0 columns; need one per bin");
  if (const auto at = first_non_finite(logits))
    raise<invalid_input>(where, ": logit ", logits(at->first, at->second), " at position ", at->first, ", bin ",
                         at->second, " is not finite");
}

template <Real S>
[[nodiscard]] std::vector<index> logit_argmax_impl(const Eigen::Ref<const matrix<S>>& logits) {
  check_logits<S>("logit_argmax", logits);
  std::vector<index> out(static_cast<std::size_t>(logits.rows()));
  for (index r = 0; r < logits.rows(); ++r) {
    index best = 0;
    for (index c = 1; c < logits.cols(); ++c)
      if (logits(r, c) > logits(r, best)) best = c;  // strict: ties go to the lowest column
    out[static_cast<std::size_t>(r)] = best;
  }
  return out;
}

template <Real S>
[[nodiscard]] std::vector<double> logit_expectation_impl(const Eigen::Ref<const matrix<S>>& logits,
                                                         std::span<const double> values, double temperature) {
  constexpr std::string_view where = "logit_expectation";
  if (!(temperature > 0.0) || !std::isfinite(temperature))
    raise<invalid_input>(where, ": temperature ", temperature, " must be finite and > 0");
  if (static_cast<index>(values.size()) != logits.cols())
    raise<invalid_input>(where, ": logits have ", logits.cols(), " columns but there are ", values.size(),
                         " bin values; need one column per bin");
  check_logits<S>(where, logits);
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      raise<invalid_input>(where, ": bin value ", values[i], " at bin ", i, " is not finite");
  std::vector<double> out(static_cast<std::size_t>(logits.rows()));
  for (index r = 0; r < logits.rows(); ++r) {
    // Stable softmax: shift by the row maximum so the largest exponent is exp(0) = 1 (no overflow, and the
    // denominator is >= 1, so no division by an underflowed 0).
    double top = static_cast<double>(logits(r, 0));
    for (index c = 1; c < logits.cols(); ++c) top = std::max(top, static_cast<double>(logits(r, c)));
    double z = 0.0;
    double acc = 0.0;
    for (index c = 0; c < logits.cols(); ++c) {
      const double w = std::exp((static_cast<double>(logits(r, c)) - top) / temperature);
      z += w;
      acc += w * values[static_cast<std::size_t>(c)];
    }
    out[static_cast<std::size_t>(r)] = acc / z;
    if (!std::isfinite(out[static_cast<std::size_t>(r)])) [[unlikely]] {
      // Bin values near ±DBL_MAX overflow the weighted sum although the mean of finite values is finite: redo it
      // on values scaled into [-1, 1], kept inside the values' range (a mean cannot leave it), then scale back.
      const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      const double scale = std::max(std::abs(*lo), std::abs(*hi));
      double scaled = 0.0;
      for (index c = 0; c < logits.cols(); ++c)
        scaled += std::exp((static_cast<double>(logits(r, c)) - top) / temperature) *
                  (values[static_cast<std::size_t>(c)] / scale);
      out[static_cast<std::size_t>(r)] = std::clamp(std::clamp(scaled / z, *lo / scale, *hi / scale) * scale, *lo, *hi);
    }
  }
  return out;
}

}  // namespace detail

/// Argmax decoding: for each position (row of `logits`, P×B over B bins), the column with the largest logit
/// (ties to the lowest column). Map columns back with the alphabet (symbol = lo + column) or the codec's ids.
/// @throws invalid_input  if `logits` has no column or a non-finite logit
template <class Tag = void>
[[nodiscard]] inline std::vector<index> logit_argmax(const Eigen::Ref<const lazy_t<Tag, matrix_f>>& logits) {
  return detail::logit_argmax_impl<float>(logits);
}
template <class Tag = void>
[[nodiscard]] inline std::vector<index> logit_argmax(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& logits) {
  return detail::logit_argmax_impl<double>(logits);
}

/// Logit-weighted expectation (LWE): for each position (row of `logits`, P×B), Σ_j softmax(z / T)_j · values[j],
/// where values[j] is the value of bin column j (see `bin_values`). T = 1 is the paper's head; T → 0 approaches
/// argmax decoding, large T the mean of all bin values. Computed in double with a max-shifted softmax.
/// @returns  P values, one per position (row-major positions of the chunk, as the codec flattens them)
/// @throws invalid_input  if the column count differs from `values.size()`, a logit or value is not finite, or
///                        the temperature is not a finite positive number
/// @see the continuous action heads paper, §3.2.3 (Logit-Weighted Expectation head)
template <class Tag = void>
[[nodiscard]] inline std::vector<double> logit_expectation(const Eigen::Ref<const lazy_t<Tag, matrix_f>>& logits,
                                                           std::span<const double> values, double temperature = 1.0) {
  return detail::logit_expectation_impl<float>(logits, values, temperature);
}
template <class Tag = void>
[[nodiscard]] inline std::vector<double> logit_expectation(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& logits,
                                                           std::span<const double> values, double temperature = 1.0) {
  return detail::logit_expectation_impl<double>(logits, values, temperature);
}

}  // namespace acttok
