// SPDX-License-Identifier: Apache-2.0
// acttok: direct codec (one token id per symbol: offset mapping, or OpenVLA's ids counted from the vocabulary's end).
#pragma once

#include "acttok/codec/concepts.hpp"
#include "acttok/codec/detail/id_mapping.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace policy {
/// Maps each symbol of a fitted alphabet [lo, hi] to one token id, and back.
///
/// - `mapping::offset`: id = s − lo + offset, so the action ids are [offset, offset + n); vocab_size() = offset + n.
/// - `mapping::from_end`: id = V − 1 − (s − lo) for a model vocabulary of V ids, so the action ids are the last n
///   ids [V − n, V). With OpenVLA's `uniform_bins` (symbols d ∈ 1..256) this is exactly OpenVLA's
///   `token_id = tokenizer.vocab_size − d` (Llama-2, V = 32000: ids 31744..31999); MiniVLA's `V − 1 − code` is the
///   same rule with symbols from 0. vocab_size() = V.
///
/// Decoding: an id outside the action range is a failure naming the id, its position and the range. OpenVLA's
/// decode instead maps every id: `clip(V − id − 1, 0, n_centers − 1)`; `options::clip_out_of_range = true`
/// reproduces that exactly by clamping the decoded symbol to [lo, hi] (with OpenVLA's `uniform_bins`, symbols 255
/// and 256 share the last center, so clamping to 256 equals the reference's clamp to center 254). Use it only to
/// match the reference; it hides model errors.
/// @see OpenVLA's ActionTokenizer; MiniVLA's id mapping
template <class = void>
class direct {
 public:
  using symbol_type = symbol;
  using code_type = token_id;
  static constexpr std::string_view kind = "direct";

  /// How symbols become ids (symbol lo is raw code 0); see the class comment.
  using mapping = id_mapping;

  /// Construction parameters.
  struct options {
    mapping map = mapping::offset;
    token_id offset = 0;                   ///< offset mapping: the id of symbol lo
    std::int64_t vocab_size = 0;           ///< from_end mapping: the model's vocabulary size V
    bool clip_out_of_range = false;        ///< decode clamps out-of-range ids like OpenVLA instead of failing
    std::optional<symbol_range> alphabet;  ///< symbols [lo, hi]; usually set by `fit` from the quantizer
  };

  /// Offset mapping from 0, unfitted.
  direct() = default;

  /// @throws invalid_input  if the options give ids outside [0, 2^31 − 1] or an empty alphabet
  explicit direct(const options& opt) : opt_(opt) { validate("direct::direct"); }

  /// OpenVLA's mapping: `vocab_size − d` for d ∈ 1..bins (use with the default `uniform_bins`).
  [[nodiscard]] static direct openvla(std::int64_t vocab_size = 32000, symbol bins = 256, bool clip = false) {
    return direct(options{mapping::from_end, 0, vocab_size, clip, symbol_range{1, bins}});
  }

  /// Takes the alphabet from `ctx.alphabet` (the quantizer's), or else from the min and max of `sequences`.
  /// @throws invalid_input  if neither gives a non-empty alphabet, or the ids would leave [0, 2^31 − 1]
  void fit(const std::vector<std::vector<symbol>>& sequences, const codec_fit_context& ctx) {
    constexpr std::string_view where = "direct::fit";
    if (ctx.alphabet) {
      opt_.alphabet = *ctx.alphabet;
    } else {
      symbol lo = std::numeric_limits<symbol>::max();
      symbol hi = std::numeric_limits<symbol>::min();
      for (const auto& s : sequences)
        for (const symbol v : s) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
      if (hi < lo) detail::raise<invalid_input>(where, ": no alphabet in the context and no symbols to derive it from");
      opt_.alphabet = symbol_range{lo, hi};
    }
    validate(where);
  }

  /// One id per symbol.
  /// @throws invalid_input  if unfitted, or a symbol is outside the alphabet
  [[nodiscard]] std::vector<token_id> encode(std::span<const symbol> symbols) const {
    constexpr std::string_view where = "direct::encode";
    const symbol_range a = require_alphabet<invalid_input>(where);
    std::vector<token_id> ids(symbols.size());
    for (std::size_t i = 0; i < symbols.size(); ++i) {
      if (!a.contains(symbols[i]))
        detail::raise<invalid_input>(where, ": symbol ", symbols[i], " at position ", i, " is outside the alphabet [",
                                     a.lo, ", ", a.hi, "]");
      ids[i] = id_of(symbols[i]);
    }
    return ids;
  }

  /// One symbol per id; never throws. Failure: unfitted, or an id outside [first_id(), last_id()] (unless
  /// clipping, which maps every id like the reference).
  [[nodiscard]] result<std::vector<symbol>> try_decode(std::span<const token_id> ids) const {
    if (!opt_.alphabet) return fail_as(decode_reason::unusable, "direct::decode: not fitted (no alphabet)");
    const symbol_range a = *opt_.alphabet;
    const std::int64_t first = first_id();
    const std::int64_t last = last_id();
    std::vector<symbol> out(ids.size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const std::int64_t id = ids[i];
      if (!opt_.clip_out_of_range && (id < first || id > last))
        return fail_as(decode_reason::invalid_token, "direct::decode: token ", id, " at position ", i,
                       " is outside the action range [", first, ", ", last, "]");
      // 64-bit: with clipping any int32 id is accepted, and V − 1 − id must not overflow.
      std::int64_t s = std::int64_t{a.lo} + id_rule().raw(id);
      s = std::clamp<std::int64_t>(s, a.lo, a.hi);  // a no-op for in-range ids
      out[i] = static_cast<symbol>(s);
    }
    return out;
  }

  /// The reference's lenient decode (OpenVLA): every id maps, out-of-range ids clamped to the alphabet's ends,
  /// whatever `clip_out_of_range` says. The tokenizer uses it for `decode_mode::reference`. Fails only unfitted.
  [[nodiscard]] result<std::vector<symbol>> decode_reference(std::span<const token_id> ids) const {
    direct lenient = *this;
    lenient.opt_.clip_out_of_range = true;
    return lenient.try_decode(ids);
  }

  /// `try_decode(ids).value()`.
  /// @throws decode_error  with the failure's reason
  [[nodiscard]] std::vector<symbol> decode(std::span<const token_id> ids) const { return try_decode(ids).value(); }

  /// The id of an in-alphabet symbol (no check).
  [[nodiscard]] token_id id_of(symbol s) const noexcept {
    const std::int64_t lo = opt_.alphabet ? opt_.alphabet->lo : 0;
    return static_cast<token_id>(id_rule().id(s - lo));
  }

  /// Lowest and highest action id (an empty range, first > last, when unfitted).
  [[nodiscard]] std::int64_t first_id() const noexcept {
    if (!opt_.alphabet) return 0;
    return id_rule().first_id(opt_.alphabet->size());
  }
  [[nodiscard]] std::int64_t last_id() const noexcept {
    if (!opt_.alphabet) return -1;
    return id_rule().last_id(opt_.alphabet->size());
  }

  /// Ids are in [0, vocab_size()): V for from_end, offset + n for offset mapping.
  [[nodiscard]] std::int64_t vocab_size() const noexcept {
    if (opt_.map == mapping::from_end) return opt_.vocab_size;
    return opt_.offset + (opt_.alphabet ? opt_.alphabet->size() : 0);
  }

  [[nodiscard]] std::optional<symbol_range> alphabet() const noexcept { return opt_.alphabet; }
  [[nodiscard]] const options& settings() const noexcept { return opt_; }

  /// {"kind", "mapping", "offset", "vocab_size", "clip_out_of_range", "alphabet": [lo, hi] or null}.
  [[nodiscard]] json to_json() const {
    json j{{"kind", kind}, {"clip_out_of_range", opt_.clip_out_of_range}, {"alphabet", nullptr}};
    detail::write_id_mapping(j, opt_.map, opt_.offset, opt_.vocab_size);
    if (opt_.alphabet) j["alphabet"] = json::array({opt_.alphabet->lo, opt_.alphabet->hi});
    return j;
  }

  /// @throws format_error  on a missing or mistyped field, another kind, an unknown mapping or invalid ids
  [[nodiscard]] static direct from_json(const json& j) {
    constexpr std::string_view where = "direct::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    options opt;
    detail::read_id_mapping(j, where, opt.map, opt.offset, opt.vocab_size);
    opt.clip_out_of_range = detail::get_field<bool>(j, where, "clip_out_of_range");
    const json& a = detail::get_field<json>(j, where, "alphabet");
    if (!a.is_null()) {
      const auto lohi = detail::get_field<std::vector<symbol>>(j, where, "alphabet");
      if (lohi.size() != 2)
        detail::raise<format_error>(where, ": field 'alphabet' has ", lohi.size(), " values, expected [lo, hi]");
      opt.alphabet = symbol_range{lohi[0], lohi[1]};
    }
    try {
      direct d;
      d.opt_ = opt;
      d.validate(where);
      return d;
    } catch (const invalid_input& e) {
      detail::raise<format_error>(e.what());
    }
  }

 private:
  [[nodiscard]] detail::id_map id_rule() const noexcept { return {opt_.map, opt_.offset, opt_.vocab_size}; }

  template <class E>
  [[nodiscard]] symbol_range require_alphabet(std::string_view where) const {
    if (!opt_.alphabet) detail::raise<E>(where, ": not fitted (no alphabet)");
    return *opt_.alphabet;
  }

  void validate(std::string_view where) const {
    constexpr std::int64_t max_id = std::numeric_limits<token_id>::max();
    if (opt_.map == mapping::offset && opt_.offset < 0)
      detail::raise<invalid_input>(where, ": offset ", opt_.offset, " is negative; ids start at 0");
    if (opt_.map == mapping::from_end && (opt_.vocab_size < 1 || opt_.vocab_size - 1 > max_id))
      detail::raise<invalid_input>(where, ": vocab_size ", opt_.vocab_size, " is outside [1, ", max_id + 1, "]");
    if (!opt_.alphabet) return;
    const symbol_range a = *opt_.alphabet;
    if (a.empty()) detail::raise<invalid_input>(where, ": alphabet [", a.lo, ", ", a.hi, "] is empty");
    if (opt_.map == mapping::from_end && a.size() > opt_.vocab_size)
      detail::raise<invalid_input>(where, ": alphabet [", a.lo, ", ", a.hi, "] has ", a.size(),
                                   " symbols but vocab_size is ", opt_.vocab_size);
    if (opt_.map == mapping::offset && opt_.offset + a.size() - 1 > max_id)
      detail::raise<invalid_input>(where, ": offset ", opt_.offset, " plus ", a.size(), " symbols exceeds the id limit ",
                                   max_id);
  }

  options opt_;
};
}  // namespace policy
using direct = policy::direct<>;

static_assert(DiscreteCodec<direct>);

}  // namespace acttok
