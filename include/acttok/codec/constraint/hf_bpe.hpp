// SPDX-License-Identifier: Apache-2.0
// acttok: the constraint of the Hugging Face byte-level BPE codec (UTF-8 state, code point counts, completability).
#pragma once

#include "acttok/codec/constraint.hpp"
#include "acttok/codec/hf/byte_level.hpp"
#include "acttok/codec/hf_bpe.hpp"
#include "acttok/core/error.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok {

/// Which Hugging Face FAST tokens may come next. Strict decode concatenates each token's ByteLevel bytes, requires
/// the whole to be valid UTF-8 (Unicode Table 3-7: no overlong forms, surrogates or values past U+10FFFF), and
/// gives one symbol per code point. A token's bytes can end inside a character (byte-level tokens such as "Ã" are
/// a lone lead byte), so the state is the UTF-8 decoder's (8 states: between characters, or which continuation bytes
/// may follow) plus the whole code points so far.
///
/// Per (state, token) a table holds the next state and the code points completed (or "invalid"). Completability:
/// F(s, r) says whether some token sequence from state s completes exactly r more code points and ends between
/// characters; computed by dynamic programming over r until the last (longest token + 1) rows repeat, after which it
/// is constant (each row depends only on the previous ones), so the table is small and the query O(1).
/// Token t is allowed at (s, c) iff it is valid from s, and F(s', n − c') holds for some target count n, where (s',
/// c') is where t leads. With transformers' clean_up_tokenization_spaces (which rewrites " ." to "." and so changes
/// counts), tokens with a space byte are never allowed: every sampled code still decodes, but codes with spaces are
/// not reachable (fit() writes clean_up false; the flag comes only from foreign tokenizer_config.json files).
class hf_bpe_automaton final : public detail::automaton_fills<hf_bpe_automaton> {
 public:
  static constexpr std::uint8_t between = 0;          ///< the UTF-8 state between characters
  static constexpr std::int64_t max_table_rows = 1 << 14;  ///< F rows at most (only a vocabulary without stable
                                                            ///< completions, e.g. only 2-character tokens, gets there)

  /// @throws invalid_input  if the vocabulary is empty, or min_token + U+10FFFF does not fit a symbol (int32)
  explicit hf_bpe_automaton(const hf_bpe& codec) : vocab_(codec.vocab_size()) {
    constexpr std::string_view where = "hf_bpe_automaton";
    if (vocab_ < 1) detail::raise<invalid_input>(where, ": the codec has no vocabulary (not fitted)");
    if (codec.min_token() > std::numeric_limits<symbol>::max() - 0x10FFFF)
      detail::raise<invalid_input>(where, ": min_token ", codec.min_token(),
                                   " + U+10FFFF overflows a symbol (int32); expected min_token <= ",
                                   std::numeric_limits<symbol>::max() - 0x10FFFF);
    const bool no_spaces = codec.flags().clean_up_tokenization_spaces;
    trans_.assign(std::size_t(states * vocab_), invalid);
    std::int64_t first = vocab_, last = -1;
    for (std::int64_t t = 0; t < vocab_; ++t) {
      if (!codec.has_token(token_id(t))) continue;
      const std::string bytes = hf::byte_level_token_bytes(codec.token(token_id(t)));
      if (no_spaces && bytes.find(' ') != std::string::npos) continue;
      for (std::uint8_t s = 0; s < states; ++s) {
        std::uint8_t at = s;
        std::uint32_t done = 0;
        bool ok = true;
        for (const char b : bytes) {
          const int next = step(at, std::uint8_t(b));
          if (next < 0) {
            ok = false;
            break;
          }
          at = std::uint8_t(next);
          done += at == between;
        }
        if (!ok) continue;
        trans_[std::size_t(s * vocab_ + t)] = (done << 3) | at;
        first = std::min(first, t);
        last = std::max(last, t);
      }
    }
    valid_ = last < 0 ? id_range{} : id_range{first, last + 1};
    build_completions();
  }

  [[nodiscard]] std::int64_t vocab_size() const noexcept override { return vocab_; }
  [[nodiscard]] id_range valid_ids() const noexcept override { return valid_; }
  void check_target(const symbol_target& target, std::string_view where) const override {
    if (!stable_ && target.max_symbols() >= rows_)
      detail::raise<invalid_input>(where, ": this vocabulary's completions do not settle within ", rows_,
                                   " code points, so chunks of up to ", target.max_symbols(),
                                   " symbols cannot be constrained; expected at most ", rows_ - 1);
    if (!reach(between, 0, target, false))
      detail::raise<invalid_input>(where, ": no code of this vocabulary decodes to ", target.min_symbols(),
                                   target.min_rows == target.max_rows ? "" : detail::concat("..", target.max_symbols()),
                                   " symbols in rows of D = ", target.unit);
  }

  [[nodiscard]] bool advance(code_state& s, token_id t, const symbol_target& target) const noexcept override {
    if (!allowed(s, t, target)) return false;
    const std::uint32_t v = trans_[std::size_t(s.partial * vocab_ + t)];
    s.partial = std::uint8_t(v & 7);
    s.symbols += v >> 3;
    ++s.tokens;
    return true;
  }
  [[nodiscard]] bool can_end(const code_state& s, const symbol_target& target) const noexcept override {
    return s.partial == between && target.contains(s.symbols);
  }
  [[nodiscard]] bool any_next(const code_state& s, const symbol_target& target) const noexcept override {
    return reach(s.partial, s.symbols, target, true);
  }
  [[nodiscard]] std::string refusal(const code_state& s, token_id t, const symbol_target& target) const override {
    if (t < 0 || t >= vocab_) return detail::concat("token ", t, " is outside the vocabulary [0, ", vocab_, ")");
    const std::uint32_t v = trans_[std::size_t(s.partial * vocab_ + t)];
    if (v == invalid)
      return detail::concat("token ", t, " is unused, or its bytes cannot follow the ", s.symbols,
                            " code points so far as valid UTF-8", s.partial == between ? "" : " (inside a character)");
    return detail::concat("token ", t, " leaves no way to end on a whole chunk (", s.symbols + (v >> 3),
                          " code points after it, the chunk holds ", target.min_symbols(),
                          target.min_rows == target.max_rows ? "" : detail::concat("..", target.max_symbols()), ")");
  }

  // for automaton_fills
  [[nodiscard]] bool all_allowed(const code_state&, const symbol_target&) const noexcept { return false; }
  [[nodiscard]] auto predicate(const code_state& s, const symbol_target& target) const noexcept {
    // Tokens lead to few distinct (state, count) pairs: memoize completability per pair for this call.
    struct memoized {
      const hf_bpe_automaton* self;
      const std::uint32_t* row;
      code_state at;
      symbol_target target;
      std::array<std::int8_t, states * memo_counts> memo;
      bool operator()(token_id t) noexcept {
        const std::uint32_t v = row[t];
        if (v == invalid) return false;
        const std::uint32_t added = v >> 3;
        const auto next = std::uint8_t(v & 7);
        if (added >= memo_counts) return self->reach(next, at.symbols + added, target, false);
        std::int8_t& m = memo[next * memo_counts + added];
        if (m < 0) m = self->reach(next, at.symbols + added, target, false) ? 1 : 0;
        return m == 1;
      }
    };
    memoized m{this, trans_.data() + s.partial * vocab_, s, target, {}};
    m.memo.fill(-1);
    return m;
  }

 private:
  static constexpr std::uint8_t states = 8;
  static constexpr std::uint32_t invalid = 0xFFFFFFFFu;
  static constexpr std::uint32_t memo_counts = 64;

  // The UTF-8 decoder: 0 between characters; 1, 2, 3 continuation bytes (80..BF) to go; 4 after E0 (A0..BF, then
  // 1); 5 after ED (80..9F, then 1); 6 after F0 (90..BF, then 2); 7 after F4 (80..8F, then 2). −1: invalid.
  [[nodiscard]] static constexpr int step(std::uint8_t s, std::uint8_t b) noexcept {
    const auto cont = [&](std::uint8_t lo, std::uint8_t hi, int to) { return b >= lo && b <= hi ? to : -1; };
    switch (s) {
      case 0:
        if (b < 0x80) return 0;
        if (b >= 0xC2 && b <= 0xDF) return 1;
        if (b == 0xE0) return 4;
        if (b == 0xED) return 5;
        if (b >= 0xE1 && b <= 0xEF) return 2;
        if (b == 0xF0) return 6;
        if (b >= 0xF1 && b <= 0xF3) return 3;
        if (b == 0xF4) return 7;
        return -1;
      case 1: return cont(0x80, 0xBF, 0);
      case 2: return cont(0x80, 0xBF, 1);
      case 3: return cont(0x80, 0xBF, 2);
      case 4: return cont(0xA0, 0xBF, 1);
      case 5: return cont(0x80, 0x9F, 1);
      case 6: return cont(0x90, 0xBF, 2);
      default: return cont(0x80, 0x8F, 2);
    }
  }

  [[nodiscard]] bool allowed(const code_state& s, token_id t, const symbol_target& target) const noexcept {
    if (t < 0 || t >= vocab_) return false;
    const std::uint32_t v = trans_[std::size_t(s.partial * vocab_ + t)];
    return v != invalid && reach(std::uint8_t(v & 7), s.symbols + (v >> 3), target, false);
  }

  [[nodiscard]] bool completes(std::uint8_t s, std::int64_t r) const noexcept {
    return r < rows_ ? table_[std::size_t(r * states + s)] != 0 : last_[s] != 0;
  }

  // Whether some target count n >= c has F(s, n − c); `nonempty`: not by the empty sequence (s between, n = c).
  [[nodiscard]] bool reach(std::uint8_t s, std::int64_t c, const symbol_target& target, bool nonempty) const noexcept {
    std::int64_t k = target.max_rows;
    while (k >= target.min_rows) {
      const std::int64_t r = k * target.unit - c;
      if (r < 0) return false;
      if (r >= rows_) {  // the settled region: one look, then jump to the rows the table holds
        if (last_[s] != 0) return true;
        k = std::min(k - 1, (rows_ - 1 + c) / target.unit);
        continue;
      }
      if (completes(s, r) && (!nonempty || r > 0 || s != between)) return true;
      --k;
    }
    return false;
  }

  // F by rows r = 0, 1, … over the distinct (next state, count) edges of each state, until the last (longest + 1)
  // rows are equal (then every later row equals them) or max_table_rows.
  void build_completions() {
    std::array<std::vector<std::pair<std::uint8_t, std::uint32_t>>, states> edges;
    std::uint32_t longest = 0;
    for (std::uint8_t s = 0; s < states; ++s) {
      for (std::int64_t t = 0; t < vocab_; ++t) {
        const std::uint32_t v = trans_[std::size_t(s * vocab_ + t)];
        if (v != invalid) edges[s].emplace_back(std::uint8_t(v & 7), v >> 3);
      }
      std::sort(edges[s].begin(), edges[s].end());
      edges[s].erase(std::unique(edges[s].begin(), edges[s].end()), edges[s].end());
      for (const auto& e : edges[s]) longest = std::max(longest, e.second);
    }
    const auto window = std::int64_t{longest} + 1;
    for (std::int64_t r = 0; r < max_table_rows; ++r) {
      std::array<std::uint8_t, states> row{};
      row[between] = r == 0;
      for (bool changed = true; changed;) {  // count-0 edges stay within the row and form no cycle
        changed = false;
        for (std::uint8_t s = 0; s < states; ++s) {
          if (row[s] != 0) continue;
          for (const auto& [next, added] : edges[s]) {
            if (added > r) continue;
            const bool ok = added == 0 ? row[next] != 0 : table_[std::size_t((r - added) * states + next)] != 0;
            if (ok) {
              row[s] = 1;
              changed = true;
              break;
            }
          }
        }
      }
      table_.insert(table_.end(), row.begin(), row.end());
      rows_ = r + 1;
      if (r - window >= 1) {
        bool settled = true;
        for (std::int64_t q = r - window + 1; q < r && settled; ++q)
          settled = std::equal(row.begin(), row.end(), table_.begin() + q * states);
        if (settled) {
          last_ = row;
          stable_ = true;
          return;
        }
      }
    }
  }

  std::int64_t vocab_ = 0;
  id_range valid_{};
  std::vector<std::uint32_t> trans_;  // [state · V + id]: (code points completed << 3) | next state, or invalid
  std::vector<std::uint8_t> table_;   // F(s, r) at [r · states + s] for r < rows_
  std::int64_t rows_ = 0;
  std::array<std::uint8_t, states> last_{};  // F(s, r) for r >= rows_ once settled
  bool stable_ = false;
};

/// The constraint hook of the Hugging Face compatible codec.
[[nodiscard]] inline hf_bpe_automaton make_automaton(const hf_bpe& codec, std::optional<symbol_range> /*quantizer*/) {
  return hf_bpe_automaton(codec);
}

}  // namespace acttok
