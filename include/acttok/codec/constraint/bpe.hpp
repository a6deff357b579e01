// SPDX-License-Identifier: Apache-2.0
// acttok: the constraint of the native BPE codec (a token adds its expansion length; every base symbol is a token).
#pragma once

#include "acttok/codec/bpe.hpp"
#include "acttok/codec/constraint.hpp"
#include "acttok/core/error.hpp"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

/// Which native BPE tokens may come next. Strict decode accepts every id of [0, vocab_size()) and expands it to
/// expansion_length(t) symbols, all in the alphabet; the alphabet's symbols are themselves tokens of length 1, so
/// a partial code of c symbols can still reach any count >= c. Hence: t is allowed iff c + length(t) <= the target's
/// largest count, and every code whose count is in the target is reachable. Per token O(1): a table of lengths.
class bpe_automaton final : public detail::automaton_fills<bpe_automaton> {
 public:
  /// @throws invalid_input  if the codec is not fitted
  explicit bpe_automaton(const bpe& codec) {
    const std::int64_t v = codec.vocab_size();
    if (v < 1) detail::raise<invalid_input>("bpe_automaton: the codec is not fitted (no vocabulary)");
    lengths_.resize(std::size_t(v));
    for (std::int64_t t = 0; t < v; ++t) {
      lengths_[std::size_t(t)] = std::int64_t(codec.model().expansion(token_id(t)).size());
      longest_ = std::max(longest_, lengths_[std::size_t(t)]);
    }
  }

  [[nodiscard]] std::int64_t vocab_size() const noexcept override { return std::int64_t(lengths_.size()); }
  [[nodiscard]] id_range valid_ids() const noexcept override { return {0, vocab_size()}; }
  void check_target(const symbol_target&, std::string_view) const override {}  // base symbols reach every count

  [[nodiscard]] bool advance(code_state& s, token_id t, const symbol_target& target) const noexcept override {
    if (t < 0 || t >= vocab_size()) return false;
    const std::int64_t n = s.symbols + lengths_[std::size_t(t)];
    if (n > target.max_symbols()) return false;
    s.symbols = n;
    ++s.tokens;
    return true;
  }
  [[nodiscard]] bool can_end(const code_state& s, const symbol_target& target) const noexcept override {
    return target.contains(s.symbols);
  }
  [[nodiscard]] bool any_next(const code_state& s, const symbol_target& target) const noexcept override {
    return s.symbols < target.max_symbols();
  }
  [[nodiscard]] std::string refusal(const code_state& s, token_id t, const symbol_target& target) const override {
    if (t < 0 || t >= vocab_size())
      return detail::concat("token ", t, " is outside the vocabulary [0, ", vocab_size(), ")");
    return detail::concat("token ", t, " expands to ", lengths_[std::size_t(t)], " symbols, but ", s.symbols,
                          " are decoded and the chunk holds at most ", target.max_symbols());
  }

  /// Symbols token t decodes to.
  [[nodiscard]] std::int64_t expansion_length(token_id t) const { return lengths_.at(std::size_t(t)); }

  // for automaton_fills
  [[nodiscard]] bool all_allowed(const code_state& s, const symbol_target& target) const noexcept {
    return target.max_symbols() - s.symbols >= longest_;
  }
  [[nodiscard]] auto predicate(const code_state& s, const symbol_target& target) const noexcept {
    return [room = target.max_symbols() - s.symbols, len = lengths_.data()](token_id t) noexcept {
      return len[t] <= room;
    };
  }

 private:
  std::vector<std::int64_t> lengths_;  // expansion length by id
  std::int64_t longest_ = 0;
};

/// The constraint hook of the native BPE codec.
[[nodiscard]] inline bpe_automaton make_automaton(const bpe& codec, std::optional<symbol_range> /*quantizer*/) {
  return bpe_automaton(codec);
}

}  // namespace acttok
