// SPDX-License-Identifier: Apache-2.0
// acttok: the Hugging Face compatible BPE codec (FAST's chr mapping, GPT-2 split, byte-level BPE), bit for bit.
#pragma once

#include "acttok/codec/concepts.hpp"
#include "acttok/codec/detail/bpe_engine.hpp"
#include "acttok/codec/hf/byte_level.hpp"
#include "acttok/codec/hf/clean_up.hpp"
#include "acttok/codec/hf/piece_cache.hpp"
#include "acttok/codec/hf/pretokenizer.hpp"
#include "acttok/codec/hf/training_words.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace acttok {

/// Training settings of `hf_bpe::fit`. The defaults are the reference FAST `fit()`'s BpeTrainer arguments.
struct hf_bpe_options {
  std::int64_t vocab_size = 1024;      ///< target vocabulary size; the alphabet counts toward it and is never cut
  std::uint64_t min_frequency = 2;     ///< stop when the best pair count is below it
  std::size_t max_token_length = 10000;  ///< BpeTrainer max_token_length (chars); 0 = unlimited
  /// true: initial alphabet chr(0 … max−min) plus the byte-level chars seen, as FAST's fit() passes it.
  /// false: only the chars seen, as a default `BpeTrainer` (what Tokenizer.train(files) without a trainer uses).
  bool full_alphabet = true;
};

/// What encode does with a character whose byte-level chars are not in the vocabulary (a coefficient beyond the
/// range the tokenizer was fitted on, when that range is narrow).
enum class hf_unknown_chars {
  skip,   ///< drop it silently, as the reference (the engine's BPE without an unk token) does; the default
  error,  ///< invalid_input naming the character, its symbol and its position; chosen by name
};

/// Tokenizer-level flags of a Hugging Face tokenizer that change encode or decode.
struct hf_bpe_flags {
  bool ignore_merges = false;                 ///< BPE `ignore_merges`: a piece that is itself in the vocab is one id
  bool clean_up_tokenization_spaces = false;  ///< transformers' decode clean-up (" ." → "." …); fit() sets false
  hf_unknown_chars unknown_chars = hf_unknown_chars::skip;  ///< acttok's own; not a Hugging Face setting
};

namespace policy {
/// Hugging Face compatible codec: reproduces FAST's `bpe_tokenizer(token_str)["input_ids"]` and `decode` exactly.
///
/// Encode (flattened symbols, row-major over [T, D], as FAST's `elem.flatten()`):
///   1. each symbol x becomes the code point `chr(max(x − min_token, 0))` — values below min_token go to chr(0),
///      which is the reference's documented clamp, not acttok's choice; an offset in U+D800..U+DFFF or beyond
///      U+10FFFF is `invalid_input` (the reference crashes there: lone surrogate / `chr` ValueError);
///   2. the GPT-2 regex split over code points (`hf::split_gpt2`), each piece's UTF-8 bytes mapped to byte-level chars;
///   3. each char is looked up in the vocab; **chars not in the vocab are skipped**, exactly as the engine's BPE model
///      does without an unk token (models/bpe/model.rs `merge_word`) — e.g. a byte never seen in training;
///   4. merges by rank within each piece (the shared engine, = HF `Word::merge_all`); a piece's ids are kept in a
///      per-thread cache (hf::piece_cache, 10,000 pieces per codec, like the engine's word cache), since action
///      strings repeat their pieces.
///
/// Decode: ids → token strings → ByteLevel decoder (per token: bytes when every char is byte-level, else the token's
/// own UTF-8) → UTF-8 → code points → + min_token. `try_decode` is strict (unknown/negative id, invalid UTF-8 fail
/// with the position); `decode_reference` is the engine's lenient behaviour (unknown ids dropped, invalid UTF-8 →
/// U+FFFD) for the tokenizer's "reference" and "relaxed" modes.
///
/// Ids are the Hugging Face ids of the vocab, so a model trained on the reference emits the same ids.
/// @see docs/hf-compatibility.md (encode, decode, fit() and the reference's quirks)
template <class V = void>
class hf_bpe {
  using json = lazy_t<V, acttok::json>;  // member bodies that build or read JSON are compiled where they are used

 public:
  using symbol_type = symbol;
  using code_type = token_id;
  static constexpr std::string_view kind = "hf_bpe";

  /// Unfitted, with the reference fit() settings.
  hf_bpe() { rebuild({}, {}, "hf_bpe"); }

  /// Unfitted, with the given training settings.
  /// @throws invalid_input if vocab_size < 1
  explicit hf_bpe(const hf_bpe_options& opt) : opt_(opt) {
    if (opt.vocab_size < 1) detail::raise<invalid_input>("hf_bpe: vocab_size is ", opt.vocab_size, ", expected >= 1");
    rebuild({}, {}, "hf_bpe");
  }

  /// From a vocabulary and merges, as in a tokenizer.json (`model.vocab`, `model.merges`).
  /// @param min_token  the processor's min_token (symbol of chr(0))
  /// @param vocab      (token string, id) pairs; ids unique and >= 0, strings unique, non-empty, valid UTF-8
  /// @param merges     (left, right) token strings in rank order; both and their concatenation must be in `vocab`
  /// @param where      prefix for messages (e.g. "read_tokenizer_json: model")
  /// @throws format_error naming the entry (`<where>.vocab[...]`, `<where>.merges[i]`) when the data is malformed
  hf_bpe(symbol min_token, const std::vector<std::pair<std::string, token_id>>& vocab,
         const std::vector<std::pair<std::string, std::string>>& merges, hf_bpe_flags flags = {},
         std::string_view where = "hf_bpe")
      : min_token_(min_token), flags_(flags) {
    rebuild(vocab, merges, where);
  }

  // ---- fitting ---------------------------------------------------------------------------------------------------

  /// Trains exactly like FAST's `fit()`: min_token = the alphabet's lo (ctx.alphabet, the quantizer's [min, max] of
  /// the rounded coefficients; else the min and max of `sequences`); every sequence becomes one chunk string,
  /// pre-tokenized, its pieces counted as words; BpeTrainer with initial alphabet chr(0 … max−min) (plus the seen
  /// byte-level chars, sorted by code point), min_frequency 2, vocab_size counting the alphabet, max_token_length
  /// 10000 (see hf_bpe_options).
  /// @throws invalid_input if there are no symbols, max − min > vocab_size (the reference's assert), the alphabet
  ///         would contain surrogates (max − min >= 0xD800), or a symbol's offset is not a scalar value
  void fit(const std::vector<std::vector<symbol>>& sequences, const codec_fit_context& ctx) {
    constexpr std::string_view where = "hf_bpe::fit";
    symbol_range range;
    if (ctx.alphabet && !ctx.alphabet->empty()) {
      range = *ctx.alphabet;
    } else {
      range = symbol_range{std::numeric_limits<symbol>::max(), std::numeric_limits<symbol>::min()};
      for (const auto& s : sequences)
        for (const symbol v : s) {
          range.lo = std::min(range.lo, v);
          range.hi = std::max(range.hi, v);
        }
      if (range.empty()) detail::raise<invalid_input>(where, ": no symbols to fit on (and no alphabet in the context)");
    }
    const std::int64_t span = std::int64_t{range.hi} - range.lo;
    if (opt_.full_alphabet && span > opt_.vocab_size)
      detail::raise<invalid_input>(where, ": the symbol range [", range.lo, ", ", range.hi, "] needs ", span + 1,
                                   " alphabet entries, but vocab_size is ", opt_.vocab_size,
                                   " (the reference asserts max - min <= vocab_size)");
    if (opt_.full_alphabet && span >= 0xD800)
      detail::raise<invalid_input>(where, ": the symbol range [", range.lo, ", ", range.hi,
                                   "] would put surrogate code points (U+D800..) in the initial alphabet; expected "
                                   "max - min < 55296");
    min_token_ = range.lo;

    // Words: the pieces of every chunk string, counted (BpeTrainer::feed); alphabet ids 0..A−1 by code point.
    const auto text_of = [&](std::size_t q, std::vector<char32_t>& text) {
      to_code_points(sequences[q], text, where, q);
    };
    auto [alphabet, words] = hf::count_training_words(
        sequences.size(), text_of, opt_.full_alphabet ? std::optional<std::int64_t>(span) : std::nullopt);

    detail::bpe_train_options train;
    train.vocab_size = opt_.vocab_size;
    train.min_frequency = opt_.min_frequency;
    train.max_token_length = opt_.max_token_length;
    train.threads = ctx.threads;
    const auto model = detail::train_bpe(words, token_id(alphabet.size()), train);

    // Vocab strings: alphabet chars, then each new token as left + right in creation order.
    std::vector<std::pair<std::string, token_id>> vocab;
    std::vector<std::string> strings;
    for (const char32_t c : alphabet) {
      std::string s;
      hf::append_utf8(c, s);
      strings.push_back(s);
    }
    std::vector<std::pair<std::string, std::string>> merges;
    for (const auto& m : model.merges()) {
      if (m.result == token_id(strings.size())) strings.push_back(strings[std::size_t(m.left)] + strings[std::size_t(m.right)]);
      merges.emplace_back(strings[std::size_t(m.left)], strings[std::size_t(m.right)]);
    }
    for (std::size_t i = 0; i < strings.size(); ++i) vocab.emplace_back(strings[i], token_id(i));
    rebuild(vocab, merges, where);
  }

  // ---- encode / decode -------------------------------------------------------------------------------------------

  /// Token ids of one chunk's flattened symbols (see the class comment for the exact pipeline).
  /// @throws invalid_input naming the symbol and its index when its offset x − min_token is a surrogate
  ///         (U+D800..U+DFFF) or beyond U+10FFFF; with flags().unknown_chars == error, also naming the character,
  ///         its symbol and index when its bytes are not in the vocabulary (the reference drops such characters)
  [[nodiscard]] std::vector<token_id> encode(std::span<const symbol> symbols) const {
    std::vector<token_id> out;
    out.reserve(symbols.size());
    encode_scratch& scratch = this_thread_scratch();
    scratch.text.clear();
    to_code_points(symbols, scratch.text, "hf_bpe::encode", std::nullopt);
    encode_code_points(scratch.text, out, "hf_bpe::encode", scratch);
    return out;
  }

  /// Token ids of a string of code points (the chunk string itself); for tests and tools.
  /// Precondition: every code point is a scalar value (checked: invalid_input).
  [[nodiscard]] std::vector<token_id> encode_text(std::span<const char32_t> text) const {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (!hf::is_scalar_value(std::uint32_t(text[i])))
        detail::raise<invalid_input>("hf_bpe::encode_text: code point ", std::uint32_t(text[i]), " at index ", i,
                                     " is not a Unicode scalar value");
    std::vector<token_id> out;
    encode_code_points(text, out, "hf_bpe::encode_text", this_thread_scratch());
    return out;
  }

  /// Strict decode: symbols of `code`, or a failure naming the first unknown or negative id and its position, or the
  /// byte offset of invalid UTF-8 in the decoded bytes. On valid code this equals the reference exactly.
  [[nodiscard]] result<std::vector<symbol>> try_decode(std::span<const token_id> code) const {
    std::string bytes;
    for (std::size_t i = 0; i < code.size(); ++i) {
      const token_id id = code[i];
      if (id < 0 || std::size_t(id) >= present_.size() || !present_[std::size_t(id)])
        return fail_as(decode_reason::invalid_token, "hf_bpe::try_decode: token id ", id, " at position ", i,
                       " is outside the vocabulary (ids [0, ", present_.size(), ")",
                       (id >= 0 && std::size_t(id) < present_.size() ? ", this id is unused" : ""), ")");
      bytes += token_bytes(id);
    }
    std::vector<char32_t> text;
    const std::size_t bad = hf::decode_utf8(bytes, text);
    if (bad != std::string_view::npos)
      return fail_as(decode_reason::invalid_utf8,
                     "hf_bpe::try_decode: the decoded bytes are not valid UTF-8 at byte offset ", bad, " (byte 0x",
                     hex(std::uint8_t(bytes[bad])), ", ", bytes.size(), " bytes in all)");
    return to_symbols(text, "hf_bpe::try_decode");
  }

  /// Decode exactly as the reference engine (`Tokenizer::decode` + ByteLevel decoder + transformers): ids outside
  /// the vocabulary are dropped, invalid UTF-8 becomes U+FFFD (symbol 65533 + min_token). Negative ids are a failure
  /// (the reference raises OverflowError converting them to u32, and then returns zeros: the caller's choice).
  [[nodiscard]] result<std::vector<symbol>> decode_reference(std::span<const token_id> code) const {
    std::string bytes;
    for (std::size_t i = 0; i < code.size(); ++i) {
      const token_id id = code[i];
      if (id < 0)
        return fail_as(decode_reason::invalid_token, "hf_bpe::decode_reference: token id ", id, " at position ", i,
                    " is negative (the reference raises OverflowError)");
      if (std::size_t(id) >= present_.size() || !present_[std::size_t(id)]) continue;  // filter_map(id_to_token)
      bytes += token_bytes(id);
    }
    std::vector<char32_t> text;
    hf::decode_utf8_lossy(bytes, text);
    return to_symbols(text, "hf_bpe::decode_reference");
  }

  // ---- the model -------------------------------------------------------------------------------------------------

  /// Number of ids [0, vocab_size()): the largest id + 1 (equals the vocab size for contiguous ids, as fit() makes).
  [[nodiscard]] std::int64_t vocab_size() const noexcept { return std::int64_t(present_.size()); }
  /// The symbol of chr(0).
  [[nodiscard]] symbol min_token() const noexcept { return min_token_; }
  /// Sets the symbol of chr(0) (tokenizer.json does not hold it; processor_config.json does).
  void set_min_token(symbol m) noexcept { min_token_ = m; }
  [[nodiscard]] const hf_bpe_options& options() const noexcept { return opt_; }
  [[nodiscard]] const hf_bpe_flags& flags() const noexcept { return flags_; }
  void set_flags(hf_bpe_flags f) noexcept {
    flags_ = f;
    cache_owner_.renew();  // ignore_merges and unknown_chars change what a piece encodes to
  }
  /// Whether `id` names a token.
  [[nodiscard]] bool has_token(token_id id) const noexcept {
    return id >= 0 && std::size_t(id) < present_.size() && present_[std::size_t(id)];
  }
  /// The token string (UTF-8, byte-level chars) of `id`. @throws invalid_input if !has_token(id)
  [[nodiscard]] const std::string& token(token_id id) const {
    if (!has_token(id))
      detail::raise<invalid_input>("hf_bpe::token: id ", id, " is not in the vocabulary [0, ", present_.size(), ")");
    return tokens_[std::size_t(id)];
  }
  /// The id of token string `s`, if any.
  [[nodiscard]] std::optional<token_id> id_of(std::string_view s) const {
    const auto it = ids_.find(std::string(s));
    if (it == ids_.end()) return std::nullopt;
    return it->second;
  }
  /// The merges as (left, right) ids in rank order, as written to tokenizer.json.
  [[nodiscard]] const std::vector<std::pair<token_id, token_id>>& merges() const noexcept { return merges_; }

  // ---- serialization ---------------------------------------------------------------------------------------------

  /// {"kind", "min_token", "vocab": [token by id, null for unused ids], "merges": [[left id, right id], …],
  ///  "ignore_merges", "clean_up_tokenization_spaces", "options": {…}}
  [[nodiscard]] json to_json() const {
    json vocab = json::array();
    for (std::size_t i = 0; i < tokens_.size(); ++i) vocab.push_back(present_[i] ? json(tokens_[i]) : json(nullptr));
    json merges = json::array();
    for (const auto& [l, r] : merges_) merges.push_back(json::array({l, r}));
    json j{{"kind", kind},
                {"min_token", min_token_},
                {"vocab", std::move(vocab)},
                {"merges", std::move(merges)},
                {"ignore_merges", flags_.ignore_merges},
                {"clean_up_tokenization_spaces", flags_.clean_up_tokenization_spaces},
                {"options",
                 {{"vocab_size", opt_.vocab_size},
                  {"min_frequency", opt_.min_frequency},
                  {"max_token_length", opt_.max_token_length},
                  {"full_alphabet", opt_.full_alphabet}}}};
    if (flags_.unknown_chars == hf_unknown_chars::error) j["unknown_chars"] = "error";
    return j;
  }

  /// Inverse of to_json. @throws format_error naming the field
  [[nodiscard]] static hf_bpe from_json(const json& j) {
    constexpr std::string_view where = "hf_bpe::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    // get_field, not j.at: a missing or non-object "options" must be a format_error, not json::out_of_range
    const auto o = detail::get_field<json>(j, where, "options");
    if (!o.is_object()) detail::raise<format_error>(where, ": field 'options' is ", o.type_name(), ", expected an object");
    constexpr std::string_view in_options = "hf_bpe::from_json: options";
    hf_bpe_options opt;
    opt.vocab_size = detail::get_field<std::int64_t>(o, in_options, "vocab_size");
    if (opt.vocab_size < 1)
      detail::raise<format_error>(in_options, ": field 'vocab_size' is ", opt.vocab_size, ", expected >= 1");
    opt.min_frequency = detail::get_field<std::uint64_t>(o, in_options, "min_frequency");
    opt.max_token_length = detail::get_field<std::size_t>(o, in_options, "max_token_length");
    opt.full_alphabet = detail::get_field<bool>(o, in_options, "full_alphabet");
    const auto vocab_j = detail::get_field<json>(j, where, "vocab");
    const auto merges_j = detail::get_field<json>(j, where, "merges");
    if (!vocab_j.is_array()) detail::raise<format_error>(where, ": field 'vocab' must be an array of strings");
    if (!merges_j.is_array()) detail::raise<format_error>(where, ": field 'merges' must be an array of id pairs");
    std::vector<std::pair<std::string, token_id>> vocab;
    std::vector<std::string> by_id(vocab_j.size());
    for (std::size_t i = 0; i < vocab_j.size(); ++i) {
      if (vocab_j[i].is_null()) continue;
      if (!vocab_j[i].is_string())
        detail::raise<format_error>(where, ": vocab[", i, "] is ", vocab_j[i].type_name(), ", expected a string");
      by_id[i] = vocab_j[i].template get<std::string>();
      vocab.emplace_back(by_id[i], token_id(i));
    }
    std::vector<std::pair<std::string, std::string>> merges;
    for (std::size_t i = 0; i < merges_j.size(); ++i) {
      const json& m = merges_j[i];
      if (!m.is_array() || m.size() != 2 || !m[0].is_number_integer() || !m[1].is_number_integer())
        detail::raise<format_error>(where, ": merges[", i, "] must be a pair of ids");
      const auto l = m[0].template get<std::int64_t>(), r = m[1].template get<std::int64_t>();
      for (const auto v : {l, r})
        if (v < 0 || std::size_t(v) >= by_id.size() || vocab_j[std::size_t(v)].is_null())
          detail::raise<format_error>(where, ": merges[", i, "] names id ", v, ", which is not in the vocab");
      merges.emplace_back(by_id[std::size_t(l)], by_id[std::size_t(r)]);
    }
    hf_bpe out(opt);
    out.min_token_ = detail::get_field<symbol>(j, where, "min_token");
    out.flags_.ignore_merges = detail::get_field<bool>(j, where, "ignore_merges");
    out.flags_.clean_up_tokenization_spaces = detail::get_field<bool>(j, where, "clean_up_tokenization_spaces");
    if (j.contains("unknown_chars")) {  // written only when not the default, so older files read as before
      const auto mode = detail::get_field<std::string>(j, where, "unknown_chars");
      if (mode == "error") out.flags_.unknown_chars = hf_unknown_chars::error;
      else if (mode != "skip")
        detail::raise<format_error>(where, ": field 'unknown_chars' is '", mode, "', expected skip or error");
    }
    out.rebuild(vocab, merges, "hf_bpe::from_json");
    return out;
  }

 private:
  [[noreturn]] void unknown_char(std::string_view where, char32_t c, std::size_t k, std::uint8_t byte) const {
    char cp[16];
    std::snprintf(cp, sizeof cp, "U+%04X", static_cast<unsigned>(c));
    detail::raise<invalid_input>(where, ": character ", cp, " (symbol ", std::int64_t{c} + min_token_, ") at index ",
                                 k, " has byte 0x", hex(byte), ", whose byte-level char is not in the vocabulary; the ",
                                 "reference drops it silently (hf_unknown_chars::skip), so the tokenizer was fitted ",
                                 "on a narrower range than this chunk's symbols");
  }

  [[nodiscard]] static std::string hex(std::uint8_t b) {
    constexpr char digits[] = "0123456789ABCDEF";
    return std::string{digits[b >> 4], digits[b & 15]};
  }

  [[nodiscard]] std::string_view token_bytes(token_id id) const noexcept {
    const auto i = std::size_t(id);
    return std::string_view(decoded_).substr(decoded_offsets_[i], decoded_offsets_[i + 1] - decoded_offsets_[i]);
  }

  // chr(max(x − min_token, 0)) for every symbol, with the reference's crash cases as invalid_input.
  void to_code_points(std::span<const symbol> symbols, std::vector<char32_t>& out, std::string_view where,
                      std::optional<std::size_t> sequence) const {
    for (std::size_t i = 0; i < symbols.size(); ++i) {
      const std::int64_t offset = std::max<std::int64_t>(std::int64_t{symbols[i]} - min_token_, 0);
      if (offset > 0x10FFFF || (offset >= 0xD800 && offset <= 0xDFFF)) {
        if (sequence)
          detail::raise<invalid_input>(where, ": symbol ", symbols[i], " at index ", i, " of sequence ", *sequence,
                                       " maps to code point ", offset, " (symbol - min_token ", min_token_, "), ",
                                       offset > 0x10FFFF ? "beyond U+10FFFF" : "a surrogate in U+D800..U+DFFF",
                                       "; expected symbols in [min_token, min_token + 55295] or [min_token + 57344, "
                                       "min_token + 1114111]");
        detail::raise<invalid_input>(where, ": symbol ", symbols[i], " at index ", i, " maps to code point ", offset,
                                     " (symbol - min_token ", min_token_, "), ",
                                     offset > 0x10FFFF ? "beyond U+10FFFF" : "a surrogate in U+D800..U+DFFF",
                                     "; expected symbols in [min_token, min_token + 55295] or [min_token + 57344, "
                                     "min_token + 1114111]");
      }
      out.push_back(char32_t(offset));
    }
  }

  // Per-thread scratch of encode, reused across pieces and chunks and taken once per chunk: in a shared library
  // every access to a thread_local is a call.
  struct encode_scratch {
    std::vector<char32_t> text;
    std::vector<std::uint8_t> bytes;  // a piece's UTF-8
    std::vector<token_id> base;
    std::string piece_string;
  };
  [[nodiscard]] static encode_scratch& this_thread_scratch() {
    thread_local encode_scratch scratch;
    return scratch;
  }

  void encode_code_points(std::span<const char32_t> text, std::vector<token_id>& out, std::string_view where,
                          encode_scratch& scratch) const {
    // the thread's piece cache for this codec state (the engine's BPE caches words too)
    hf::piece_cache<V>& cache = hf::piece_cache<V>::for_owner(cache_owner_);
    hf::split_gpt2(text, [&](std::size_t first, std::size_t last) {
      scratch.bytes.resize(4 * (last - first));
      std::size_t size = 0;
      for (std::size_t k = first; k < last; ++k)
        size += std::size_t(hf::utf8_bytes(text[k], scratch.bytes.data() + size));
      const std::span<const std::uint8_t> bytes(scratch.bytes.data(), size);
      // a piece of one byte is its own token already; one too long for the cache is not keyed
      const bool cacheable = size > 1 && size <= hf::piece_cache<V>::max_piece_bytes;
      const std::string_view key(reinterpret_cast<const char*>(bytes.data()), size);
      if (cacheable) {
        if (const auto hit = cache.find(key)) {
          out.insert(out.end(), hit->begin(), hit->end());
          return;
        }
      }
      const std::size_t at = out.size();
      encode_piece(text, first, bytes, out, where, scratch);
      if (cacheable) cache.insert(key, std::span<const token_id>(out).subspan(at));
    });
  }

  // One pre-tokenized piece starting at text[first], its UTF-8 `bytes`: their byte-level ids merged by the engine
  // (or, with ignore_merges, the piece's own vocab entry).
  void encode_piece(std::span<const char32_t> text, std::size_t first, std::span<const std::uint8_t> bytes,
                    std::vector<token_id>& out, std::string_view where, encode_scratch& scratch) const {
    std::vector<token_id>& base = scratch.base;
    base.clear();
    for (std::size_t b = 0; b < bytes.size(); ++b) {
      const token_id id = byte_base_[bytes[b]];
      if (id >= 0) {
        base.push_back(id);
      } else if (flags_.unknown_chars == hf_unknown_chars::error) [[unlikely]] {
        unknown_byte(where, text, first, b, bytes[b]);
      }  // else not in the vocab: skipped, as the engine does without unk
    }
    if (flags_.ignore_merges) {
      // BPE::tokenize_with_cache: a piece that is itself a vocab entry is emitted whole.
      std::string& piece_string = scratch.piece_string;
      piece_string.clear();
      for (const std::uint8_t b : bytes) hf::append_utf8(hf::byte_to_char(b), piece_string);
      if (const auto it = ids_.find(piece_string); it != ids_.end()) {
        out.push_back(it->second);
        return;
      }
    }
    if (base.empty()) return;
    const std::size_t at = out.size();
    model_.encode(base, out);
    for (std::size_t k = at; k < out.size(); ++k) out[k] = hf_of_engine_[std::size_t(out[k])];
  }

  // The character of a piece (starting at text[first]) whose byte at offset `at` of its UTF-8 is not in the vocab.
  [[noreturn]] void unknown_byte(std::string_view where, std::span<const char32_t> text, std::size_t first,
                                 std::size_t at, std::uint8_t byte) const {
    std::uint8_t scratch[4];
    std::size_t k = first;
    for (std::size_t offset = 0;; ++k) {
      offset += std::size_t(hf::utf8_bytes(text[k], scratch));
      if (offset > at) break;
    }
    unknown_char(where, text[k], k, byte);
  }

  [[nodiscard]] result<std::vector<symbol>> to_symbols(std::vector<char32_t>& text, std::string_view where) const {
    if (flags_.clean_up_tokenization_spaces) hf::clean_up_tokenization_spaces(text);
    std::vector<symbol> out;
    out.reserve(text.size());
    for (std::size_t i = 0; i < text.size(); ++i) {
      const std::int64_t v = std::int64_t(text[i]) + min_token_;
      if (v > std::numeric_limits<symbol>::max())
        return fail_as(decode_reason::invalid_symbol, where, ": decoded code point ", std::uint32_t(text[i]),
                       " at position ", i, " plus min_token ", min_token_, " is ", v,
                       ", beyond the symbol range (int32)");
      out.push_back(symbol(v));
    }
    return out;
  }

  // Builds every derived table from (vocab, merges); validates like the engine's BpeBuilder.
  void rebuild(const std::vector<std::pair<std::string, token_id>>& vocab,
               const std::vector<std::pair<std::string, std::string>>& merges, std::string_view where) {
    std::size_t size = 0;
    for (const auto& [s, id] : vocab) {
      if (id < 0) detail::raise<format_error>(where, ".vocab['", s, "']: id ", id, " is negative");
      size = std::max(size, std::size_t(id) + 1);
    }
    std::vector<std::string> tokens(size);
    std::vector<bool> present(size, false);
    std::unordered_map<std::string, token_id> ids;
    ids.reserve(vocab.size());
    for (const auto& [s, id] : vocab) {
      std::vector<char32_t> chars;
      if (s.empty()) detail::raise<format_error>(where, ".vocab: id ", id, " has an empty token string");
      if (hf::decode_utf8(s, chars) != std::string_view::npos)
        detail::raise<format_error>(where, ".vocab: the token of id ", id, " is not valid UTF-8");
      if (present[std::size_t(id)])
        detail::raise<format_error>(where, ".vocab['", s, "']: id ", id, " is also the id of '",
                                    tokens[std::size_t(id)], "'; expected unique ids");
      if (!ids.emplace(s, id).second)
        detail::raise<format_error>(where, ".vocab: token '", s, "' appears twice");
      tokens[std::size_t(id)] = s;
      present[std::size_t(id)] = true;
    }

    // Engine ids: single-char tokens (the only ones a piece starts from) in id order, then merge results in their
    // first appearance in the merge list. For files made by a BpeTrainer this is the identity.
    std::vector<token_id> engine_of_hf(size, -1), hf_of_engine;
    for (std::size_t id = 0; id < size; ++id) {
      if (!present[id]) continue;
      std::vector<char32_t> chars;
      (void)hf::decode_utf8(tokens[id], chars);
      if (chars.size() == 1) {
        engine_of_hf[id] = token_id(hf_of_engine.size());
        hf_of_engine.push_back(token_id(id));
      }
    }
    const auto alphabet = token_id(hf_of_engine.size());
    std::vector<std::pair<token_id, token_id>> hf_merges;
    std::vector<token_id> results;
    hf_merges.reserve(merges.size());
    for (std::size_t i = 0; i < merges.size(); ++i) {
      const auto& [l, r] = merges[i];
      const auto li = ids.find(l), ri = ids.find(r), ci = ids.find(l + r);
      if (li == ids.end())
        detail::raise<format_error>(where, ".merges[", i, "]: left token '", l, "' is not in the vocab");
      if (ri == ids.end())
        detail::raise<format_error>(where, ".merges[", i, "]: right token '", r, "' is not in the vocab");
      if (ci == ids.end())
        detail::raise<format_error>(where, ".merges[", i, "]: the merged token '", l + r, "' is not in the vocab");
      hf_merges.emplace_back(li->second, ri->second);
      results.push_back(ci->second);
      if (engine_of_hf[std::size_t(ci->second)] < 0) {
        engine_of_hf[std::size_t(ci->second)] = token_id(hf_of_engine.size());
        hf_of_engine.push_back(ci->second);
      }
    }
    std::vector<detail::bpe_merge> engine_merges;
    engine_merges.reserve(merges.size());
    for (std::size_t i = 0; i < hf_merges.size(); ++i) {
      const token_id l = engine_of_hf[std::size_t(hf_merges[i].first)];
      const token_id r = engine_of_hf[std::size_t(hf_merges[i].second)];
      // An operand that is neither a single char nor any merge's result never occurs in a word: the merge can never
      // apply, so the engine does not need it (it stays in merges() for writing the file back).
      if (l < 0 || r < 0) continue;
      engine_merges.push_back(detail::bpe_merge{l, r, engine_of_hf[std::size_t(results[i])]});
    }

    std::array<token_id, 256> byte_base{};
    for (unsigned b = 0; b < 256; ++b) {
      std::string s;
      hf::append_utf8(hf::byte_to_char(std::uint8_t(b)), s);
      const auto it = ids.find(s);
      byte_base[b] = it == ids.end() ? -1 : engine_of_hf[std::size_t(it->second)];
    }

    std::string decoded;
    std::vector<std::size_t> offsets{0};
    offsets.reserve(size + 1);
    for (std::size_t id = 0; id < size; ++id) {
      if (present[id]) decoded += hf::byte_level_token_bytes(tokens[id]);
      offsets.push_back(decoded.size());
    }

    try {
      // An empty vocab (an unfitted codec) has no engine: nothing maps to a base id, so it is never called.
      model_ = alphabet > 0 ? detail::bpe_model(alphabet, std::move(engine_merges)) : detail::bpe_model{};
    } catch (const format_error& e) {
      detail::raise<format_error>(where, ".merges: not a merge list the engine can apply: ", e.what());
    }
    tokens_ = std::move(tokens);
    present_ = std::move(present);
    ids_ = std::move(ids);
    merges_ = std::move(hf_merges);
    hf_of_engine_ = std::move(hf_of_engine);
    byte_base_ = byte_base;
    decoded_ = std::move(decoded);
    decoded_offsets_ = std::move(offsets);
    cache_owner_.renew();
  }

  hf_bpe_options opt_{};
  symbol min_token_ = 0;
  hf_bpe_flags flags_{};
  std::vector<std::string> tokens_;                    // by HF id
  std::vector<bool> present_;                          // whether an id names a token
  std::unordered_map<std::string, token_id> ids_;      // token string → HF id
  std::vector<std::pair<token_id, token_id>> merges_;  // HF ids, rank order
  detail::bpe_model model_;                            // over engine ids
  std::vector<token_id> hf_of_engine_;                 // engine id → HF id
  std::array<token_id, 256> byte_base_{};              // byte → engine id of its byte-level char, −1 if absent
  std::string decoded_;                                // ByteLevel-decoded bytes of every id, concatenated
  std::vector<std::size_t> decoded_offsets_;           // id → [offsets[id], offsets[id + 1]) in decoded_
  hf::piece_cache_owner cache_owner_;                  // this state's pieces in each thread's piece_cache
};
}  // namespace policy
using hf_bpe = policy::hf_bpe<>;

static_assert(DiscreteCodec<hf_bpe>);

}  // namespace acttok
