// SPDX-License-Identifier: Apache-2.0
// acttok: constrained decoding: the next-token mask that keeps every sampled code decodable, one-shot or incremental.
#pragma once

#include "acttok/codec/constraint.hpp"
#include "acttok/codec/constraint/bpe.hpp"
#include "acttok/codec/constraint/direct.hpp"
#include "acttok/codec/constraint/hf_bpe.hpp"
#include "acttok/codec/constraint/residual_vq.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <concepts>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <utility>

namespace acttok {

class constraint_state;

/// The next-token constraint of one fitted tokenizer for one chunk shape: given the tokens sampled so far, which
/// ids keep the code completable into a code that strict decode accepts (with that horizon and D), and whether the
/// code may or must end. Masks are the caller's memory and are written whole, without allocating:
///
/// - `std::span<bool>` / `std::span<float>` of vocab_size() entries (float: 0 allowed, −∞ forbidden, to add to the
///   logits), or vocab_size() + 1 entries, the last being the end of the chunk (terminator());
/// - `std::span<std::uint64_t>`, a bitset, bit t of word t / 64, at least ⌈vocab_size() / 64⌉ words; bit
///   vocab_size() is the end when the span has room for it; bits past it are cleared.
///
/// acttok codes have no end token of their own: terminator() = vocab_size() is the mask slot for "end", which a
/// runtime maps to its model's end-of-chunk id. valid_ids() bounds every id any code contains, for runtimes that
/// prune their output layer to it (plus their end id).
///
/// Immutable and cheap to copy (the codec tables are shared); one instance serves every thread.
class code_constraint {
 public:
  /// @throws invalid_input  (prefixed by `where`) when no code of the codec decodes to a count in `target`
  code_constraint(std::shared_ptr<const detail::code_automaton> automaton, symbol_target target,
                  std::string_view where = "code_constraint")
      : automaton_(std::move(automaton)), target_(target) {
    automaton_->check_target(target_, where);
  }

  [[nodiscard]] std::int64_t vocab_size() const noexcept { return automaton_->vocab_size(); }
  /// The ids any code may contain.
  [[nodiscard]] id_range valid_ids() const noexcept { return automaton_->valid_ids(); }
  /// The mask slot meaning "end the chunk": vocab_size().
  [[nodiscard]] std::int64_t terminator() const noexcept { return vocab_size(); }
  /// The symbol counts a whole chunk has.
  [[nodiscard]] const symbol_target& target() const noexcept { return target_; }

  /// Fills `mask` with the ids allowed after `prefix`.
  /// @throws invalid_input  if the mask has the wrong size
  /// @throws decode_error   naming the position and the token when `prefix` itself cannot be completed
  mask_summary allowed_next(std::span<const token_id> prefix, std::span<bool> mask) const {
    return fill(walk(prefix, "code_constraint::allowed_next"), mask);
  }
  mask_summary allowed_next(std::span<const token_id> prefix, std::span<float> mask) const {
    return fill(walk(prefix, "code_constraint::allowed_next"), mask);
  }
  mask_summary allowed_next(std::span<const token_id> prefix, std::span<std::uint64_t> bits) const {
    return fill(walk(prefix, "code_constraint::allowed_next"), bits);
  }

  /// Whether `code` is a whole chunk and nothing may follow (only the end is allowed).
  /// @throws decode_error  when a token of `code` is not allowed where it stands
  [[nodiscard]] bool is_complete(std::span<const token_id> code) const {
    const code_state s = walk(code, "code_constraint::is_complete");
    return automaton_->can_end(s, target_) && !automaton_->any_next(s, target_);
  }
  /// Whether `code` may end here: it decodes in strict mode to a whole chunk (it may also go on, e.g. Stable-FAST).
  /// @throws decode_error  when a token of `code` is not allowed where it stands
  [[nodiscard]] bool can_end(std::span<const token_id> code) const {
    return automaton_->can_end(walk(code, "code_constraint::can_end"), target_);
  }

  /// Incremental use: the state of an empty code.
  [[nodiscard]] constraint_state start() const;

  /// The state after `prefix`. @throws decode_error  naming the first token that is not allowed
  [[nodiscard]] code_state walk(std::span<const token_id> prefix, std::string_view where = "code_constraint") const {
    code_state s;
    for (std::size_t i = 0; i < prefix.size(); ++i)
      if (!automaton_->advance(s, prefix[i], target_)) [[unlikely]]
        detail::raise<decode_error>(where, ": token ", prefix[i], " at position ", i, " is not allowed: ",
                                    automaton_->refusal(s, prefix[i], target_));
    return s;
  }

  /// The mask at state `s` (see the class comment for sizes). @throws invalid_input  on a wrong size
  template <class M>
    requires std::same_as<M, bool> || std::same_as<M, float>
  mask_summary fill(const code_state& s, std::span<M> mask) const {
    const std::int64_t v = vocab_size();
    if (std::int64_t(mask.size()) != v && std::int64_t(mask.size()) != v + 1) [[unlikely]]
      detail::raise<invalid_input>("code_constraint: the mask has ", mask.size(), " entries, expected ", v,
                                   " (the vocabulary) or ", v + 1, " (and the end)");
    mask_summary out = summary(s, automaton_->fill(s, target_, mask));
    if (std::int64_t(mask.size()) == v + 1) {
      if constexpr (std::same_as<M, bool>) mask[std::size_t(v)] = out.end_allowed;
      else mask[std::size_t(v)] = out.end_allowed ? 0.0f : -std::numeric_limits<float>::infinity();
    }
    return out;
  }
  mask_summary fill(const code_state& s, std::span<std::uint64_t> bits) const {
    const std::int64_t v = vocab_size();
    const std::int64_t words = (v + 63) / 64;
    if (std::int64_t(bits.size()) < words) [[unlikely]]
      detail::raise<invalid_input>("code_constraint: the bitset has ", bits.size(), " words, expected at least ", words,
                                   " for ", v, " ids");
    for (std::size_t w = std::size_t(words); w < bits.size(); ++w) bits[w] = 0;
    mask_summary out = summary(s, automaton_->fill(s, target_, bits));
    if (std::int64_t(bits.size()) * 64 > v && out.end_allowed)
      bits[std::size_t(v / 64)] |= std::uint64_t{1} << (v % 64);
    return out;
  }

  /// The codec automaton (shared).
  [[nodiscard]] const detail::code_automaton& automaton() const noexcept { return *automaton_; }

 private:
  friend class constraint_state;

  [[nodiscard]] mask_summary summary(const code_state& s, std::int64_t allowed) const noexcept {
    mask_summary out;
    out.allowed = allowed;
    out.end_allowed = automaton_->can_end(s, target_);
    out.complete = out.end_allowed && allowed == 0;
    return out;
  }

  std::shared_ptr<const detail::code_automaton> automaton_;
  symbol_target target_;
};

/// Token-by-token sampling: holds where the code stands; advance() is O(1) per token (a table lookup), fill()
/// writes the next mask. A copy is an independent sampler (e.g. for beam search).
class constraint_state {
 public:
  explicit constraint_state(code_constraint c) : c_(std::move(c)) {}

  /// Appends `t` if it is allowed (returns true); otherwise returns false and leaves the state as it was.
  [[nodiscard]] bool try_advance(token_id t) noexcept { return c_.automaton_->advance(s_, t, c_.target_); }
  /// Appends `t`. @throws decode_error  naming the token, its position and why it is not allowed
  void advance(token_id t) {
    if (!try_advance(t)) [[unlikely]]
      detail::raise<decode_error>("constraint_state::advance: token ", t, " at position ", s_.tokens,
                                  " is not allowed: ", c_.automaton_->refusal(s_, t, c_.target_));
  }

  /// The mask of the ids allowed next (sizes as for code_constraint).
  template <class M>
    requires std::same_as<M, bool> || std::same_as<M, float>
  mask_summary fill(std::span<M> mask) const {
    return c_.fill(s_, mask);
  }
  mask_summary fill(std::span<std::uint64_t> bits) const { return c_.fill(s_, bits); }

  /// Whether the code may end here (strict decode accepts it as it stands).
  [[nodiscard]] bool can_end() const noexcept { return c_.automaton_->can_end(s_, c_.target_); }
  /// Whether only the end is allowed.
  [[nodiscard]] bool is_complete() const noexcept {
    return can_end() && !c_.automaton_->any_next(s_, c_.target_);
  }
  [[nodiscard]] const code_state& state() const noexcept { return s_; }
  [[nodiscard]] const code_constraint& constraint() const noexcept { return c_; }
  /// Back to the empty code.
  void reset() noexcept { s_ = {}; }

 private:
  code_constraint c_;
  code_state s_;
};

inline constraint_state code_constraint::start() const { return constraint_state(*this); }

namespace detail {

template <class Q>
[[nodiscard]] std::optional<symbol_range> quantizer_alphabet(const Q& q) {
  if constexpr (requires { { q.alphabet() } -> std::convertible_to<std::optional<symbol_range>>; })
    return q.alphabet();
  else
    return std::nullopt;
}

/// Whether a tokenizer's codec has a constraint hook (a make_automaton overload).
template <class Tok>
concept constrainable = requires(const Tok& tok) {
  make_automaton(tok.codec(), quantizer_alphabet(tok.quantizer()));
};

}  // namespace detail

/// The codec automaton of a fitted tokenizer (the per-token tables: build once, share across shapes and threads).
/// @throws invalid_input  if the tokenizer is not fitted
template <class Tok>
  requires detail::constrainable<Tok>
[[nodiscard]] std::shared_ptr<const detail::code_automaton> make_code_automaton(const Tok& tok) {
  if (!tok.fitted()) detail::raise<invalid_input>("make_code_automaton: the tokenizer is not fitted");
  using automaton = decltype(make_automaton(tok.codec(), detail::quantizer_alphabet(tok.quantizer())));
  return std::make_shared<const automaton>(make_automaton(tok.codec(), detail::quantizer_alphabet(tok.quantizer())));
}

/// The symbol counts strict decode accepts for chunks of this tokenizer with horizon H and dimension D:
/// - H given: exactly rows_for(H)·D symbols (what decode_options::horizon = H demands);
/// - H not given, and the code's length fixes the chunk (a full DCT, time-domain codes): rows_for(L)·D for every
///   chunk length L the chunker produces — Stable-FAST: every length 1..max_length, so a code may end after any
///   whole row within that range and must end at max_length rows; fixed chunks: their H;
/// - H not given, and it does not (truncated DCT, B-splines): rows_for(max_length)·D, as strict decode demands.
/// D defaults to the fitted D.
/// @throws invalid_input  if not fitted, D is unknown or differs from the fitted D, H < 1, or H·D is beyond 2^31
template <class Tok>
[[nodiscard]] symbol_target make_symbol_target(const Tok& tok, std::optional<index> horizon, std::optional<index> dims,
                                               std::string_view where = "make_symbol_target") {
  if (!tok.fitted()) detail::raise<invalid_input>(where, ": the tokenizer is not fitted (call fit or load first)");
  const index d = dims.value_or(tok.dims());
  if (d < 1) detail::raise<invalid_input>(where, ": the action dimension is unknown; pass D (action_dim)");
  if (tok.dims() > 0 && d != tok.dims())
    detail::raise<invalid_input>(where, ": D is ", d, ", but the tokenizer was fitted on D = ", tok.dims());
  if (horizon && *horizon < 1) detail::raise<invalid_input>(where, ": the horizon is ", *horizon, ", expected >= 1");
  const auto& k = tok.chunker();
  const auto& t = tok.transform();
  std::int64_t lo = 0, hi = 0;
  if (horizon) {
    lo = hi = t.rows_for(*horizon);
  } else if (t.natural_length(t.rows_for(k.max_length())) == 0) {
    lo = hi = t.rows_for(k.max_length());
  } else {
    index shortest = 1;  // a variable chunker's window has at least one row
    if constexpr (requires { k.min_length(); }) shortest = k.min_length();
    else if constexpr (requires { k.horizon(); }) shortest = k.horizon();
    lo = t.rows_for(shortest);
    hi = t.rows_for(k.max_length());
  }
  constexpr std::int64_t limit = std::numeric_limits<std::int32_t>::max();
  if (hi > limit / d)
    detail::raise<invalid_input>(where, ": a chunk of ", hi, " rows × D = ", d, " is beyond ", limit, " symbols");
  return symbol_target{d, lo, hi};
}

/// The next-token constraint of a fitted tokenizer for chunks of horizon H and dimension D (defaults as in
/// make_symbol_target). Builds the codec tables; to serve many shapes, build make_code_automaton(tok) once and
/// construct code_constraint(automaton, make_symbol_target(tok, H, D)).
/// @throws invalid_input  as make_symbol_target, or when no code of the codec has that shape
template <class Tok>
  requires detail::constrainable<Tok>
[[nodiscard]] code_constraint make_code_constraint(const Tok& tok, std::optional<index> horizon = std::nullopt,
                                                   std::optional<index> dims = std::nullopt) {
  constexpr std::string_view where = "make_code_constraint";
  const symbol_target target = make_symbol_target(tok, horizon, dims, where);
  return code_constraint(make_code_automaton(tok), target, where);
}

}  // namespace acttok
