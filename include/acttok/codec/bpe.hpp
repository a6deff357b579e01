// SPDX-License-Identifier: Apache-2.0
// acttok: the native BPE codec: byte-pair encoding directly over integer symbols (no strings, no regex).
#pragma once

#include "acttok/codec/concepts.hpp"
#include "acttok/codec/detail/bpe_engine.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/limits.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok {

namespace policy {
/// BPE over integer symbols: FAST's codec without the string detour. A chunk's flattened symbols (row-major over
/// [R, D]) become base ids `symbol − lo` over the quantizer's fitted range [lo, hi], and each chunk is one word, so
/// merges may span the whole chunk (FAST's strings contain no spaces, so its pre-tokenizer does not split them
/// either). Every symbol of [lo, hi] is in the alphabet, used or not, like FAST's initial alphabet.
///
/// Training is the Hugging Face BpeTrainer's (detail::train_bpe): repeatedly merge the pair with the highest count
/// (overlapping windows count, "aaa" has two (a, a)), ties broken by the smaller (left id, right id); stop at
/// vocab_size, or when the best count is below min_frequency. The same data gives the same merges and a
/// byte-identical to_json().dump(). Encoding applies merges lowest rank first, leftmost first (HF merge_all).
/// @see Pertsch et al. 2025 (FAST), BPE step; tokenizers/src/models/bpe/trainer.rs
template <class = void>
class bpe {
 public:
  using symbol_type = symbol;
  using code_type = token_id;
  static constexpr std::string_view kind = "bpe";

  /// Training settings.
  struct options {
    std::int64_t vocab_size = 1024;  // alphabet + merged tokens; training stops when it is reached
    std::uint64_t min_frequency = 2; // a merge needs a pair seen at least this often (weighted by repeats)
    friend bool operator==(const options&, const options&) = default;
  };

  bpe() = default;
  /// @throws invalid_input  if vocab_size < 1 or does not fit a token id
  explicit bpe(options o) : options_(o) { check_options(o, "bpe::bpe"); }

  /// Learns the merges from training chunks.
  /// @param sequences  each chunk's flattened symbols; identical chunks are counted once with their multiplicity
  /// @param ctx        ctx.alphabet (required) is the quantizer's fitted [lo, hi]; ctx.threads is passed on
  /// @throws invalid_input  if ctx.alphabet is missing or empty, its size exceeds vocab_size, sequences is empty,
  ///                        or a symbol lies outside [lo, hi] (naming the sequence and the position)
  void fit(const std::vector<std::vector<symbol>>& sequences, const codec_fit_context& ctx) {
    const symbol_range range = checked_alphabet(ctx, sequences.empty(), "bpe::fit");
    for (std::size_t s = 0; s < sequences.size(); ++s) check_sequence(sequences[s], s, range, "bpe::fit");
    // Identical chunks become one word with a count (HF's word-count map). Sorting the indices makes the words'
    // order a function of the data alone; the merges do not depend on it anyway.
    std::vector<std::size_t> order(sequences.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return sequences[a] < sequences[b]; });
    std::vector<detail::bpe_word> words;
    for (std::size_t k = 0; k < order.size();) {
      const auto& seq = sequences[order[k]];
      std::size_t same = k + 1;
      while (same < order.size() && sequences[order[same]] == seq) ++same;
      words.push_back(word_of(seq, static_cast<std::uint64_t>(same - k), range));
      k = same;
    }
    train(std::move(words), range, ctx.threads);
  }

  /// Learns the merges from counted sequences (each distinct chunk once, with how often it occurs): the finish of
  /// a split fit (acttok/fit/split.hpp), whose parts count their chunks and merge the counts. The same counts give
  /// the merges and file fit gives on the sequences they count.
  /// @throws invalid_input  like fit, naming the counted sequence by its rank in the sorted counts
  void fit_counts(const std::map<std::vector<symbol>, std::uint64_t>& counts, const codec_fit_context& ctx) {
    const symbol_range range = checked_alphabet(ctx, counts.empty(), "bpe::fit_counts");
    std::vector<detail::bpe_word> words;
    words.reserve(counts.size());
    std::size_t s = 0;
    for (const auto& [seq, n] : counts) {
      check_sequence(seq, s++, range, "bpe::fit_counts");
      words.push_back(word_of(seq, n, range));
    }
    train(std::move(words), range, ctx.threads);
  }

  /// Encodes one chunk's flattened symbols.
  /// @returns  token ids in [0, vocab_size())
  /// @throws invalid_input  if the codec is not fitted, or a symbol lies outside the fitted [lo, hi]
  [[nodiscard]] std::vector<token_id> encode(std::span<const symbol> symbols) const {
    if (!alphabet_) detail::raise<invalid_input>("bpe::encode: the codec is not fitted; call fit or from_json first");
    // per-thread scratch for the base ids: one allocation fewer per chunk (the engine reuses its own buffers too)
    thread_local std::vector<token_id> base;
    base.resize(symbols.size());
    for (std::size_t i = 0; i < symbols.size(); ++i) {
      if (!alphabet_->contains(symbols[i])) [[unlikely]]
        detail::raise<invalid_input>("bpe::encode: symbol ", symbols[i], " at position ", i, " is outside the alphabet [",
                             alphabet_->lo, ", ", alphabet_->hi, "] the codec was fitted on");
      base[i] = symbols[i] - alphabet_->lo;
    }
    std::vector<token_id> out;
    out.reserve(symbols.size());
    model_.encode(base, out);
    return out;
  }

  /// Decodes token ids to symbols. An empty code gives an empty result.
  /// @returns  the symbols, or a failure naming the first id outside [0, vocab_size()) and its position
  [[nodiscard]] result<std::vector<symbol>> try_decode(std::span<const token_id> code) const {
    if (!alphabet_)
      return fail_as(decode_reason::unusable, "bpe::decode: the codec is not fitted; call fit or from_json first");
    const std::int64_t v = model_.vocab_size();
    // validate and size in one pass, then write every expansion straight into place
    std::size_t total = 0;
    for (std::size_t i = 0; i < code.size(); ++i) {
      if (code[i] < 0 || code[i] >= v) [[unlikely]]
        return fail_as(decode_reason::invalid_token, "bpe::decode: token ", code[i], " at position ", i,
                       " is outside the vocabulary [0, ", v, ")");
      total += model_.expansion(code[i]).size();
    }
    std::vector<symbol> out(total);
    const symbol lo = alphabet_->lo;
    symbol* at = out.data();
    for (const token_id t : code)
      for (const token_id b : model_.expansion(t)) *at++ = b + lo;
    return out;
  }

  /// Alphabet plus merged tokens (0 before fitting).
  [[nodiscard]] std::int64_t vocab_size() const noexcept { return model_.vocab_size(); }
  /// The fitted symbol range (empty before fitting).
  [[nodiscard]] symbol_range alphabet() const noexcept { return alphabet_.value_or(symbol_range{}); }
  [[nodiscard]] const options& settings() const noexcept { return options_; }
  [[nodiscard]] const detail::bpe_model& model() const noexcept { return model_; }

  /// {"kind": "bpe", "options": {vocab_size, min_frequency}, "alphabet": {lo, hi} or null, "merges": [[l, r, id]]}
  [[nodiscard]] json to_json() const {
    json merges = json::array();
    for (const auto& m : model_.merges()) merges.push_back(json::array({m.left, m.right, m.result}));
    json j;
    j["kind"] = kind;
    j["options"] = {{"vocab_size", options_.vocab_size}, {"min_frequency", options_.min_frequency}};
    j["alphabet"] = alphabet_ ? json{{"lo", alphabet_->lo}, {"hi", alphabet_->hi}} : json(nullptr);
    j["merges"] = std::move(merges);
    return j;
  }

  /// Inverse of to_json; validates everything (the merges as detail::bpe_model does).
  /// @throws format_error  naming the field, or the merge index and the bad id
  [[nodiscard]] static bpe from_json(const json& j) {
    constexpr std::string_view where = "bpe::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    const json& o = detail::get_field<json>(j, where, "options");
    options opts;
    opts.vocab_size = detail::get_field<std::int64_t>(o, "bpe::from_json: options", "vocab_size");
    opts.min_frequency = detail::get_field<std::uint64_t>(o, "bpe::from_json: options", "min_frequency");
    if (opts.vocab_size < 1 || opts.vocab_size > std::numeric_limits<token_id>::max())
      detail::raise<format_error>(where, ": options.vocab_size is ", opts.vocab_size, "; expected [1, ",
                          std::numeric_limits<token_id>::max(), "]");
    bpe out(opts);
    const json& a = detail::get_field<json>(j, where, "alphabet");
    const json& merges = detail::get_field<json>(j, where, "merges");
    if (!merges.is_array()) detail::raise<format_error>(where, ": field 'merges' is ", merges.type_name(), ", expected an array");
    if (a.is_null()) {
      if (!merges.empty()) detail::raise<format_error>(where, ": merges without an alphabet (an unfitted codec has none)");
      return out;
    }
    symbol_range range{detail::get_field<symbol>(a, "bpe::from_json: alphabet", "lo"),
                       detail::get_field<symbol>(a, "bpe::from_json: alphabet", "hi")};
    // The alphabet is allocated whole: bound it before the range check against a vocab_size of up to 2^31 - 1.
    detail::check_limit<format_error>(range.size(), limits{}.vocab_size, where, "the alphabet's size", "vocab_size");
    if (range.empty() || range.size() > opts.vocab_size)
      detail::raise<format_error>(where, ": alphabet [", range.lo, ", ", range.hi, "] has ", range.size(),
                          " symbols; expected between 1 and options.vocab_size = ", opts.vocab_size);
    std::vector<detail::bpe_merge> list;
    list.reserve(merges.size());
    for (std::size_t i = 0; i < merges.size(); ++i) {
      const json& m = merges[i];
      if (!m.is_array() || m.size() != 3 || !m[0].is_number_integer() || !m[1].is_number_integer() ||
          !m[2].is_number_integer())
        detail::raise<format_error>(where, ": merges[", i, "] is ", m.dump(), "; expected [left, right, result] ids");
      list.push_back({id_of(m[0], i), id_of(m[1], i), id_of(m[2], i)});
    }
    detail::bpe_model model(static_cast<std::int32_t>(range.size()), std::move(list));  // format_error per merge
    if (model.vocab_size() > opts.vocab_size)
      detail::raise<format_error>(where, ": the merges make ", model.vocab_size(), " tokens, more than options.vocab_size ",
                          opts.vocab_size);
    out.model_ = std::move(model);
    out.alphabet_ = range;
    return out;
  }

  friend bool operator==(const bpe& a, const bpe& b) noexcept {
    return a.options_ == b.options_ && a.alphabet_ == b.alphabet_ && a.model_ == b.model_;
  }

 private:
  symbol_range checked_alphabet(const codec_fit_context& ctx, bool no_sequences, std::string_view where) const {
    if (!ctx.alphabet || ctx.alphabet->empty())
      detail::raise<invalid_input>(where, ": ctx.alphabet is ", ctx.alphabet ? "empty" : "missing",
                                   "; the codec needs the quantizer's fitted symbol range [lo, hi]");
    const symbol_range range = *ctx.alphabet;
    if (range.size() > options_.vocab_size)
      detail::raise<invalid_input>(where, ": the alphabet [", range.lo, ", ", range.hi, "] has ", range.size(),
                                   " symbols, more than vocab_size ", options_.vocab_size,
                                   "; raise vocab_size or narrow the quantizer's range");
    if (no_sequences) detail::raise<invalid_input>(where, ": no training sequences; expected at least one");
    return range;
  }
  static void check_sequence(const std::vector<symbol>& seq, std::size_t s, symbol_range range, std::string_view where) {
    for (std::size_t i = 0; i < seq.size(); ++i)
      if (!range.contains(seq[i])) [[unlikely]]
        detail::raise<invalid_input>(where, ": symbol ", seq[i], " at position ", i, " of sequence ", s,
                                     " is outside the alphabet [", range.lo, ", ", range.hi, "]");
  }
  static detail::bpe_word word_of(const std::vector<symbol>& seq, std::uint64_t count, symbol_range range) {
    detail::bpe_word w{std::vector<token_id>(seq.size()), count};
    for (std::size_t i = 0; i < seq.size(); ++i) w.symbols[i] = seq[i] - range.lo;
    return w;
  }
  void train(std::vector<detail::bpe_word> words, symbol_range range, unsigned threads) {
    detail::bpe_train_options o{options_.vocab_size};
    o.min_frequency = options_.min_frequency;
    o.threads = threads;
    model_ = detail::train_bpe(std::move(words), static_cast<std::int32_t>(range.size()), o);  // frees words as it loads
    alphabet_ = range;
  }
  static void check_options(const options& o, std::string_view where) {
    if (o.vocab_size < 1 || o.vocab_size > std::numeric_limits<token_id>::max())
      detail::raise<invalid_input>(where, ": options.vocab_size is ", o.vocab_size, "; expected [1, ",
                           std::numeric_limits<token_id>::max(), "]");
  }
  static token_id id_of(const json& v, std::size_t i) {
    const auto x = v.get<std::int64_t>();
    if (x < std::numeric_limits<token_id>::min() || x > std::numeric_limits<token_id>::max())
      detail::raise<format_error>("bpe::from_json: merges[", i, "] holds ", x, ", outside the token id range");
    return static_cast<token_id>(x);
  }

  options options_{};
  std::optional<symbol_range> alphabet_;
  detail::bpe_model model_;
};
}  // namespace policy
using bpe = policy::bpe<>;

static_assert(Codec<bpe>);
static_assert(DiscreteCodec<bpe>);

}  // namespace acttok
