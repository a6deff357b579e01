// SPDX-License-Identifier: Apache-2.0
// acttok: the Codec role (flattened symbols ↔ code: token ids, or reals for continuous codes).
#pragma once

#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <concepts>
#include <optional>
#include <span>
#include <vector>

namespace acttok {

/// What a codec learns from besides the symbol sequences themselves.
struct codec_fit_context {
  index dims = 0;                         // D: a sequence is R·D symbols, row-major over [R, D]
  std::optional<symbol_range> alphabet;   // the quantizer's fitted range, for discrete symbols
  unsigned threads = 0;                   // worker threads; 0 means std::thread::hardware_concurrency()
};

/// A Codec turns one chunk's flattened symbols (row-major over [R, D]) into a code and back.
/// Optional: FittableCodec (fit on the training sequences), ReferenceDecodingCodec (the reference's lenient decode).
template <class C>
concept Codec = std::copy_constructible<C> && Serializable<C> &&
  requires {
    typename C::symbol_type;  // must equal the quantizer's symbol_type
    typename C::code_type;    // token_id for discrete codes, double for continuous ones
  } &&
  requires(const C c, std::span<const typename C::symbol_type> symbols, std::span<const typename C::code_type> code) {
    { c.encode(symbols) } -> std::same_as<std::vector<typename C::code_type>>;
    // never throws on bad code: model output is untrusted; the reason says what and where
    { c.try_decode(code) } -> std::same_as<result<std::vector<typename C::symbol_type>>>;
  };

// Optional hooks the tokenizer uses when a codec has them.

/// A codec that learns from the training chunks' symbol sequences (a BPE vocabulary, VQ codebooks).
template <class C>
concept FittableCodec =
  requires(C c, const std::vector<std::vector<typename C::symbol_type>>& sequences, const codec_fit_context& ctx) {
    c.fit(sequences, ctx);
  };

/// A codec with the reference implementation's lenient decode (decode_mode::reference and relaxed use it).
template <class C>
concept ReferenceDecodingCodec = requires(const C c, std::span<const typename C::code_type> code) {
  c.decode_reference(code);
};

/// A codec whose code is token ids from a finite vocabulary [0, vocab_size()).
template <class C>
concept DiscreteCodec = Codec<C> && std::same_as<typename C::code_type, token_id> &&
  requires(const C c) {
    { c.vocab_size() } -> std::convertible_to<std::int64_t>;
  };

}  // namespace acttok
