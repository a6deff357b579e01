// SPDX-License-Identifier: Apache-2.0
// acttok: the constraint of the residual VQ codec (exactly L tokens, token l from layer l's ids).
#pragma once

#include "acttok/codec/constraint.hpp"
#include "acttok/codec/detail/id_mapping.hpp"
#include "acttok/codec/residual_vq.hpp"
#include "acttok/core/error.hpp"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

/// Which residual-VQ tokens may come next: strict decode wants exactly L ids, id l in layer l's range, and always
/// gives dim() values; so position l allows layer l's ids, and the code is complete after L tokens. A target that
/// does not contain dim() has no valid code at all (check_target says so). code_state::symbols stays 0 until the
/// last token, which adds dim().
class residual_vq_automaton final : public detail::automaton_fills<residual_vq_automaton> {
 public:
  /// @throws invalid_input  if the codec is not fitted
  explicit residual_vq_automaton(const residual_vq& codec) : vocab_(codec.vocab_size()), dim_(codec.dim()) {
    if (!codec.fitted()) detail::raise<invalid_input>("residual_vq_automaton: the codec is not fitted");
    const auto& o = codec.settings();
    const detail::id_map rule{o.map, o.offset, o.vocab_size};
    for (index l = 0; l < codec.layers(); ++l) {
      const std::int64_t lo = o.ids == residual_vq::id_convention::per_layer ? std::int64_t{l} * o.codes : 0;
      const std::int64_t a = rule.id(lo), b = rule.id(lo + o.codes - 1);
      layers_.push_back({std::min(a, b), std::max(a, b) + 1});
    }
    valid_ = layers_.front();
    for (const id_range& r : layers_) valid_ = {std::min(valid_.begin, r.begin), std::max(valid_.end, r.end)};
  }

  [[nodiscard]] std::int64_t vocab_size() const noexcept override { return vocab_; }
  [[nodiscard]] id_range valid_ids() const noexcept override { return valid_; }
  void check_target(const symbol_target& target, std::string_view where) const override {
    if (!target.contains(dim_))
      detail::raise<invalid_input>(where, ": every code of this residual VQ decodes to ", dim_,
                                   " values, which is not a chunk of ", target.min_rows,
                                   target.min_rows == target.max_rows ? "" : detail::concat("..", target.max_rows),
                                   " rows of D = ", target.unit, " (choose the horizon and D it was fitted on)");
  }

  [[nodiscard]] bool advance(code_state& s, token_id t, const symbol_target&) const noexcept override {
    if (s.tokens >= layers() || !in(layers_[std::size_t(s.tokens)], t)) return false;
    if (++s.tokens == layers()) s.symbols = dim_;
    return true;
  }
  [[nodiscard]] bool can_end(const code_state& s, const symbol_target&) const noexcept override {
    return s.tokens == layers();
  }
  [[nodiscard]] bool any_next(const code_state& s, const symbol_target&) const noexcept override {
    return s.tokens < layers();
  }
  [[nodiscard]] std::string refusal(const code_state& s, token_id t, const symbol_target&) const override {
    if (s.tokens >= layers()) return detail::concat("the code already has its ", layers(), " tokens");
    const id_range r = layers_[std::size_t(s.tokens)];
    return detail::concat("token ", t, " is outside layer ", s.tokens, "'s ids [", r.begin, ", ", r.end, ")");
  }

  // for automaton_fills
  [[nodiscard]] bool all_allowed(const code_state& s, const symbol_target&) const noexcept {
    return s.tokens < layers() && layers_[std::size_t(s.tokens)] == id_range{0, vocab_};
  }
  [[nodiscard]] auto predicate(const code_state& s, const symbol_target&) const noexcept {
    const id_range r = s.tokens < layers() ? layers_[std::size_t(s.tokens)] : id_range{};
    return [r](token_id t) noexcept { return in(r, t); };
  }

 private:
  [[nodiscard]] std::int64_t layers() const noexcept { return std::int64_t(layers_.size()); }
  [[nodiscard]] static bool in(const id_range& r, token_id t) noexcept { return t >= r.begin && t < r.end; }

  std::int64_t vocab_ = 0;
  std::int64_t dim_ = 0;
  std::vector<id_range> layers_;  // valid ids of each position
  id_range valid_{};
};

/// The constraint hook of the residual VQ codec.
[[nodiscard]] inline residual_vq_automaton make_automaton(const residual_vq& codec,
                                                          std::optional<symbol_range> /*quantizer*/) {
  return residual_vq_automaton(codec);
}

}  // namespace acttok
