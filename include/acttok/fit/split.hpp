// SPDX-License-Identifier: Apache-2.0
// acttok: tokenizer::fit split into passes that map over parts of the data and merges, for any engine
// (Ray, Dask, Spark, MPI, a job queue): the finished tokenizer is byte-identical to fit on all the data.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/tokenizer.hpp"

#include <algorithm>
#include <concepts>
#include <cstdint>
#include <map>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok::split_fit {

/// The tokenizers the split fit covers: a quantile normalizer, a chunker that cuts by length (fixed_chunker) or
/// one whose calibration sums exactly over parts (complexity_targeted_chunker, Stable-FAST's), a quantizer whose
/// part fits merge (merge_fit), and a codec fitted from the quantizer's alphabet (direct) or from counted
/// sequences (bpe's fit_counts).
template <class Tok>
concept splittable = std::same_as<typename Tok::normalizer_type, quantile_normalizer> &&
                     (requires(const typename Tok::chunker_type k, typename Tok::quantizer_type q) {
                        { k.windows(index{}) } -> std::same_as<std::vector<window>>;
                        q.merge_fit(q);
                      } ||
                      requires(typename Tok::chunker_type k, typename Tok::quantizer_type q) {
                        typename Tok::chunker_type::calibration;
                        k.assign_calibration(typename Tok::chunker_type::calibration{});
                        q.merge_fit(q);
                      });

/// Whether the tokenizer's chunker calibrates on the data (then pass 2b runs).
template <class Tok>
inline constexpr bool calibrates_chunker = requires { typename Tok::chunker_type::calibration; };

/// Pass 1: the number of steps and D. Merge by adding.
struct step_count {
  index dims = 0;
  std::uint64_t steps = 0;
};

/// Pass 2: for each quantile the normalizer reads, per dimension, the values of the part that can be its two
/// order statistics (ranks i and i + 1 of all n steps): the i + 2 smallest, or the n − i largest when fewer,
/// sorted ascending. Merging keeps as many of the union; the finish reads the ranks, so no approximation.
struct quantile_tails {
  struct side {
    bool from_top = false;  ///< values are the largest `keep` (else the smallest)
    std::size_t keep = 0;
    std::vector<std::vector<double>> values;  ///< per dimension, ascending, at most `keep`
  };
  std::uint64_t steps = 0;  ///< n, all the data's steps
  side lower, upper;
};

/// Pass 4: each distinct chunk's symbols with its count (bpe); empty for codecs fitted from the alphabet alone.
using sequence_counts = std::map<std::vector<symbol>, std::uint64_t>;

/// Pass 1 over a part whose first episode has index `first_episode` in the whole dataset (errors name that index).
/// @throws invalid_input on an empty part, an empty episode, mismatched D or a non-finite value
template <class = void>
inline step_count count_steps(const dataset<double>& part, std::size_t first_episode = 0) {
  constexpr std::string_view where = "split_fit::count_steps";
  if (part.empty()) detail::raise<invalid_input>(where, ": the part has no episodes, expected at least 1");
  step_count out{part.front().cols(), 0};
  for (std::size_t e = 0; e < part.size(); ++e) {
    const auto& ep = part[e];
    const std::size_t name = first_episode + e;
    if (ep.rows() == 0) detail::raise<invalid_input>(where, ": episode ", name, " has 0 steps, expected at least 1");
    if (ep.cols() != out.dims || out.dims == 0)
      detail::raise<invalid_input>(where, ": episode ", name, " has ", ep.cols(), " dimensions, expected ", out.dims,
                                   " (the first episode's, at least 1)");
    if (const auto at = detail::first_non_finite(ep))
      detail::raise<invalid_input>(where, ": episode ", name, " step ", at->first, " dim ", at->second, " is ",
                                   ep(at->first, at->second), ", expected a finite value");
    out.steps += static_cast<std::uint64_t>(ep.rows());
  }
  return out;
}

/// @throws invalid_input if the parts' D differ
template <class = void>
inline step_count merge(step_count a, const step_count& b) {
  if (a.steps == 0) return b;
  if (b.steps != 0 && a.dims != b.dims)
    detail::raise<invalid_input>("split_fit::merge: a part has ", b.dims, " dimensions, expected ", a.dims,
                                 " (the other parts')");
  a.steps += b.steps;
  return a;
}

namespace parts {
template <class = void>
inline quantile_tails::side plan_side(std::uint64_t n, double q, index dims) {
  const std::size_t i = quantile_normalizer::lower_rank(n, q);
  const std::size_t bottom = std::min<std::size_t>(i + 2, n), top = n - i;
  return {top < bottom, std::min(top, bottom), std::vector<std::vector<double>>(static_cast<std::size_t>(dims))};
}
// Keeps the `keep` smallest (or largest) of v, ascending.
template <class = void>
inline void keep_tail(std::vector<double>& v, const quantile_tails::side& s) {
  if (v.size() > s.keep) {
    if (s.from_top) {
      std::nth_element(v.begin(), v.end() - static_cast<std::ptrdiff_t>(s.keep), v.end());
      v.erase(v.begin(), v.end() - static_cast<std::ptrdiff_t>(s.keep));
    } else {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(s.keep), v.end());
      v.resize(s.keep);
    }
  }
  std::sort(v.begin(), v.end());
}
// The order statistic of rank r (of n) from a merged side.
template <class = void>
inline double rank_value(const quantile_tails::side& s, std::size_t c, std::uint64_t n, std::size_t r) {
  const auto& v = s.values[c];
  return s.from_top ? v[r - (n - v.size())] : v[r];
}
template <class = void>
inline double finish_quantile(const quantile_tails::side& s, std::size_t c, std::uint64_t n, double q) {
  const std::size_t i = quantile_normalizer::lower_rank(n, q);
  const double a = rank_value(s, c, n, i);
  if (i + 1 >= n) return a;
  return quantile_normalizer::interpolate(n, q, a, rank_value(s, c, n, i + 1));
}
}  // namespace parts

/// Pass 2 over a part, given the merged pass 1 of all parts.
template <class = void>
inline quantile_tails collect_tails(const quantile_normalizer& blueprint, const step_count& total,
                                    const dataset<double>& part) {
  quantile_tails out{total.steps, parts::plan_side(total.steps, blueprint.config().lower, total.dims),
                     parts::plan_side(total.steps, blueprint.config().upper, total.dims)};
  for (index c = 0; c < total.dims; ++c) {
    std::vector<double> column;
    for (const auto& ep : part)
      for (index r = 0; r < ep.rows(); ++r) column.push_back(ep(r, c));
    for (auto* s : {&out.lower, &out.upper}) {
      auto& v = s->values[static_cast<std::size_t>(c)];
      v = column;
      parts::keep_tail(v, *s);
    }
  }
  return out;
}

template <class = void>
inline quantile_tails merge(quantile_tails a, const quantile_tails& b) {
  for (auto [sa, sb] : {std::pair{&a.lower, &b.lower}, std::pair{&a.upper, &b.upper}})
    for (std::size_t c = 0; c < sa->values.size(); ++c) {
      auto& v = sa->values[c];
      v.insert(v.end(), sb->values[c].begin(), sb->values[c].end());
      parts::keep_tail(v, *sa);
    }
  return a;
}

/// The normalizer fit on all the data gives, from the merged tails of every part.
/// @throws invalid_input if the tails do not hold every part (fewer values than the ranks need)
template <class = void>
inline quantile_normalizer finish_normalizer(const quantile_normalizer& blueprint, const quantile_tails& t) {
  const std::uint64_t n = t.steps;
  for (const auto* s : {&t.lower, &t.upper})
    for (std::size_t c = 0; c < s->values.size(); ++c)
      if (s->values[c].size() != s->keep)
        detail::raise<invalid_input>("split_fit::finish_normalizer: dimension ", c, " holds ", s->values[c].size(),
                                     " values, expected ", s->keep, " (merge every part's tails first)");
  std::vector<double> lo(t.lower.values.size()), hi(lo.size());
  for (std::size_t c = 0; c < lo.size(); ++c) {
    lo[c] = parts::finish_quantile(t.lower, c, n, blueprint.config().lower);
    hi[c] = parts::finish_quantile(t.upper, c, n, blueprint.config().upper);
  }
  quantile_normalizer out(blueprint.config());
  out.assign_quantiles(std::move(lo), std::move(hi));
  return out;
}

/// Pass 2b (chunkers that calibrate, Stable-FAST's): the part's total complexity of its initial-length chunks and
/// their count, exact integers. Merge by adding. Zero for other chunkers and for a given target.
struct chunk_calibration {
  std::int64_t complexity = 0;
  std::int64_t chunks = 0;
};

namespace parts {
// The blueprint with the finished normalizer and its quantizer reset: what tokenizer::fit measures complexity with.
template <splittable Tok>
Tok working(const Tok& blueprint, const quantile_normalizer& n) {
  typename Tok::quantizer_type q = blueprint.quantizer();
  if constexpr (requires { q.reset(); }) q.reset();
  return Tok(n, blueprint.chunker(), blueprint.transform(), std::move(q), blueprint.codec());
}
}  // namespace parts

/// Pass 2b over a part whose first episode has index `first_episode`, given the finished normalizer.
/// @throws invalid_input as the chunker's fit does (naming the episode by its index in the whole dataset)
template <splittable Tok>
chunk_calibration calibrate_chunker(const Tok& blueprint, const quantile_normalizer& n, const dataset<double>& part,
                                    std::size_t first_episode = 0) {
  if constexpr (calibrates_chunker<Tok>) {
    if (blueprint.chunker().target_given()) return {};
    const Tok work = parts::working(blueprint, n);
    dataset<double> normalized;
    normalized.reserve(part.size());
    for (const auto& ep : part) normalized.push_back(n.normalize(ep));
    const auto c = work.chunker().calibrate(normalized, work.measure(), 1, first_episode);
    return {c.complexity, c.chunks};
  } else {
    (void)blueprint, (void)n, (void)part, (void)first_episode;
    return {};
  }
}

template <class = void>
inline chunk_calibration merge(chunk_calibration a, const chunk_calibration& b) {
  a.complexity += b.complexity;
  a.chunks += b.chunks;
  return a;
}

/// The blueprint with the chunker fit on all the data gives, from the merged pass 2b of every part: hand it to
/// passes 3 and 4 and to finish in place of the blueprint. A chunker that does not calibrate is kept as it is.
/// @throws invalid_input as the chunker's fit does (a calibrated complexity of 0)
template <splittable Tok>
Tok finish_chunker(const Tok& blueprint, const chunk_calibration& c) {
  typename Tok::chunker_type k = blueprint.chunker();
  if constexpr (calibrates_chunker<Tok>) k.assign_calibration({c.complexity, c.chunks});
  else (void)c;
  return Tok(blueprint.normalizer(), std::move(k), blueprint.transform(), blueprint.quantizer(), blueprint.codec());
}

namespace parts {
// The transform's coefficients of every window of a part, episode order then window order (as fit).
template <splittable Tok>
std::vector<matrix_d> coefficients(const Tok& blueprint, const quantile_normalizer& n, const dataset<double>& part) {
  const Tok work = working(blueprint, n);
  std::vector<matrix_d> out;
  for (const auto& ep : part) {
    const matrix_d normalized = n.normalize(ep);
    for (const window w : work.chunker().windows(normalized, work.measure()))
      out.push_back(work.transform().forward(extract_window<double>(normalized, w)));
  }
  return out;
}
}  // namespace parts

/// Pass 3: the quantizer fitted on a part (with the finished normalizer). Merge with Q::merge_fit.
template <splittable Tok>
typename Tok::quantizer_type fit_quantizer(const Tok& blueprint, const quantile_normalizer& n,
                                           const dataset<double>& part) {
  typename Tok::quantizer_type q = blueprint.quantizer();
  if constexpr (requires { q.reset(); }) q.reset();
  const auto coeffs = parts::coefficients(blueprint, n, part);
  if constexpr (requires { q.fit(std::span<const matrix_d>(coeffs)); }) q.fit(std::span<const matrix_d>(coeffs));
  return q;
}

/// Pass 4: a part's distinct symbol sequences with their counts (nothing for codecs without fit_counts).
template <splittable Tok>
sequence_counts count_sequences(const Tok& blueprint, const quantile_normalizer& n,
                                const typename Tok::quantizer_type& q, const dataset<double>& part) {
  sequence_counts out;
  if constexpr (requires(typename Tok::codec_type c) { c.fit_counts(out, codec_fit_context{}); }) {
    for (const auto& c : parts::coefficients(blueprint, n, part)) {
      const auto s = q.quantize(c);
      ++out[std::vector<symbol>(s.data(), s.data() + s.size())];
    }
  }
  return out;
}

template <class = void>
inline sequence_counts merge(sequence_counts a, const sequence_counts& b) {
  for (const auto& [seq, k] : b) a[seq] += k;
  return a;
}

/// The tokenizer fit on all the data gives, from the merged statistics of every pass.
template <splittable Tok>
Tok finish(const Tok& blueprint, const quantile_normalizer& n, const typename Tok::quantizer_type& q,
           const sequence_counts& counts, unsigned threads = 0) {
  typename Tok::codec_type codec = blueprint.codec();
  const codec_fit_context ctx{n.dims(), q.alphabet(), threads};
  if constexpr (requires { codec.fit_counts(counts, ctx); })
    codec.fit_counts(counts, ctx);
  else if constexpr (requires { codec.fit(std::vector<std::vector<symbol>>{}, ctx); })
    codec.fit({}, ctx);
  Tok out(n, blueprint.chunker(), blueprint.transform(), q, std::move(codec));
  out.assume_fitted(n.dims());
  return out;
}

// ---- JSON forms, for shipping statistics between processes (doubles round-trip exactly) ----------------------

template <class Tag = void>
inline lazy_t<Tag, json> to_json(const step_count& s) { return {{"dims", s.dims}, {"steps", s.steps}}; }
template <class Tag = void>
inline step_count step_count_from_json(const lazy_t<Tag, json>& j) {
  return {detail::get_field<index>(j, "split_fit::step_count", "dims"),
          detail::get_field<std::uint64_t>(j, "split_fit::step_count", "steps")};
}
template <class Tag = void>
inline lazy_t<Tag, json> to_json(const chunk_calibration& c) {
  return {{"complexity", c.complexity}, {"chunks", c.chunks}};
}
template <class Tag = void>
inline chunk_calibration chunk_calibration_from_json(const lazy_t<Tag, json>& j) {
  return {detail::get_field<std::int64_t>(j, "split_fit::chunk_calibration", "complexity"),
          detail::get_field<std::int64_t>(j, "split_fit::chunk_calibration", "chunks")};
}
template <class Tag = void>
inline lazy_t<Tag, json> to_json(const quantile_tails& t) {
  auto side = [](const quantile_tails::side& s) {
    return json{{"from_top", s.from_top}, {"keep", s.keep}, {"values", s.values}};
  };
  return {{"steps", t.steps}, {"lower", side(t.lower)}, {"upper", side(t.upper)}};
}
template <class Tag = void>
inline quantile_tails quantile_tails_from_json(const lazy_t<Tag, json>& j) {
  constexpr std::string_view where = "split_fit::quantile_tails";
  auto side = [&](const json& s) {
    return quantile_tails::side{detail::get_field<bool>(s, where, "from_top"),
                                detail::get_field<std::size_t>(s, where, "keep"),
                                detail::get_field<std::vector<std::vector<double>>>(s, where, "values")};
  };
  return {detail::get_field<std::uint64_t>(j, where, "steps"),
          side(detail::get_field<json>(j, where, "lower")),
          side(detail::get_field<json>(j, where, "upper"))};
}
template <class Tag = void>
inline lazy_t<Tag, json> to_json(const sequence_counts& c) {
  json out = json::array();
  for (const auto& [seq, k] : c) out.push_back(json::array({seq, k}));
  return out;
}
template <class Tag = void>
inline sequence_counts sequence_counts_from_json(const lazy_t<Tag, json>& j) {
  if (!j.is_array())
    detail::raise<format_error>("split_fit::sequence_counts: ", j.type_name(), ", expected an array");
  sequence_counts out;
  for (const auto& e : j) out[e.at(0).template get<std::vector<symbol>>()] += e.at(1).template get<std::uint64_t>();
  return out;
}

}  // namespace acttok::split_fit
