// SPDX-License-Identifier: Apache-2.0
// acttok: the paradigms of the field, each an alias of the one tokenizer template, with configured factories.
#pragma once

#include "acttok/chunk/complexity_targeted.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/codec/bpe.hpp"
#include "acttok/codec/direct.hpp"
#include "acttok/codec/passthrough.hpp"
#include "acttok/codec/residual_vq.hpp"
#include "acttok/normalize/identity.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/quantize/identity.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/quantize/standardize.hpp"
#include "acttok/quantize/uniform_bins.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/bspline.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/identity.hpp"

#include <algorithm>

namespace acttok {

// ---- FAST -----------------------------------------------------------------------------------------------------

/// FAST (Pertsch et al. 2025): DCT-II, round(γ·x), BPE over integer symbols, fixed chunks.
using fast = tokenizer<quantile_normalizer, fixed_chunker, dct2, scale_round, bpe>;

struct fast_options {
  index horizon = 10;                ///< H (openpi LIBERO: 10)
  index stride = 1;                  ///< training chunks start every `stride` steps
  double scale = 10.0;               ///< γ (the paper's single-dataset default)
  std::int64_t vocab_size = 1024;    ///< BPE vocabulary, alphabet included (the paper's default)
  std::uint64_t min_frequency = 2;   ///< BPE stops when the best pair is rarer
  quantile_normalizer::options normalizer{};
  out_of_range symbols = out_of_range::error;  ///< coefficients beyond the fitted alphabet at encode time
};

/// A FAST tokenizer ready to fit.
[[nodiscard]] inline fast make_fast(const fast_options& o = {}) {
  return fast(quantile_normalizer(o.normalizer), fixed_chunker(o.horizon, o.stride), dct2{},
              scale_round(o.scale, o.symbols), bpe(bpe::options{o.vocab_size, o.min_frequency}));
}

// ---- Stable-FAST ----------------------------------------------------------------------------------------------

/// Stable-FAST: FAST's transform, quantizer and BPE with variable-length chunks of constant complexity (the count
/// of non-zero quantized DCT coefficients), Algorithm 1 of the paper.
using stable_fast = tokenizer<quantile_normalizer, complexity_targeted_chunker, dct2, scale_round, bpe>;

struct stable_fast_options {
  complexity_targeted_chunker::options chunker{};  ///< initial length 10 (level 2), stride 1, calibrated target
  double scale = 10.0;
  std::int64_t vocab_size = 1024;
  std::uint64_t min_frequency = 2;
  quantile_normalizer::options normalizer{};
  out_of_range symbols = out_of_range::error;
};

/// A Stable-FAST tokenizer ready to fit (fit calibrates the target complexity unless it is given).
[[nodiscard]] inline stable_fast make_stable_fast(const stable_fast_options& o = {}) {
  return stable_fast(quantile_normalizer(o.normalizer), complexity_targeted_chunker(o.chunker), dct2{},
                     scale_round(o.scale, o.symbols), bpe(bpe::options{o.vocab_size, o.min_frequency}));
}

// ---- binning (OpenVLA / RT-2) ---------------------------------------------------------------------------------

/// Per-dimension uniform bins, one token per value (OpenVLA's ActionTokenizer semantics), time domain.
using binning = tokenizer<quantile_normalizer, fixed_chunker, identity_transform, uniform_bins, direct>;

struct binning_options {
  index horizon = 1;               ///< OpenVLA predicts one step (H = 1)
  index stride = 1;
  symbol bins = 256;               ///< OpenVLA: 256 edges over [-1, 1]
  std::int64_t vocab_size = 0;     ///< 0: ids 0..bins−1; else OpenVLA's from-the-end ids vocab_size − d (Llama-2: 32000)
};

/// A binning tokenizer. Normalization clips to [-1, 1] like OpenVLA's BOUNDS_Q99, so every value has a bin.
[[nodiscard]] inline binning make_binning(const binning_options& o = {}) {
  direct::options codec;
  if (o.vocab_size > 0) {
    codec.map = direct::mapping::from_end;
    codec.vocab_size = o.vocab_size;
  }
  return binning(quantile_normalizer({.clip = true}), fixed_chunker(o.horizon, o.stride), identity_transform{},
                 uniform_bins(uniform_bins::options{.bins = o.bins}), direct(codec));
}

// ---- residual VQ (VQ-BeT / MiniVLA / VQ-VLA style) ------------------------------------------------------------

/// Residual vector quantization of the flattened H×D chunk: L layers × K codes, one token per layer.
using vq = tokenizer<quantile_normalizer, fixed_chunker, identity_transform, identity_quantizer, residual_vq>;

struct vq_options {
  index horizon = 8;     ///< MiniVLA LIBERO/Bridge: 8
  index stride = 1;
  index layers = 4;      ///< L (VQ-VLA: 4; MiniVLA: 7)
  index codes = 256;     ///< K per layer
  index iterations = 25; ///< Lloyd iterations per layer at most
  std::uint64_t seed = 0x5EED5EEDULL;
};

[[nodiscard]] inline vq make_vq(const vq_options& o = {}) {
  residual_vq::options codec;
  codec.layers = o.layers;
  codec.codes = o.codes;
  codec.iterations = o.iterations;
  codec.seed = o.seed;
  return vq(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride), identity_transform{}, identity_quantizer{},
            residual_vq(codec));
}

// ---- Fourier flow-matching coefficient space ------------------------------------------------------------------

/// The first K DCT coefficients per dimension as a continuous D×K code, standardized per coefficient (the
/// flow-matching target), rendered back at any rate.
using fourier_flow = tokenizer<quantile_normalizer, fixed_chunker, dct2, standardize, passthrough>;

struct fourier_flow_options {
  index horizon = 10;  ///< reference length N of the coefficients
  index stride = 1;
  index keep = 0;      ///< K; 0 means ⌈H/2⌉
};

[[nodiscard]] inline fourier_flow make_fourier_flow(const fourier_flow_options& o = {}) {
  const index keep = o.keep > 0 ? o.keep : (o.horizon + 1) / 2;
  return fourier_flow(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride), dct2(keep, o.horizon), standardize{},
                      passthrough{});
}

// ---- B-splines (BEAST) ----------------------------------------------------------------------------------------

/// Clamped uniform B-spline control points per dimension, uniformly binned over their fitted range, one token
/// each: a fixed N·D tokens per chunk (BEAST, Zhou et al. 2025).
using bspline_tokenizer = tokenizer<quantile_normalizer, fixed_chunker, bspline, uniform_bins, direct>;

struct bspline_options {
  index horizon = 10;
  index stride = 1;
  index degree = 4;          ///< BEAST's default
  index control_points = 0;  ///< 0 means max(degree + 1, ⌈H/2⌉)
  symbol bins = 256;
};

[[nodiscard]] inline bspline_tokenizer make_bspline(const bspline_options& o = {}) {
  const index degree = std::min(o.degree, std::max<index>(o.horizon - 1, 0));
  const index ctrl = o.control_points > 0 ? o.control_points : std::max(degree + 1, (o.horizon + 1) / 2);
  uniform_bins::options bins;
  bins.bins = o.bins;
  bins.conv = uniform_bins::convention::plain;
  bins.fit_range = true;
  return bspline_tokenizer(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride),
                           bspline(bspline::options{.degree = degree, .control_points = ctrl}), uniform_bins(bins),
                           direct{});
}

}  // namespace acttok
