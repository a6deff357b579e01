// SPDX-License-Identifier: Apache-2.0
// Constrained decoding on fitted tokenizers of every discrete paradigm: 10,000 codes sampled token by token under
// the mask (seeded) all decode in strict mode; the one-shot calls agree with the incremental state.
#include "acttok/any_tokenizer.hpp"
#include "acttok/data/synthetic.hpp"
#include "acttok/runtime/constrained.hpp"
#include "runtime_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

using namespace acttok;
using acttok::test::bool_mask;
using acttok::test::small_data;

namespace {

any_tokenizer fitted(std::string_view name) {
  auto tok = [&]() -> any_tokenizer {
    if (name == "fast") return {"fast", make_fast({.horizon = 4, .vocab_size = 128})};
    if (name == "stable-fast") {
      stable_fast_options o;
      o.chunker.initial_length = 4;  // chunks of 1..16 rows
      o.vocab_size = 128;
      return {"stable-fast", make_stable_fast(o)};
    }
    // γ = 200 puts code points past U+007F in the alphabet: multi-byte UTF-8, lone lead and continuation bytes
    if (name == "fast-hf") return {"fast-hf", make_fast_hf({.horizon = 4, .scale = 200.0, .vocab_size = 800})};
    if (name == "binning") return {"binning", make_binning({.horizon = 4, .bins = 32})};
    if (name == "bspline") return {"bspline", make_bspline({.horizon = 8, .bins = 32})};
    return {"vq", make_vq({.horizon = 4, .layers = 3, .codes = 16, .iterations = 5})};
  }();
  tok.fit(small_data(), {.threads = 1});
  return tok;
}

struct sampled {
  std::int64_t codes = 0, decoded = 0, dead_ends = 0;
  std::int64_t multibyte = 0;  // Hugging Face: codes with a code point past U+007F (2+ UTF-8 bytes)
  std::map<acttok::index, std::int64_t> rows;  // decoded chunk length → count
  std::string first_failure;
};

// `count` codes drawn uniformly among the allowed ids at every step (ending with probability 1/4 where a chunk may
// end but go on), each decoded in strict mode with the same horizon and D.
sampled sample(const any_tokenizer& tok, std::optional<acttok::index> horizon, int count, std::uint64_t seed) {
  const code_constraint c = tok.constraint(horizon);
  std::mt19937_64 rng(seed);
  const bool_mask mask(c.vocab_size() + 1);
  decode_options opt;
  opt.horizon = horizon;
  sampled out;
  std::vector<token_id> code;
  for (int i = 0; i < count; ++i) {
    constraint_state st = c.start();
    code.clear();
    for (;;) {
      const mask_summary m = st.fill(mask.span());
      if (m.allowed == 0 && !m.end_allowed) {
        ++out.dead_ends;
        break;
      }
      if (m.complete || (m.end_allowed && rng() % 4 == 0) || m.allowed == 0) break;
      auto k = std::int64_t(rng() % std::uint64_t(m.allowed));
      token_id t = 0;
      while (!mask.data[std::size_t(t)] || k-- > 0) ++t;
      st.advance(t);
      code.push_back(t);
    }
    ++out.codes;
    const auto r = tok.try_decode(any_code(code), opt);
    if (const auto* hf = tok.get<fast_hf>()) {
      const auto symbols = hf->codec().try_decode(code);
      if (symbols && std::any_of(symbols.value().begin(), symbols.value().end(),
                                 [&](symbol x) { return x - hf->codec().min_token() >= 0x80; }))
        ++out.multibyte;
    }
    if (r) {
      ++out.decoded;
      ++out.rows[r.value().rows()];
    } else if (out.first_failure.empty()) {
      out.first_failure = r.reason();
    }
  }
  return out;
}

}  // namespace

TEST_CASE("constrained sampling: 10,000 codes per discrete paradigm all decode in strict mode") {
  struct run {
    const char* paradigm;
    std::optional<acttok::index> horizon;
    acttok::index rows_lo, rows_hi;  // decoded chunk lengths expected
  };
  const run runs[] = {{"fast", 4, 4, 4},        {"stable-fast", std::nullopt, 1, 16}, {"stable-fast", 5, 5, 5},
                      {"fast-hf", 4, 4, 4},     {"binning", 4, 4, 4},                 {"bspline", std::nullopt, 8, 8},
                      {"vq", std::nullopt, 4, 4}};
  std::uint64_t seed = 17;
  for (const run& r : runs) {
    CAPTURE(r.paradigm);
    CAPTURE(r.horizon.value_or(0));
    const any_tokenizer tok = fitted(r.paradigm);
    const sampled s = sample(tok, r.horizon, 10000, seed++);
    CHECK(s.dead_ends == 0);
    CHECK(s.first_failure == "");
    CHECK(s.decoded == 10000);
    REQUIRE_FALSE(s.rows.empty());
    CHECK(s.rows.begin()->first >= r.rows_lo);
    CHECK(s.rows.rbegin()->first <= r.rows_hi);
    if (r.rows_lo < r.rows_hi) CHECK(s.rows.size() >= 8);  // Stable-FAST: codes end at many lengths
    if (tok.name() == "fast-hf") CHECK(s.multibyte > 1000);  // the UTF-8 state is exercised
  }
}

TEST_CASE("constrained sampling: the one-shot calls agree with the state, and Stable-FAST completes at max_length") {
  const any_tokenizer tok = fitted("stable-fast");
  const code_constraint c = tok.constraint();
  CHECK(c.target().unit == 3);
  CHECK(c.target().min_rows == 1);
  CHECK(c.target().max_rows == 16);
  const auto code = std::get<std::vector<token_id>>(tok.encode(tok.chunk(small_data()[0]).front()));
  const bool_mask one_shot(tok.vocab_size()), incremental(tok.vocab_size());
  constraint_state st = tok.start_constrained();
  for (std::size_t i = 0; i <= code.size(); ++i) {
    const auto prefix = std::span<const token_id>(code).first(i);
    const mask_summary a = tok.allowed_next(prefix, std::nullopt, std::nullopt, one_shot.span());
    const mask_summary b = st.fill(incremental.span());
    CHECK(a.allowed == b.allowed);
    CHECK(a.end_allowed == b.end_allowed);
    CHECK(std::equal(one_shot.data.get(), one_shot.data.get() + one_shot.size, incremental.data.get()));
    if (i < code.size()) st.advance(code[i]);
  }
  // an encoded chunk is a whole chunk: it may end, and (Stable-FAST) it may also go on unless it has 16 rows
  CHECK(st.can_end());
  CHECK(tok.is_complete(code) == (st.state().symbols == 16 * 3));
  // 16 rows of base symbols: complete, nothing else allowed
  std::vector<token_id> longest;
  constraint_state at_max = c.start();
  while (!at_max.is_complete()) {
    const bool_mask m(c.vocab_size());
    (void)at_max.fill(m.span());
    token_id t = 0;
    while (!m.data[std::size_t(t)]) ++t;
    at_max.advance(t);
    longest.push_back(t);
  }
  CHECK(at_max.state().symbols == 48);
  CHECK(tok.decode(any_code(longest)).rows() == 16);
  CHECK(tok.is_complete(longest));
  const std::string refused =
      "constraint_state::advance: token 0 at position " + std::to_string(longest.size()) + " is not allowed";
  CHECK_THROWS_WITH_AS(at_max.advance(0), doctest::Contains(refused.c_str()), decode_error);
}

TEST_CASE("constrained decoding: export of the id range and terminator, and loud errors for impossible shapes") {
  const any_tokenizer binning = fitted("binning");
  const code_constraint c = binning.constraint();
  const std::int64_t v = binning.vocab_size();
  REQUIRE(v == 32);  // bins 1..32 with ids from 0
  CHECK(c.valid_ids() == id_range{0, 32});
  CHECK(c.terminator() == 32);
  std::vector<std::uint64_t> bits(1, ~std::uint64_t{0});
  const mask_summary m = binning.allowed_next({}, std::nullopt, std::nullopt, std::span<std::uint64_t>(bits));
  CHECK(m.allowed == 32);
  CHECK(bits[0] == 0xFFFFFFFFull);  // 32 ids, no end yet: bit 32 (the end) and the rest cleared
  const std::vector<token_id> whole(12, 7);
  (void)binning.allowed_next(whole, std::nullopt, std::nullopt, std::span<std::uint64_t>(bits));
  CHECK(bits[0] == std::uint64_t{1} << 32);  // only the end
  CHECK_THROWS_WITH_AS((void)binning.constraint(4, 5),
                       doctest::Contains("any_tokenizer::constraint: D is 5, but the tokenizer was fitted on D = 3"),
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)binning.constraint(0), doctest::Contains("the horizon is 0, expected >= 1"),
                       invalid_input);
  const any_tokenizer vq = fitted("vq");
  CHECK_THROWS_WITH_AS((void)vq.constraint(5),
                       doctest::Contains("every code of this residual VQ decodes to 12 values, which is not a chunk "
                                         "of 5 rows of D = 3"),
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)any_tokenizer::make("fast").constraint(),
                       doctest::Contains("any_tokenizer::constraint: the tokenizer is not fitted"), invalid_input);
  any_tokenizer flow("fourier-flow", make_fourier_flow({.horizon = 4}));
  flow.fit(small_data(), {.threads = 1});
  CHECK_THROWS_WITH_AS((void)flow.constraint(),
                       doctest::Contains("the fourier-flow tokenizer has a continuous code"), invalid_input);
  const any_tokenizer fast = fitted("fast");
  CHECK_THROWS_WITH_AS((void)fast.is_complete(std::vector<token_id>{0, 500}),
                       doctest::Contains("token 500 at position 1 is not allowed: token 500 is outside the "
                                         "vocabulary [0, 128)"),
                       decode_error);
}

TEST_CASE("any_tokenizer: decode_with_report forwards to the tokenizer, and a code of the other kind is unusable") {
  const any_tokenizer tok = fitted("binning");
  const decoded good = tok.decode_with_report(any_code(std::vector<token_id>(12, 3)), {.horizon = 4});
  CHECK(good.report.outcome == decode_outcome::exact);
  CHECK(good.report.symbols_found == 12);
  const decoded other = tok.decode_with_report(any_code(std::vector<double>{0.5}));
  CHECK(other.report.outcome == decode_outcome::failed);
  CHECK(other.report.reason == decode_reason::unusable);
  CHECK(other.report.code_length == 1);
  CHECK(other.report.message ==
        "any_tokenizer::decode: a continuous code was given to the binning tokenizer, which expects token ids");
  CHECK(tok.try_decode(any_code(std::vector<double>{0.5})).kind() == decode_reason::unusable);
}
