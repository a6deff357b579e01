// SPDX-License-Identifier: Apache-2.0
// acttok: the paradigms of the field, each an alias of the one tokenizer template, with configured factories.
#pragma once

#include "acttok/chunk/complexity_targeted.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/chunk/token_targeted.hpp"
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
#include "acttok/registry/options.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/bspline.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/identity.hpp"

#include <algorithm>
#include <string_view>

namespace acttok {

template <>
struct enum_names<out_of_range> {
  static constexpr std::pair<std::string_view, out_of_range> values[] = {
      {"error", out_of_range::error}, {"saturate", out_of_range::saturate}, {"unchecked", out_of_range::unchecked}};
};

template <>
struct enum_names<chunk_starts> {
  static constexpr std::pair<std::string_view, chunk_starts> values[] = {{"valid", chunk_starts::valid},
                                                                         {"every_step", chunk_starts::every_step}};
};

// ---- FAST -----------------------------------------------------------------------------------------------------

/// FAST (Pertsch et al. 2025): DCT-II, round(γ·x), BPE over integer symbols, fixed chunks.
using fast = tokenizer<quantile_normalizer, fixed_chunker, dct2, scale_round, bpe>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(fast);

struct fast_options {
  index horizon = 10;                ///< H (openpi LIBERO: 10)
  index stride = 1;                  ///< training chunks start every `stride` steps
  double scale = 10.0;               ///< γ (the paper's single-dataset default)
  std::int64_t vocab_size = 1024;    ///< BPE vocabulary, alphabet included (the paper's default)
  std::uint64_t min_frequency = 2;   ///< BPE stops when the best pair is rarer
  quantile_normalizer::options normalizer{};
  out_of_range symbols = out_of_range::error;  ///< coefficients beyond the fitted alphabet at encode time
};

namespace detail {
/// The options FAST, Stable-FAST and token-targeted FAST share (normalizer, γ, BPE, out-of-range symbols), for
/// their registry entries' `fields`.
template <class Options, class F>
void fast_codec_fields(Options& o, F&& f) {
  f("scale", o.scale, "γ, the DCT coefficients' scale before rounding");
  f("vocab_size", o.vocab_size, "BPE vocabulary, alphabet included");
  f("min_frequency", o.min_frequency, "BPE stops when the best pair is rarer");
  f("lower_quantile", o.normalizer.lower, "the normalizer maps this quantile to -1");
  f("upper_quantile", o.normalizer.upper, "the normalizer maps this quantile to +1");
  f("symbols", o.symbols, "coefficients beyond the fitted alphabet at encode: error or saturate");
}
}  // namespace detail

/// A FAST tokenizer ready to fit.
template <class = void>
[[nodiscard]] inline fast make_fast(const fast_options& o = {}) {
  return fast(quantile_normalizer(o.normalizer), fixed_chunker(o.horizon, o.stride), dct2{},
              scale_round(o.scale, o.symbols), bpe(bpe::options{o.vocab_size, o.min_frequency}));
}

/// FAST in the paradigm registry (registry/paradigm_list.hpp): its name, alias, options and factory.
struct fast_paradigm {
  static constexpr std::string_view name = "fast";
  static constexpr std::string_view summary = "DCT-II, scale and round, BPE over fixed chunks (Pertsch et al. 2025)";
  using tokenizer_type = fast;
  using options_type = fast_options;
  template <class = void>
  [[nodiscard]] static fast make(const fast_options& o) { return make_fast(o); }
  template <class F>
  static void fields(fast_options& o, F&& f) {
    f("horizon", o.horizon, "chunk length H");
    f("stride", o.stride, "training chunks start every stride steps");
    detail::fast_codec_fields(o, f);
  }
};

// ---- Stable-FAST ----------------------------------------------------------------------------------------------

/// Stable-FAST: FAST's transform, quantizer and BPE with variable-length chunks of constant complexity (the count
/// of non-zero quantized DCT coefficients), Algorithm 1 of the paper.
using stable_fast = tokenizer<quantile_normalizer, complexity_targeted_chunker, dct2, scale_round, bpe>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(stable_fast);

struct stable_fast_options {
  complexity_targeted_chunker::options chunker{};  ///< initial length 10 (level 2), stride 1, calibrated target
  double scale = 10.0;
  std::int64_t vocab_size = 1024;
  std::uint64_t min_frequency = 2;
  quantile_normalizer::options normalizer{};
  out_of_range symbols = out_of_range::error;
};

/// A Stable-FAST tokenizer ready to fit (fit calibrates the target complexity unless it is given).
template <class = void>
[[nodiscard]] inline stable_fast make_stable_fast(const stable_fast_options& o = {}) {
  return stable_fast(quantile_normalizer(o.normalizer), complexity_targeted_chunker(o.chunker), dct2{},
                     scale_round(o.scale, o.symbols), bpe(bpe::options{o.vocab_size, o.min_frequency}));
}

/// Stable-FAST in the paradigm registry.
struct stable_fast_paradigm {
  static constexpr std::string_view name = "stable-fast";
  static constexpr std::string_view summary = "FAST over variable-length chunks of constant complexity (Algorithm 1)";
  using tokenizer_type = stable_fast;
  using options_type = stable_fast_options;
  template <class = void>
  [[nodiscard]] static stable_fast make(const stable_fast_options& o) { return make_stable_fast(o); }
  template <class F>
  static void fields(stable_fast_options& o, F&& f) {
    f("horizon", o.chunker.initial_length, "H_initial, the calibration's chunk length (the paper's level)");
    f("stride", o.chunker.stride, "steps between window starts");
    f("max_length", o.chunker.max_length, "longest chunk; 0: a multiple of the initial length");
    f("target", o.chunker.target, "the complexity C; null: calibrated by fit");
    f("starts", o.chunker.starts, "window starts: valid or every_step");
    detail::fast_codec_fields(o, f);
  }
};

// ---- token-targeted FAST -------------------------------------------------------------------------------------

/// FAST's transform, quantizer and BPE with variable-length chunks of a near-constant BPE token count
/// (token_targeted_chunker: Stable-FAST's rules with the token count as the complexity).
using token_targeted = tokenizer<quantile_normalizer, token_targeted_chunker, dct2, scale_round, bpe>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(token_targeted);

struct token_targeted_options {
  token_targeted_chunker::options chunker{};  ///< initial length 10, stride 1, calibrated target, 4 rounds
  double scale = 10.0;
  std::int64_t vocab_size = 1024;
  std::uint64_t min_frequency = 2;
  quantile_normalizer::options normalizer{};
  out_of_range symbols = out_of_range::error;
};

/// A token-targeted tokenizer ready to fit; its chunker's count model gets the codec's BPE settings.
template <class = void>
[[nodiscard]] inline token_targeted make_token_targeted(const token_targeted_options& o = {}) {
  const bpe::options codec{o.vocab_size, o.min_frequency};
  token_targeted_chunker::options k = o.chunker;
  k.count_model = codec;
  return token_targeted(quantile_normalizer(o.normalizer), token_targeted_chunker(k), dct2{},
                        scale_round(o.scale, o.symbols), bpe(codec));
}

/// Token-targeted FAST in the paradigm registry.
struct token_targeted_paradigm {
  static constexpr std::string_view name = "token-targeted";
  static constexpr std::string_view summary =
      "FAST over variable-length chunks of a near-constant BPE token count (Stable-FAST's rules on tokens)";
  using tokenizer_type = token_targeted;
  using options_type = token_targeted_options;
  template <class = void>
  [[nodiscard]] static token_targeted make(const token_targeted_options& o) { return make_token_targeted(o); }
  template <class F>
  static void fields(token_targeted_options& o, F&& f) {
    f("horizon", o.chunker.initial_length, "H of the FAST-C baseline whose mean token count is the target");
    f("stride", o.chunker.stride, "steps between window starts");
    f("max_length", o.chunker.max_length, "longest chunk; 0: a multiple of the initial length");
    f("target", o.chunker.target, "tokens per chunk T; null: calibrated by fit");
    f("starts", o.chunker.starts, "window starts: valid or every_step");
    f("rounds", o.chunker.rounds, "fit rounds of chunking and BPE refitting at most");
    detail::fast_codec_fields(o, f);
  }
};

// ---- binning (OpenVLA / RT-2) ---------------------------------------------------------------------------------

/// Per-dimension uniform bins, one token per value (OpenVLA's ActionTokenizer semantics), time domain.
using binning = tokenizer<quantile_normalizer, fixed_chunker, identity_transform, uniform_bins, direct>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(binning);

struct binning_options {
  index horizon = 1;               ///< OpenVLA predicts one step (H = 1)
  index stride = 1;
  symbol bins = 256;               ///< OpenVLA: 256 edges over [-1, 1]
  std::int64_t vocab_size = 0;     ///< 0: ids 0..bins−1; else OpenVLA's from-the-end ids vocab_size − d (Llama-2: 32000)
};

/// A binning tokenizer. Normalization clips to [-1, 1] like OpenVLA's BOUNDS_Q99, so every value has a bin.
template <class = void>
[[nodiscard]] inline binning make_binning(const binning_options& o = {}) {
  direct::options codec;
  if (o.vocab_size > 0) {
    codec.map = direct::mapping::from_end;
    codec.vocab_size = o.vocab_size;
  }
  return binning(quantile_normalizer({.clip = true}), fixed_chunker(o.horizon, o.stride), identity_transform{},
                 uniform_bins(uniform_bins::options{.bins = o.bins}), direct(codec));
}

/// Binning in the paradigm registry.
struct binning_paradigm {
  static constexpr std::string_view name = "binning";
  static constexpr std::string_view summary = "per-dimension uniform bins, one token per value (OpenVLA, RT-2)";
  using tokenizer_type = binning;
  using options_type = binning_options;
  template <class = void>
  [[nodiscard]] static binning make(const binning_options& o) { return make_binning(o); }
  template <class F>
  static void fields(binning_options& o, F&& f) {
    f("horizon", o.horizon, "chunk length H (OpenVLA: 1)");
    f("stride", o.stride, "training chunks start every stride steps");
    f("bins", o.bins, "bins per dimension (OpenVLA: 256)");
    // Not "vocab_size": that name is the BPE vocabulary of the FAST family, which front ends set for every paradigm.
    f("model_vocab_size", o.vocab_size, "0: ids 0..bins-1; else OpenVLA's ids from the end of a model vocabulary "
                                        "of this size (Llama-2: 32000)");
  }
};

// ---- residual VQ (VQ-BeT / MiniVLA / VQ-VLA style) ------------------------------------------------------------

/// Residual vector quantization of the flattened H×D chunk: L layers × K codes, one token per layer.
using vq = tokenizer<quantile_normalizer, fixed_chunker, identity_transform, identity_quantizer, residual_vq>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(vq);

struct vq_options {
  index horizon = 8;     ///< MiniVLA LIBERO/Bridge: 8
  index stride = 1;
  index layers = 4;      ///< L (VQ-VLA: 4; MiniVLA: 7)
  index codes = 256;     ///< K per layer
  index iterations = 25; ///< Lloyd iterations per layer at most
  std::uint64_t seed = 0x5EED5EEDULL;
};

template <class = void>
[[nodiscard]] inline vq make_vq(const vq_options& o = {}) {
  residual_vq::options codec;
  codec.layers = o.layers;
  codec.codes = o.codes;
  codec.iterations = o.iterations;
  codec.seed = o.seed;
  return vq(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride), identity_transform{}, identity_quantizer{},
            residual_vq(codec));
}

/// Residual VQ in the paradigm registry.
struct vq_paradigm {
  static constexpr std::string_view name = "vq";
  static constexpr std::string_view summary = "residual vector quantization of the flattened chunk, one token per layer";
  using tokenizer_type = vq;
  using options_type = vq_options;
  template <class = void>
  [[nodiscard]] static vq make(const vq_options& o) { return make_vq(o); }
  template <class F>
  static void fields(vq_options& o, F&& f) {
    f("horizon", o.horizon, "chunk length H");
    f("stride", o.stride, "training chunks start every stride steps");
    f("layers", o.layers, "L residual layers (= tokens per chunk)");
    f("codes", o.codes, "K codes per layer");
    f("iterations", o.iterations, "Lloyd iterations per layer at most");
    f("seed", o.seed, "k-means++ seed");
  }
};

// ---- Fourier flow-matching coefficient space ------------------------------------------------------------------

/// The first K DCT coefficients per dimension as a continuous D×K code, standardized per coefficient (the
/// flow-matching target), rendered back at any rate.
using fourier_flow = tokenizer<quantile_normalizer, fixed_chunker, dct2, standardize, passthrough>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(fourier_flow);

struct fourier_flow_options {
  index horizon = 10;  ///< reference length N of the coefficients
  index stride = 1;
  index keep = 0;      ///< K; 0 means ⌈H/2⌉
};

template <class = void>
[[nodiscard]] inline fourier_flow make_fourier_flow(const fourier_flow_options& o = {}) {
  const index keep = o.keep > 0 ? o.keep : (o.horizon + 1) / 2;
  return fourier_flow(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride), dct2(keep, o.horizon), standardize{},
                      passthrough{});
}

/// The Fourier flow-matching coefficient space in the paradigm registry.
struct fourier_flow_paradigm {
  static constexpr std::string_view name = "fourier-flow";
  static constexpr std::string_view summary = "the first K DCT coefficients as a continuous, standardized code";
  using tokenizer_type = fourier_flow;
  using options_type = fourier_flow_options;
  template <class = void>
  [[nodiscard]] static fourier_flow make(const fourier_flow_options& o) { return make_fourier_flow(o); }
  template <class F>
  static void fields(fourier_flow_options& o, F&& f) {
    f("horizon", o.horizon, "reference length N of the coefficients");
    f("stride", o.stride, "training chunks start every stride steps");
    f("keep", o.keep, "K coefficients per dimension; 0: ceil(H/2)");
  }
};

// ---- B-splines (BEAST) ----------------------------------------------------------------------------------------

/// Clamped uniform B-spline control points per dimension, uniformly binned over their fitted range, one token
/// each: a fixed N·D tokens per chunk (BEAST, Zhou et al. 2025).
using bspline_tokenizer = tokenizer<quantile_normalizer, fixed_chunker, bspline, uniform_bins, direct>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(bspline_tokenizer);

struct bspline_options {
  index horizon = 10;
  index stride = 1;
  index degree = 4;          ///< BEAST's default
  index control_points = 0;  ///< 0 means max(degree + 1, ⌈H/2⌉)
  symbol bins = 256;
  /// Control points beyond the range fitted on the training data at encode: error, or saturate (clip to the
  /// outermost bins).
  out_of_range symbols = out_of_range::error;
};

/// @throws invalid_input if `symbols` is out_of_range::unchecked (the bins have no codec to decide)
template <class = void>
[[nodiscard]] inline bspline_tokenizer make_bspline(const bspline_options& o = {}) {
  if (o.symbols == out_of_range::unchecked)
    detail::raise<invalid_input>("make_bspline: symbols is unchecked, expected error or saturate");
  const index degree = std::min(o.degree, std::max<index>(o.horizon - 1, 0));
  const index ctrl = o.control_points > 0 ? o.control_points : std::max(degree + 1, (o.horizon + 1) / 2);
  uniform_bins::options bins;
  bins.bins = o.bins;
  bins.conv = uniform_bins::convention::plain;
  bins.fit_range = true;
  bins.clip_out_of_range = o.symbols == out_of_range::saturate;
  return bspline_tokenizer(quantile_normalizer{}, fixed_chunker(o.horizon, o.stride),
                           bspline(bspline::options{.degree = degree, .control_points = ctrl}), uniform_bins(bins),
                           direct{});
}

/// B-splines in the paradigm registry.
struct bspline_paradigm {
  static constexpr std::string_view name = "bspline";
  static constexpr std::string_view summary = "clamped uniform B-spline control points, uniformly binned (BEAST)";
  using tokenizer_type = bspline_tokenizer;
  using options_type = bspline_options;
  template <class = void>
  [[nodiscard]] static bspline_tokenizer make(const bspline_options& o) { return make_bspline(o); }
  template <class F>
  static void fields(bspline_options& o, F&& f) {
    f("horizon", o.horizon, "chunk length H");
    f("stride", o.stride, "training chunks start every stride steps");
    f("degree", o.degree, "spline degree p (BEAST: 4)");
    f("control_points", o.control_points, "control points per dimension; 0: max(p + 1, ceil(H/2))");
    f("bins", o.bins, "bins per control point");
    f("symbols", o.symbols, "control points beyond the fitted range at encode: error or saturate");
  }
};

}  // namespace acttok
