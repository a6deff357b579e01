// SPDX-License-Identifier: Apache-2.0
// acttok: the constraint of the direct codec (one symbol per token; binning and B-spline tokens).
#pragma once

#include "acttok/codec/constraint.hpp"
#include "acttok/codec/direct.hpp"
#include "acttok/core/error.hpp"

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace acttok {

/// Which direct-codec tokens may come next: each token is one symbol, and an id is valid iff the codec's strict
/// decode maps it to a symbol the quantizer accepts (its alphabet, e.g. OpenVLA's bins 1..256). The valid ids form
/// one contiguous range (the mapping is monotone), so t is allowed iff it is in that range and the code has fewer
/// symbols than the target's largest count.
class direct_automaton final : public detail::automaton_fills<direct_automaton> {
 public:
  /// @param quantizer  the quantizer's alphabet (decode rejects symbols outside it); nullopt: the codec's alone
  /// @throws invalid_input  if the codec is not fitted, or no id of [0, vocab_size()) decodes to an accepted symbol
  direct_automaton(const direct& codec, std::optional<symbol_range> quantizer) : vocab_(codec.vocab_size()) {
    constexpr std::string_view where = "direct_automaton";
    if (!codec.alphabet()) detail::raise<invalid_input>(where, ": the codec is not fitted (no alphabet)");
    // Ask the codec itself, id by id (once): exactly what strict decode accepts, clipping options included.
    std::int64_t first = -1, last = -1;
    for (std::int64_t id = 0; id < vocab_; ++id) {
      const token_id t = token_id(id);
      const auto s = codec.try_decode(std::span<const token_id>(&t, 1));
      if (!s || (quantizer && !quantizer->contains(s.value()[0]))) continue;
      if (first < 0) first = id;
      if (last >= 0 && last != id - 1)
        detail::raise<invalid_input>(where, ": the valid ids are not one range (", last, " then ", id, ")");
      last = id;
    }
    if (first < 0)
      detail::raise<invalid_input>(where, ": no id of [0, ", vocab_, ") decodes to a symbol the quantizer accepts");
    valid_ = {first, last + 1};
  }

  [[nodiscard]] std::int64_t vocab_size() const noexcept override { return vocab_; }
  [[nodiscard]] id_range valid_ids() const noexcept override { return valid_; }
  void check_target(const symbol_target&, std::string_view) const override {}  // one symbol per token: any count

  [[nodiscard]] bool advance(code_state& s, token_id t, const symbol_target& target) const noexcept override {
    if (t < valid_.begin || t >= valid_.end || s.symbols >= target.max_symbols()) return false;
    ++s.symbols;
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
    if (t < valid_.begin || t >= valid_.end)
      return detail::concat("token ", t, " is outside the action ids [", valid_.begin, ", ", valid_.end, ")");
    return detail::concat("the chunk is already whole (", s.symbols, " symbols, at most ", target.max_symbols(), ")");
  }

  // for automaton_fills
  [[nodiscard]] bool all_allowed(const code_state& s, const symbol_target& target) const noexcept {
    return valid_.size() == vocab_ && s.symbols < target.max_symbols();
  }
  [[nodiscard]] auto predicate(const code_state& s, const symbol_target& target) const noexcept {
    return [valid = valid_, room = s.symbols < target.max_symbols()](token_id t) noexcept {
      return room && t >= valid.begin && t < valid.end;
    };
  }

 private:
  std::int64_t vocab_ = 0;
  id_range valid_{};
};

/// The constraint hook of the direct codec.
[[nodiscard]] inline direct_automaton make_automaton(const direct& codec, std::optional<symbol_range> quantizer) {
  return direct_automaton(codec, quantizer);
}

}  // namespace acttok
