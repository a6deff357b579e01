// SPDX-License-Identifier: Apache-2.0
// The real-time chunking study: splice smoothness per dataset, paradigm, delay and splice policy (shared by the
// rtc_study program and the runtime test that asserts projection beats the naive splice).
#pragma once

#include "acttok/paradigms.hpp"
#include "acttok/runtime/rtc_simulation.hpp"
#include "acttok/runtime/splice.hpp"

#include <string>
#include <vector>

namespace acttok::study {

/// One table row: a paradigm on a dataset at one delay, each splice policy's smoothness.
struct rtc_row {
  std::string paradigm;
  index delay = 0;
  splice_smoothness naive, projection, blend, ensemble;
};

struct rtc_study_options {
  index horizon = 10;
  std::vector<index> delays{1, 2, 4};
  double sigma = 0.05;                   ///< policy error in normalized units (roundtrip_predictor)
  index margin = 2;                      ///< old actions still planned at each arrival
  std::size_t max_episodes = SIZE_MAX;   ///< per dataset
};

namespace detail {
template <class Tok>
void rows_for(const std::string& name, const Tok& tok, projection_splice proj, const dataset<double>& data,
              const rtc_study_options& o, std::vector<rtc_row>& out) {
  for (const index d : o.delays) {
    rtc_row r;
    r.paradigm = name;
    r.delay = d;
    r.naive = replay_dataset(tok, data, replace_splice{}, d, o.sigma, o.margin, o.max_episodes);
    r.projection = replay_dataset(tok, data, proj, d, o.sigma, o.margin, o.max_episodes);
    r.blend = replay_dataset(tok, data, blend_splice{3}, d, o.sigma, o.margin, o.max_episodes);
    r.ensemble = replay_dataset(tok, data, temporal_ensemble_splice{0.1}, d, o.sigma, o.margin, o.max_episodes);
    out.push_back(r);
  }
}
}  // namespace detail

/// Fits FAST, Stable-FAST, the Fourier code and B-splines on `data` and replays it at every delay. Projection
/// weights: (1 + k)² per DCT frequency for the full DCT (FAST, Stable-FAST; see prefix_projection) and the Fourier
/// code (K = H/2 rows; Euclidean, a prefix of d = 4 against K = 5 extrapolates and grows from splice to splice),
/// Euclidean for the B-spline control points. The policy error may push a coefficient past
/// the fitted alphabet: FAST saturates it and the B-spline bins clip (by name, for the study only).
[[nodiscard]] inline std::vector<rtc_row> rtc_study(const dataset<double>& data, const rtc_study_options& o = {}) {
  std::vector<rtc_row> out;
  auto fast_tok = make_fast({.horizon = o.horizon, .vocab_size = 512, .symbols = out_of_range::saturate});
  fast_tok.fit(data);
  detail::rows_for("fast", fast_tok, projection_splice::of(dct2{}, 2.0), data, o, out);

  complexity_targeted_chunker::options ko;
  ko.initial_length = o.horizon;
  ko.starts = chunk_starts::every_step;  // a chunk length for every observation tick
  auto sf = make_stable_fast({.chunker = ko, .vocab_size = 512, .symbols = out_of_range::saturate});
  sf.fit(data);
  detail::rows_for("stable_fast", sf, projection_splice::of(dct2{}, 2.0), data, o, out);

  auto ff = make_fourier_flow({.horizon = o.horizon});
  ff.fit(data);
  detail::rows_for("fourier_flow", ff, projection_splice::of(ff.transform(), 2.0), data, o, out);

  uniform_bins::options bins;
  bins.conv = uniform_bins::convention::plain;
  bins.fit_range = true;
  bins.clip_out_of_range = true;
  const index degree = std::min<index>(4, o.horizon - 1);
  bspline_tokenizer bs(quantile_normalizer{}, fixed_chunker(o.horizon, 1),
                       bspline(bspline::options{.degree = degree, .control_points = std::max(degree + 1, (o.horizon + 1) / 2)}),
                       uniform_bins(bins), direct{});
  bs.fit(data);
  detail::rows_for("bspline", bs, projection_splice::of(bs.transform()), data, o, out);
  return out;
}

}  // namespace acttok::study
