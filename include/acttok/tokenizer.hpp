// SPDX-License-Identifier: Apache-2.0
// acttok: the one class template every paradigm is an alias of (normalizer → chunker → transform → quantizer → codec).
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/codec/concepts.hpp"
#include "acttok/core/checksum.hpp"
#include "acttok/core/dataset_check.hpp"
#include "acttok/core/decode_report.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/file.hpp"
#include "acttok/core/limits.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/core/window.hpp"
#include "acttok/normalize/concepts.hpp"
#include "acttok/quantize/concepts.hpp"
#include "acttok/transform/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace acttok {

/// How decode treats a code that does not give the expected chunk.
enum class decode_mode {
  strict,     ///< default: any problem is a decode_error (try_decode: a failure with the reason)
  reference,  ///< the reference FAST: lenient codec decode, and a wrong length gives all-zero coefficients
  relaxed,    ///< lerobot's relaxed decoding: lenient codec decode, coefficients truncated or zero-padded to H·D
  hold,       ///< a runtime's recovery: strict, and on any problem the previous chunk's last good action repeated
};

/// Options of decode / try_decode.
struct decode_options {
  /// Expected chunk length H. strict: a code that does not give rows_for(H) coefficient rows fails; reference and
  /// relaxed need it (default: the chunker's max_length()).
  std::optional<index> horizon;
  /// Output rows (any rate, amplitude-consistent for the DCT). Default: the length the code implies, else horizon,
  /// else the chunker's max_length().
  std::optional<index> render_length;
  /// Action dimension D for a tokenizer that accepts any D (an imported Hugging Face FAST with action_dim null).
  std::optional<index> dims;
  decode_mode mode = decode_mode::strict;
  /// Bounds on the code and the options above (chunk_length, render_length, dims); see acttok::limits.
  acttok::limits limits{};
  /// hold: the last good action of the previous chunk (raw action space, D finite values), repeated in place of a
  /// chunk that does not decode. Required in hold mode.
  std::vector<double> hold_action;
};

/// Options of fit.
struct fit_options {
  unsigned threads = 0;  ///< 0: all hardware threads
};

/// A tokenizer composed of five policies, all values (stateless ones cost nothing):
///   raw actions ─N─▶ normalized ─K─▶ chunks (H_i×D) ─T─▶ coefficients (R×D) ─Q─▶ symbols ─C─▶ code
/// and back. Flattening between Q and C is row-major over [R, D] (FAST's order: all dimensions' frequency 0 first).
/// Decoding a variable-length code infers H from the symbol count; a count that is not a multiple of D is a
/// decode_error, never a silent reshape.
/// `Tag` is always void for a tokenizer; the explicit-instantiation mode (acttok/extern_templates.hpp) names other
/// tags to stand for a paradigm in the parts of a program that do not compile it.
/// @see docs/architecture.md; Pertsch et al. 2025 (FAST)
template <Normalizer N, Chunker K, Transform T, Quantizer Q, Codec C, class Tag = void>
class tokenizer {
  static_assert(std::same_as<typename Q::symbol_type, typename C::symbol_type>,
                "tokenizer: the codec cannot take the quantizer's output (Q::symbol_type differs from "
                "C::symbol_type). Pair continuous codecs (residual_vq, passthrough) with a continuous quantizer "
                "(identity_quantizer, standardize) and discrete codecs (bpe, hf_bpe, direct) with a discrete one "
                "(scale_round, uniform_bins).");
  // Named through a parameter, so the member bodies' Eigen and JSON templates are compiled where they are used.
  using matrix_d = lazy_t<N, acttok::matrix_d>;
  using matrix_f = lazy_t<N, acttok::matrix_f>;
  using json = lazy_t<N, acttok::json>;

 public:
  using normalizer_type = N;
  using chunker_type = K;
  using transform_type = T;
  using quantizer_type = Q;
  using codec_type = C;
  using symbol_type = typename C::symbol_type;
  using code_value = typename C::code_type;  ///< token_id, or double for continuous codes
  using code = std::vector<code_value>;

  static constexpr int file_version = 1;

  tokenizer() = default;
  tokenizer(N normalizer, K chunker, T transform, Q quantizer, C codec)
      : normalizer_(std::move(normalizer)), chunker_(std::move(chunker)), transform_(std::move(transform)),
        quantizer_(std::move(quantizer)), codec_(std::move(codec)) {}

  // ---- fitting ------------------------------------------------------------------------------------------------

  /// Fits every fitted policy in pipeline order on raw episodes: the normalizer, the chunker's calibration, the
  /// quantizer's range, the codec. Deterministic: the same data and options give the same tokenizer and file.
  /// @throws invalid_input on an empty dataset, empty episodes, mismatched dimensions or non-finite values
  void fit(const dataset<double>& data, const fit_options& opt = {}) {
    dims_ = detail::check_dataset(data, "tokenizer::fit");
    fitted_ = false;
    if constexpr (ResettableQuantizer<Q>) quantizer_.reset();
    normalizer_.fit(data);
    dataset<double> normalized(data.size());
    detail::parallel_for(data.size(), opt.threads,
                         [&](std::size_t i) { normalized[i] = normalizer_.normalize(data[i]); });
    const complexity_measure measure = this->measure();
    if constexpr (ThreadedCalibratedChunker<K, complexity_measure>)
      chunker_.fit(normalized, measure, opt.threads);
    else if constexpr (CalibratedChunker<K, complexity_measure>)
      chunker_.fit(normalized, measure);

    // Every (episode, window) pair, in episode order then window order.
    std::vector<std::vector<window>> per_episode(normalized.size());
    detail::parallel_for(normalized.size(), opt.threads,
                         [&](std::size_t e) { per_episode[e] = chunker_.windows(normalized[e], measure); });
    std::vector<std::pair<std::size_t, window>> all;
    for (std::size_t e = 0; e < normalized.size(); ++e)
      for (const window w : per_episode[e]) all.emplace_back(e, w);
    per_episode = {};
    std::vector<matrix_d> coeffs(all.size());
    detail::parallel_for(all.size(), opt.threads, [&](std::size_t j) {
      coeffs[j] = transform_.forward(extract_window<double>(normalized[all[j].first], all[j].second));
    });
    normalized = {};
    if constexpr (FittableQuantizer<Q>)
      quantizer_.fit(std::span<const matrix_d>(coeffs));
    std::vector<std::vector<symbol_type>> sequences(all.size());
    detail::parallel_for(all.size(), opt.threads, [&](std::size_t j) {
      const auto s = quantizer_.quantize(coeffs[j]);
      sequences[j].assign(s.data(), s.data() + s.size());
      coeffs[j] = {};
    });
    const codec_fit_context ctx{dims_, quantizer_.alphabet(), opt.threads};
    if constexpr (FittableCodec<C>) codec_.fit(sequences, ctx);
    if constexpr (CodecCountingChunker<K, C>) chunker_.count_with(codec_);
    fitted_ = true;
  }

  /// Marks a tokenizer assembled from already-fitted policies (e.g. an imported Hugging Face FAST) as ready.
  /// `dims` = 0 accepts chunks of any D (decode then needs decode_options::dims).
  void assume_fitted(index dims) {
    if (dims < 0) detail::raise<invalid_input>("tokenizer::assume_fitted: dims is ", dims, ", expected >= 0");
    dims_ = dims;
    fitted_ = true;
  }

  // ---- chunking -----------------------------------------------------------------------------------------------

  /// The windows the chunker cuts from a raw episode (complexity measured on the normalized episode).
  [[nodiscard]] std::vector<window> windows(const Eigen::Ref<const matrix_d>& episode) const {
    check_chunk(episode, "tokenizer::windows");
    const matrix_d normalized = normalizer_.normalize(episode);
    return chunker_.windows(normalized, measure());
  }

  /// The consecutive windows that cut a raw episode as a runtime executing its chunks one after another cuts it:
  /// from step 0, each the chunker's own decision for the step where the previous one ended (a TilingChunker's
  /// `tiles`; for other chunkers, detail::tile of `windows`: fixed_chunker(H, H) for fixed ones). Stitching their
  /// decodes gives the trajectory such a runtime would execute; `acttok compare` measures held-out episodes on them.
  [[nodiscard]] std::vector<window> tiles(const Eigen::Ref<const matrix_d>& episode) const {
    check_chunk(episode, "tokenizer::tiles");
    const matrix_d normalized = normalizer_.normalize(episode);
    if constexpr (TilingChunker<K, complexity_measure>) return chunker_.tiles(normalized, measure());
    else return detail::tile(chunker_.windows(normalized, measure()), episode.rows());
  }

  /// The chunks of a raw episode (raw space, padded past the end by repeating the last action).
  [[nodiscard]] std::vector<matrix_d> chunk(const Eigen::Ref<const matrix_d>& episode) const {
    std::vector<matrix_d> out;
    for (const window w : windows(episode)) out.push_back(extract_window<double>(episode, w));
    return out;
  }

  /// Stable-FAST's complexity of a normalized chunk: the number of non-zero symbols after this tokenizer's own
  /// transform and quantizer (one DCT in the code base).
  [[nodiscard]] index complexity(const Eigen::Ref<const matrix_d>& normalized_chunk) const {
    const matrix_d c = transform_.forward(normalized_chunk);
    if constexpr (NonzeroCountingQuantizer<Q>) {
      return quantizer_.template count_nonzero<double>(c);
    } else {
      const auto s = quantizer_.quantize(c);
      return static_cast<index>((s.array() != symbol_type{}).count());
    }
  }

  /// The complexity callable handed to the chunker: `m(chunk)` is complexity(chunk) (chunk: any H×D view, no
  /// copy). A chunker that knows this tokenizer's transform and quantizer (complexity_targeted_chunker's fast path
  /// for dct2 + scale_round) reads them through transform() and quantizer(); others just call it.
  struct complexity_measure {
    const tokenizer* self = nullptr;
    [[nodiscard]] index operator()(const Eigen::Ref<const matrix_d>& normalized_chunk) const {
      return self->complexity(normalized_chunk);
    }
    [[nodiscard]] const T& transform() const noexcept { return self->transform_; }
    [[nodiscard]] const Q& quantizer() const noexcept { return self->quantizer_; }
  };
  /// This tokenizer's complexity measure (valid while the tokenizer lives).
  [[nodiscard]] complexity_measure measure() const noexcept { return complexity_measure{this}; }

  // ---- encoding -----------------------------------------------------------------------------------------------

  /// Symbols of a raw chunk outside the range the quantizer was fitted on (its alphabet or bin range): what the
  /// quantizer's saturate option clamps and its error option refuses. 0 for quantizers without a fitted range.
  /// @throws invalid_input if not fitted, on wrong D, no rows or non-finite values
  [[nodiscard]] index out_of_range_symbols(const Eigen::Ref<const matrix_d>& chunk) const {
    check_chunk(chunk, "tokenizer::out_of_range_symbols");
    if constexpr (OutOfRangeCountingQuantizer<Q>) {
      const matrix_d coeffs = transform_.forward(normalizer_.normalize(chunk));
      return quantizer_.template count_out_of_range<double>(coeffs);
    } else {
      return 0;
    }
  }

  /// Encodes one raw H×D chunk (any H >= 1 up to lim.chunk_length, or the chunker's max_length() if longer; D up
  /// to lim.dims) in its own precision.
  /// @throws invalid_input if not fitted, on wrong D, no rows, too many rows or dimensions, non-finite values, or
  ///         symbols the codec cannot take
  [[nodiscard]] code encode(const Eigen::Ref<const matrix_f>& chunk, const acttok::limits& lim = {}) const {
    return encode_impl<float>(chunk, lim);
  }
  [[nodiscard]] code encode(const Eigen::Ref<const matrix_d>& chunk, const acttok::limits& lim = {}) const {
    return encode_impl<double>(chunk, lim);
  }

  /// Encodes many chunks on `threads` workers (0: all); results in input order.
  [[nodiscard]] std::vector<code> encode_batch(std::span<const matrix_d> chunks, unsigned threads = 0) const {
    std::vector<code> out(chunks.size());
    detail::parallel_for(chunks.size(), threads, [&](std::size_t i) { out[i] = encode(chunks[i]); });
    return out;
  }

  // ---- decoding -----------------------------------------------------------------------------------------------

  /// Decodes a code into raw actions, or says why it cannot. Never throws on bad code (model output is untrusted);
  /// throws invalid_input only for bad options (e.g. a render length the transform cannot produce).
  /// Every size is bounded before anything scales with it (see acttok::limits): options beyond decode_options::limits
  /// throw invalid_input, a code longer than chunk_length × D values or implying more than chunk_length rows fails.
  [[nodiscard]] result<matrix_d> try_decode(std::span<const code_value> input, const decode_options& opt = {}) const {
    return decode_with_report(input, opt).actions;
  }

  /// try_decode, and what happened: the outcome (exact, repaired, zeros, truncated, padded, held, failed), the code
  /// of the first problem found (decode_reason), the symbols found and expected, and the message. The actions are
  /// try_decode's. Modes (decode_options::mode):
  /// - strict: any problem is a failure (outcome failed);
  /// - reference: strict codec decode, else the codec's lenient one (repaired); a wrong count gives zeros;
  /// - relaxed: the same, then the symbols truncated or zero-padded to rows_for(H)·D (truncated, padded);
  /// - hold: strict, and on any problem the previous chunk's last good action (decode_options::hold_action)
  ///   repeated for render_length, else horizon, else the chunker's max_length() rows (held).
  /// @throws invalid_input  for bad options (hold without a finite hold_action of D values; a bad render length)
  [[nodiscard]] decoded decode_with_report(std::span<const code_value> input, const decode_options& opt = {}) const {
    decode_report rep;
    rep.code_length = input.size();
    const auto finish = [&rep](result<matrix_d> r, decode_outcome outcome) {
      rep.outcome = r ? outcome : decode_outcome::failed;
      if (!r) note(rep, r.kind(), r.reason());
      return decoded{std::move(r), std::move(rep)};
    };
    if (!fitted_)
      return finish(fail_as(decode_reason::unusable,
                            "tokenizer::decode: the tokenizer is not fitted (call fit or load first)"),
                    decode_outcome::failed);
    check_decode_options(opt);
    const index d = opt.dims.value_or(dims_);
    if (d < 1)
      return finish(fail_as(decode_reason::unusable,
                            "tokenizer::decode: the action dimension is unknown; pass decode_options::dims"),
                    decode_outcome::failed);
    const index max_rows = max_chunk_rows(opt.limits);
    if (std::cmp_greater(input.size(), max_rows * d))
      return finish(fail_as(decode_reason::wrong_length, "tokenizer::decode: the code has ", input.size(),
                            " values, more than the limit of ", max_rows * d, " (acttok::limits::chunk_length ",
                            max_rows, " rows × D = ", d, ")"),
                    decode_outcome::failed);
    if (opt.mode == decode_mode::strict || opt.mode == decode_mode::hold) {
      if (opt.mode == decode_mode::hold) check_hold_action(opt, d);
      result<matrix_d> r = strict_decode(input, opt, d, rep);
      if (r || opt.mode == decode_mode::strict) return finish(std::move(r), decode_outcome::exact);
      note(rep, r.kind(), r.reason());
      const index length = opt.render_length.value_or(default_horizon(opt));
      if (length < 1)
        detail::raise<invalid_input>("tokenizer::decode: render_length is ", length, ", expected >= 1");
      rep.outcome = decode_outcome::held;
      matrix_d held = Eigen::Map<const matrix_d>(opt.hold_action.data(), 1, d).replicate(length, 1);
      return decoded{std::move(held), std::move(rep)};
    }
    // reference / relaxed: strict codec decode, else the lenient one, then force the expected shape.
    const index h = default_horizon(opt);
    const index rows = transform_.rows_for(h);
    const auto want = static_cast<std::size_t>(rows * d);
    rep.symbols_expected = static_cast<std::int64_t>(want);
    const index out_length = opt.render_length.value_or(h);
    auto symbols = codec_.try_decode(input);
    bool repaired = false;
    if (!symbols) {
      note(rep, symbols.kind(), symbols.reason());
      if constexpr (ReferenceDecodingCodec<C>) {
        symbols = codec_.decode_reference(input);
        repaired = static_cast<bool>(symbols);
      }
    }
    if (!symbols) {  // the reference's zeros: any failure → zero coefficients
      rep.outcome = decode_outcome::zeros;
      return decoded{render(matrix_d::Zero(rows, d), out_length), std::move(rep)};
    }
    auto s = std::move(symbols).value();
    rep.symbols_found = static_cast<std::int64_t>(s.size());
    decode_outcome outcome = repaired ? decode_outcome::repaired : decode_outcome::exact;
    if (s.size() != want) {
      if (rep.reason == decode_reason::none)
        note(rep, decode_reason::wrong_length,
             detail::concat("tokenizer::decode: the code decodes to ", s.size(), " symbols, expected ", want, " (",
                            rows, " rows of D = ", d, " for horizon ", h, ")"));
      if (opt.mode == decode_mode::reference) {
        rep.outcome = decode_outcome::zeros;
        return decoded{render(matrix_d::Zero(rows, d), out_length), std::move(rep)};
      }
      outcome = s.size() > want ? decode_outcome::truncated : decode_outcome::padded;
      s.resize(want, symbol_type{});  // relaxed: truncate or zero-pad the symbols
    }
    return finish(dequantize_and_render(Eigen::Map<const matrix<symbol_type>>(s.data(), rows, d), out_length), outcome);
  }

  /// try_decode, throwing decode_error with the reason.
  [[nodiscard]] matrix_d decode(std::span<const code_value> input, const decode_options& opt = {}) const {
    return try_decode(input, opt).value();
  }

  /// Decodes many codes on `threads` workers; throws the first decode_error (by position) if any code is bad.
  [[nodiscard]] std::vector<matrix_d> decode_batch(std::span<const code> codes, const decode_options& opt = {},
                                                   unsigned threads = 0) const {
    std::vector<std::optional<result<matrix_d>>> tmp(codes.size());
    detail::parallel_for(codes.size(), threads, [&](std::size_t i) { tmp[i].emplace(try_decode(codes[i], opt)); });
    std::vector<matrix_d> out;
    out.reserve(codes.size());
    for (std::size_t i = 0; i < tmp.size(); ++i) {
      if (!*tmp[i]) detail::raise<decode_error>("tokenizer::decode_batch: code ", i, ": ", tmp[i]->reason());
      out.push_back(std::move(*tmp[i]).value());
    }
    return out;
  }

  // ---- state --------------------------------------------------------------------------------------------------

  [[nodiscard]] bool fitted() const noexcept { return fitted_; }
  /// Fitted action dimension D (0: any).
  [[nodiscard]] index dims() const noexcept { return dims_; }
  [[nodiscard]] const N& normalizer() const noexcept { return normalizer_; }
  [[nodiscard]] const K& chunker() const noexcept { return chunker_; }
  [[nodiscard]] const T& transform() const noexcept { return transform_; }
  [[nodiscard]] const Q& quantizer() const noexcept { return quantizer_; }
  [[nodiscard]] const C& codec() const noexcept { return codec_; }

  /// Number of distinct token ids, for discrete codecs.
  [[nodiscard]] std::int64_t vocab_size() const
    requires DiscreteCodec<C>
  {
    // Clang 14 compiles a constrained member in an explicit instantiation of the class whatever its constraint (the
    // explicit-instantiation mode instantiates the continuous paradigms too), so the body must compile for them.
    if constexpr (DiscreteCodec<C>) {
      return codec_.vocab_size();
    } else {
      return 0;
    }
  }

  // ---- files --------------------------------------------------------------------------------------------------

  /// The whole tokenizer as self-describing JSON: format, version, checksum of the content, and each policy.
  [[nodiscard]] json to_json() const {
    json content = {{"dims", dims_},
                    {"fitted", fitted_},
                    {"normalizer", normalizer_.to_json()},
                    {"chunker", chunker_.to_json()},
                    {"transform", transform_.to_json()},
                    {"quantizer", quantizer_.to_json()},
                    {"codec", codec_.to_json()}};
    const std::string text = content.dump();
    return {{"format", "acttok"}, {"version", file_version}, {"checksum", detail::checksum_text(text)},
            {"tokenizer", std::move(content)}};
  }

  /// Rebuilds a tokenizer from to_json(). @throws format_error on another format, version, paradigm, a checksum
  /// mismatch (a damaged file), any malformed field (named), or dims or a chunk length beyond `lim`
  [[nodiscard]] static tokenizer from_json(const json& j, const acttok::limits& lim = {}) {
    constexpr const char* where = "tokenizer::load";
    const auto format = detail::get_field<std::string>(j, where, "format");
    if (format != "acttok") detail::raise<format_error>(where, ": format is '", format, "', expected 'acttok'");
    const auto version = detail::get_field<int>(j, where, "version");
    if (version != file_version)
      detail::raise<format_error>(where, ": version ", version, " is not supported (this build reads version ",
                                  file_version, ")");
    if (!j.contains("tokenizer")) detail::raise<format_error>(where, ": field 'tokenizer' is missing");
    const json& content = j["tokenizer"];
    const auto checksum = detail::get_field<std::string>(j, where, "checksum");
    if (checksum != detail::checksum_text(content.dump()))
      detail::raise<format_error>(where, ": checksum mismatch (", checksum, " recorded, ",
                                  detail::checksum_text(content.dump()), " computed): the file is damaged");
    tokenizer t(N::from_json(detail::get_section(content, where, "normalizer", N::kind)),
                K::from_json(detail::get_section(content, where, "chunker", K::kind)),
                T::from_json(detail::get_section(content, where, "transform", T::kind)),
                Q::from_json(detail::get_section(content, where, "quantizer", Q::kind)),
                C::from_json(detail::get_section(content, where, "codec", C::kind)));
    t.dims_ = detail::get_field<index>(content, where, "dims");
    t.fitted_ = detail::get_field<bool>(content, where, "fitted");
    if (t.dims_ < 0) detail::raise<format_error>(where, ": field 'dims' is ", t.dims_, ", expected >= 0");
    detail::check_limit<format_error>(t.dims_, lim.dims, where, "field 'dims'", "dims");
    detail::check_limit<format_error>(t.chunker_.max_length(), lim.chunk_length, where,
                                      "the chunker's longest chunk", "chunk_length");
    return t;
  }

  /// Saves to `path` atomically (a crash never leaves a half-written file in place of a good one).
  void save(const std::filesystem::path& path) const {
    detail::write_file_atomically(path, to_json().dump(1) + "\n", "tokenizer::save");
  }

  /// Loads a file written by save() (at most lim.json_bytes, nested at most lim.json_depth deep).
  /// @throws format_error naming the file and the problem
  [[nodiscard]] static tokenizer load(const std::filesystem::path& path, const acttok::limits& lim = {}) {
    const json j = detail::read_json_file(path, "tokenizer::load", lim);
    return detail::naming_file(path, "tokenizer::load", [&] { return from_json(j, lim); });
  }

 private:
  template <class M>
  void check_chunk(const M& chunk, const char* where) const {
    if (!fitted_) detail::raise<invalid_input>(where, ": the tokenizer is not fitted (call fit or load first)");
    if (chunk.rows() < 1) detail::raise<invalid_input>(where, ": chunk has 0 rows, expected at least 1");
    if (dims_ > 0 && chunk.cols() != dims_)
      detail::raise<invalid_input>(where, ": chunk has ", chunk.cols(), " dimensions, expected ", dims_, " (fitted)");
    if (const auto at = detail::first_non_finite(chunk)) [[unlikely]]
      detail::raise<invalid_input>(where, ": chunk row ", at->first, " dim ", at->second, " is ",
                                   chunk(at->first, at->second), ", expected a finite value");
  }

  template <Real S>
  [[nodiscard]] code encode_impl(const Eigen::Ref<const matrix<S>>& chunk, const acttok::limits& lim) const {
    constexpr const char* where = "tokenizer::encode";
    detail::check_limit<invalid_input>(chunk.rows(), max_chunk_rows(lim), where, "the chunk's row count",
                                       "chunk_length");
    detail::check_limit<invalid_input>(chunk.cols(), lim.dims, where, "the chunk's dimension count", "dims");
    check_chunk(chunk, where);
    const auto symbols = quantizer_.quantize(transform_.forward(normalizer_.normalize(chunk)));
    return codec_.encode(std::span<const symbol_type>(symbols.data(), static_cast<std::size_t>(symbols.size())));
  }

  // Strict decode: the codec's strict decode, then the count must be rows for the expected horizon (or any positive
  // multiple of D when the code's length fixes the chunk and no horizon is given). Fills the report's counts.
  [[nodiscard]] result<matrix_d> strict_decode(std::span<const code_value> input, const decode_options& opt, index d,
                                               decode_report& rep) const {
    // A code whose length does not fix the chunk (truncated DCT, B-splines) must have the fixed row count.
    const bool fixes_length = transform_.natural_length(1) != 0;
    const auto expected_horizon = opt.horizon ? opt.horizon
                                              : (fixes_length ? std::nullopt : std::optional(default_horizon(opt)));
    if (expected_horizon) rep.symbols_expected = transform_.rows_for(*expected_horizon) * d;
    auto symbols = codec_.try_decode(input);
    if (!symbols) return failure{symbols.reason(), symbols.kind()};
    const auto& s = symbols.value();
    const auto count = static_cast<index>(s.size());
    rep.symbols_found = count;
    if (count == 0 || count % d != 0)
      return fail_as(decode_reason::wrong_length, "tokenizer::decode: the code decodes to ", count,
                     " symbols, expected a positive multiple of D = ", d, " (", input.size(), " code values)");
    const index rows = count / d;
    const index max_rows = max_chunk_rows(opt.limits);
    if (rows > max_rows)
      return fail_as(decode_reason::wrong_length, "tokenizer::decode: the code decodes to ", rows,
                     " coefficient rows (", count, " symbols), more than the limit of ", max_rows,
                     " (acttok::limits::chunk_length)");
    const index natural = transform_.natural_length(rows);
    if (expected_horizon && rows != transform_.rows_for(*expected_horizon))
      return fail_as(decode_reason::wrong_length, "tokenizer::decode: the code decodes to ", rows,
                     " coefficient rows (", count, " symbols), expected ", transform_.rows_for(*expected_horizon),
                     " for horizon ", *expected_horizon);
    return dequantize_and_render(Eigen::Map<const matrix<symbol_type>>(s.data(), rows, d),
                                 opt.render_length.value_or(natural > 0 ? natural : *expected_horizon));
  }

  // The longest chunk decode and encode accept: the limit, or this tokenizer's own longest chunk if longer.
  [[nodiscard]] index max_chunk_rows(const acttok::limits& lim) const {
    return std::max<index>(lim.chunk_length, chunker_.max_length());
  }

  // Options are the caller's, not the model's: out of range is invalid_input, even from try_decode.
  void check_decode_options(const decode_options& opt) const {
    constexpr const char* where = "tokenizer::decode";
    const index max_rows = max_chunk_rows(opt.limits);
    if (opt.horizon && (*opt.horizon < 1 || *opt.horizon > max_rows))
      detail::raise<invalid_input>(where, ": horizon is ", *opt.horizon, ", expected in [1, ", max_rows,
                                   "] (acttok::limits::chunk_length)");
    if (opt.dims) detail::check_limit<invalid_input>(*opt.dims, opt.limits.dims, where, "dims", "dims");
    if (opt.dims && *opt.dims > 0 && dims_ > 0 && *opt.dims != dims_)
      detail::raise<invalid_input>(where, ": dims is ", *opt.dims, ", but the tokenizer was fitted on D = ", dims_,
                                   " (decode_options::dims is for a tokenizer that accepts any D)");
    if (opt.render_length)
      detail::check_limit<invalid_input>(*opt.render_length, opt.limits.render_length, where, "render_length",
                                         "render_length");
  }

  static void note(decode_report& rep, decode_reason kind, std::string message) {
    if (rep.reason != decode_reason::none) return;  // the first problem is the one reported
    rep.reason = kind;
    rep.message = std::move(message);
  }

  static void check_hold_action(const decode_options& opt, index d) {
    if (static_cast<index>(opt.hold_action.size()) != d)
      detail::raise<invalid_input>("tokenizer::decode: decode_mode::hold needs decode_options::hold_action, the last "
                                   "good action of the previous chunk: it has ",
                                   opt.hold_action.size(), " values, expected D = ", d);
    for (std::size_t i = 0; i < opt.hold_action.size(); ++i)
      if (!std::isfinite(opt.hold_action[i]))
        detail::raise<invalid_input>("tokenizer::decode: decode_options::hold_action[", i, "] is ",
                                     opt.hold_action[i], ", expected a finite value");
  }

  [[nodiscard]] index default_horizon(const decode_options& opt) const {
    return opt.horizon.value_or(chunker_.max_length());
  }

  [[nodiscard]] matrix_d render(const matrix_d& coeffs, index length) const {
    return normalizer_.denormalize(transform_.inverse(coeffs, length));
  }

  // Symbols a codec accepted may still be invalid for the quantizer (e.g. bin 0 where OpenVLA's bins start at 1):
  // its decode_error becomes the failure, so try_decode never throws on bad code.
  [[nodiscard]] result<matrix_d> dequantize_and_render(const Eigen::Ref<const matrix<symbol_type>>& symbols,
                                                       index length) const {
    matrix_d coeffs;
    try {
      coeffs = quantizer_.dequantize(symbols);
    } catch (const decode_error& e) {
      return failure{e.what(), decode_reason::invalid_symbol};
    }
    matrix_d actions = render(coeffs, length);
    // Finite but huge code values (a model's output is untrusted) can overflow the inverse transform or the
    // denormalization: never hand back infinite actions as if they were a trajectory.
    if (const auto at = detail::first_non_finite(actions)) [[unlikely]]
      return fail_as(decode_reason::non_finite, "tokenizer::decode: the code renders to a non-finite action (",
                     actions(at->first, at->second), " at row ", at->first, ", dim ", at->second,
                     "): its values are beyond what the transform and normalizer can represent");
    return actions;
  }

  [[no_unique_address]] N normalizer_{};
  [[no_unique_address]] K chunker_{};
  [[no_unique_address]] T transform_{};
  [[no_unique_address]] Q quantizer_{};
  C codec_{};
  index dims_ = 0;
  bool fitted_ = false;
};

}  // namespace acttok

/// The class of the tokenizer type `Tok` with the tag given after it (void: the tokenizer itself), spelled as an
/// explicit instantiation must spell it (the template's name and arguments, not an alias).
#define ACTTOK_DETAIL_TOKENIZER_CLASS(Tok, ...)                                                                        \
  ::acttok::tokenizer<Tok::normalizer_type, Tok::chunker_type, Tok::transform_type, Tok::quantizer_type,               \
                      Tok::codec_type, __VA_ARGS__>

/// Written after each built-in paradigm's alias: under ACTTOK_EXTERN_TEMPLATES (acttok/extern_templates.hpp) it
/// declares the alias's class `extern template`, so that a translation unit using it (acttok::fast, …) leaves its
/// members to the file that writes ACTTOK_INSTANTIATE_PARADIGMS(); elsewhere it declares nothing.
#ifdef ACTTOK_EXTERN_TEMPLATES
#define ACTTOK_DETAIL_EXTERN_TOKENIZER(Tok) extern template class ACTTOK_DETAIL_TOKENIZER_CLASS(Tok, void)
#else
#define ACTTOK_DETAIL_EXTERN_TOKENIZER(Tok) static_assert(true, "ACTTOK_DETAIL_EXTERN_TOKENIZER() takes a semicolon")
#endif
