// SPDX-License-Identifier: Apache-2.0
// acttok: what constrained decoding shares across codecs: the symbol target, the code state, the automaton interface.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>

namespace acttok {

/// The symbol counts a complete code may decode to: n = k·unit with min_rows <= k <= max_rows (unit = D, rows are
/// coefficient rows). Fixed-length paradigms have min_rows = max_rows = rows_for(H).
struct symbol_target {
  std::int64_t unit = 1;      ///< D: a count that is not a multiple of it is a decode error
  std::int64_t min_rows = 1;  ///< fewest rows a complete code has
  std::int64_t max_rows = 1;  ///< most rows a complete code has

  [[nodiscard]] constexpr std::int64_t min_symbols() const noexcept { return min_rows * unit; }
  [[nodiscard]] constexpr std::int64_t max_symbols() const noexcept { return max_rows * unit; }
  /// Whether a code of n symbols is a whole chunk.
  [[nodiscard]] constexpr bool contains(std::int64_t n) const noexcept {
    return n >= min_symbols() && n <= max_symbols() && n % unit == 0;
  }
};

/// Where a partial code stands, for every codec (plain data, copied freely).
struct code_state {
  std::int64_t symbols = 0;  ///< whole symbols the tokens so far decode to (Hugging Face: whole code points)
  std::int64_t tokens = 0;   ///< tokens so far
  std::uint8_t partial = 0;  ///< Hugging Face: the UTF-8 decoder's state (0: between characters)
};

/// What a mask call found.
struct mask_summary {
  std::int64_t allowed = 0;  ///< token ids allowed next
  bool end_allowed = false;  ///< the code is a whole chunk as it stands: ending it here decodes in strict mode
  bool complete = false;     ///< end_allowed and no token is allowed: only the end remains
};

/// A half-open range of token ids [begin, end).
struct id_range {
  std::int64_t begin = 0;
  std::int64_t end = 0;
  [[nodiscard]] constexpr std::int64_t size() const noexcept { return end > begin ? end - begin : 0; }
  friend constexpr bool operator==(const id_range&, const id_range&) = default;
};

namespace detail {

/// A codec's constraint: which token may follow a partial code so that it stays completable into a code of a
/// target symbol count that the codec's strict decode (and the quantizer) accepts. Built once per fitted codec
/// (the per-token tables), then queried without allocating; immutable, so one instance serves every thread.
class code_automaton {
 public:
  code_automaton() = default;
  code_automaton(const code_automaton&) = default;
  code_automaton& operator=(const code_automaton&) = default;
  virtual ~code_automaton() = default;

  /// Ids are in [0, vocab_size()).
  [[nodiscard]] virtual std::int64_t vocab_size() const noexcept = 0;
  /// The ids any code may contain (others are never allowed): what a runtime keeps when it prunes its output layer.
  [[nodiscard]] virtual id_range valid_ids() const noexcept = 0;
  /// @throws invalid_input  (prefixed by `where`) when no code of this codec decodes to a count in `target`
  virtual void check_target(const symbol_target& target, std::string_view where) const = 0;
  /// Appends `t` when it is allowed from `s` (then returns true); leaves `s` unchanged otherwise.
  [[nodiscard]] virtual bool advance(code_state& s, token_id t, const symbol_target& target) const noexcept = 0;
  /// Whether the code as it stands is a whole chunk.
  [[nodiscard]] virtual bool can_end(const code_state& s, const symbol_target& target) const noexcept = 0;
  /// Whether some token is allowed next.
  [[nodiscard]] virtual bool any_next(const code_state& s, const symbol_target& target) const noexcept = 0;
  /// Writes entry t (t < vocab_size()) of the mask: bit t / true / 0.0f when allowed, else 0 / false / −∞.
  /// Sizes are the caller's (checked by code_constraint). @returns the number of allowed ids
  virtual std::int64_t fill(const code_state& s, const symbol_target& target,
                            std::span<std::uint64_t> bits) const noexcept = 0;
  virtual std::int64_t fill(const code_state& s, const symbol_target& target, std::span<bool> mask) const noexcept = 0;
  virtual std::int64_t fill(const code_state& s, const symbol_target& target, std::span<float> mask) const noexcept = 0;
  /// Why `t` may not follow `s`, for error messages ("token 5 is outside the vocabulary [0, 4)").
  [[nodiscard]] virtual std::string refusal(const code_state& s, token_id t, const symbol_target& target) const = 0;
};

/// The three mask fills of an automaton from its per-call predicate (CRTP to share code only). `Derived` provides
/// `predicate(s, target)` (a callable token_id → bool, cheap to copy) and `all_allowed(s, target)` (true only when
/// every id of [0, vocab_size()) is allowed, a fast path).
template <class Derived>
class automaton_fills : public code_automaton {
 public:
  std::int64_t fill(const code_state& s, const symbol_target& target,
                    std::span<std::uint64_t> bits) const noexcept final {
    const auto& self = static_cast<const Derived&>(*this);
    const std::int64_t v = self.vocab_size();
    if (self.all_allowed(s, target)) {
      for (std::int64_t w = 0; w < v / 64; ++w) bits[std::size_t(w)] = ~std::uint64_t{0};
      if (v % 64 != 0) bits[std::size_t(v / 64)] = (std::uint64_t{1} << (v % 64)) - 1;
      return v;
    }
    auto ok = self.predicate(s, target);  // may memoize within the call
    std::int64_t count = 0;
    for (std::int64_t w = 0; w * 64 < v; ++w) {
      std::uint64_t word = 0;
      const std::int64_t first = w * 64, last = std::min(v, first + 64);
      for (std::int64_t t = first; t < last; ++t)
        word |= std::uint64_t{ok(token_id(t))} << (t - first);
      bits[std::size_t(w)] = word;
      count += std::popcount(word);
    }
    return count;
  }
  std::int64_t fill(const code_state& s, const symbol_target& target, std::span<bool> mask) const noexcept final {
    return fill_values(s, target, mask, true, false);
  }
  std::int64_t fill(const code_state& s, const symbol_target& target, std::span<float> mask) const noexcept final {
    return fill_values(s, target, mask, 0.0f, -std::numeric_limits<float>::infinity());
  }

 private:
  template <class M>
  std::int64_t fill_values(const code_state& s, const symbol_target& target, std::span<M> mask, M yes,
                           M no) const noexcept {
    const auto& self = static_cast<const Derived&>(*this);
    const std::int64_t v = self.vocab_size();
    if (self.all_allowed(s, target)) {
      std::fill(mask.begin(), mask.begin() + v, yes);
      return v;
    }
    auto ok = self.predicate(s, target);
    std::int64_t count = 0;
    for (std::int64_t t = 0; t < v; ++t) {
      const bool a = ok(token_id(t));
      mask[std::size_t(t)] = a ? yes : no;
      count += a;
    }
    return count;
  }
};

}  // namespace detail

}  // namespace acttok
