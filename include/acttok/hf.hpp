// SPDX-License-Identifier: Apache-2.0
// acttok: FAST in its Hugging Face compatible mode — the alias, and import/export of Hugging Face directories.
#pragma once

#include "acttok/chunk/fixed.hpp"
#include "acttok/codec/hf/files.hpp"
#include "acttok/codec/hf_bpe.hpp"
#include "acttok/normalize/identity.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/registry/options.hpp"
#include "acttok/tokenizer.hpp"
#include "acttok/transform/scipy_dct.hpp"

#include <filesystem>
#include <string_view>

namespace acttok {

/// FAST exactly as the reference Python processor (physical-intelligence/fast): SciPy's DCT bit for bit in the input's
/// precision (scipy_dct2, so ids agree with the reference's even at rounding ties), np.around, the clamp below
/// min_token, chr mapping, byte-level BPE with the GPT-2 pre-split. No normalizer (the reference expects normalized
/// input; openpi normalizes outside). Encoding never checks an alphabet: like the
/// reference it clamps below min_token and has no upper clamp (code points the reference would crash on are an
/// invalid_input).
/// @see docs/hf-compatibility.md, docs/hf-exactness.md
using fast_hf = tokenizer<identity_normalizer, fixed_chunker, scipy_dct2, scale_round, hf_bpe>;
ACTTOK_DETAIL_EXTERN_TOKENIZER(fast_hf);

struct fast_hf_options {
  index horizon = 10;              ///< T of the training chunks (and the decode horizon written to processor_config)
  index stride = 1;
  double scale = 10.0;             ///< γ
  std::int64_t vocab_size = 1024;  ///< fit()'s vocab_size (the alphabet counts toward it)
};

/// A Hugging Face compatible FAST to fit: `fit` reproduces the reference `fit()` (ByteLevel BPE, initial alphabet
/// chr(0 … max−min), min_frequency 2, ties to the smaller id pair).
template <class = void>
[[nodiscard]] inline fast_hf make_fast_hf(const fast_hf_options& o = {}) {
  hf_bpe_options codec;
  codec.vocab_size = o.vocab_size;
  return fast_hf(identity_normalizer{}, fixed_chunker(o.horizon, o.stride), scipy_dct2{},
                 scale_round(o.scale, out_of_range::unchecked), hf_bpe(codec));
}

/// Loads a Hugging Face FAST directory (tokenizer.json + processor_config.json [+ tokenizer_config.json]).
/// The decode horizon is the config's time_horizon, else `default_horizon`; D is the config's action_dim, else
/// any (decode then needs decode_options::dims, as the reference needs action_dim).
/// `lim` bounds the files (size, nesting, ids), the time_horizon (chunk_length) and the action_dim (dims).
/// @throws format_error naming the file and the field
template <class = void>
[[nodiscard]] inline fast_hf import_hf(const std::filesystem::path& dir, index default_horizon = 10,
                                       const limits& lim = {}) {
  auto files = hf::read_directory(dir, lim);
  const std::string where = "import_hf: " + (dir / "processor_config.json").string();
  if (files.config.time_horizon)
    detail::check_limit<format_error>(*files.config.time_horizon, lim.chunk_length, where, "field 'time_horizon'",
                                      "chunk_length");
  if (files.config.action_dim)
    detail::check_limit<format_error>(*files.config.action_dim, lim.dims, where, "field 'action_dim'", "dims");
  const index horizon = files.config.time_horizon.value_or(default_horizon);
  fast_hf tok(identity_normalizer{}, fixed_chunker(horizon, 1), scipy_dct2{},
              scale_round(files.config.scale, out_of_range::unchecked), std::move(files.codec));
  tok.assume_fitted(files.config.action_dim.value_or(0));
  return tok;
}

/// Writes a fitted Hugging Face compatible FAST as a directory the Python reference and the `tokenizers` engine load.
/// @throws invalid_input if the tokenizer is not fitted; error if writing fails (each file is written atomically)
template <class = void>
inline void export_hf(const fast_hf& tok, const std::filesystem::path& dir) {
  if (!tok.fitted()) detail::raise<invalid_input>("export_hf: the tokenizer is not fitted");
  hf_fast_config config;
  config.scale = tok.quantizer().scale();
  config.vocab_size = tok.codec().options().vocab_size;
  config.min_token = tok.codec().min_token();
  config.time_horizon = tok.chunker().horizon();
  if (tok.dims() > 0) config.action_dim = tok.dims();
  hf::write_directory(dir, tok.codec(), config);
}

/// The Hugging Face compatible FAST in the paradigm registry; it also loads Hugging Face FAST directories.
struct fast_hf_paradigm {
  static constexpr std::string_view name = "fast-hf";
  static constexpr std::string_view summary = "FAST exactly as the Hugging Face processor (byte-level BPE, its files)";
  using tokenizer_type = fast_hf;
  using options_type = fast_hf_options;
  template <class = void>
  [[nodiscard]] static fast_hf make(const fast_hf_options& o) { return make_fast_hf(o); }
  template <class F>
  static void fields(fast_hf_options& o, F&& f) {
    f("horizon", o.horizon, "T of the training chunks (and the decode horizon of the exported files)");
    f("stride", o.stride, "training chunks start every stride steps");
    f("scale", o.scale, "γ");
    f("vocab_size", o.vocab_size, "BPE vocabulary, alphabet included");
  }
  /// A directory holding tokenizer.json + processor_config.json.
  template <class = void>
  [[nodiscard]] static fast_hf load_directory(const std::filesystem::path& dir) { return import_hf(dir); }
};

}  // namespace acttok
