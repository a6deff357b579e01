// SPDX-License-Identifier: Apache-2.0
// The token-targeted chunker: Stable-FAST's rules on the BPE token count, the fit rounds, files and decode.
#include "acttok/chunk/token_targeted.hpp"
#include "acttok/paradigms.hpp"
#include "acttok/tokenizer.hpp"

#include "../support/files.hpp"

#include "../support/walks.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>

// A named namespace: the area builds as one unity translation unit, beside stable_fast_test.cpp's helpers.
namespace token_targeted_test {

using namespace acttok;
using index = acttok::index;  // not ::index from <strings.h>

using test::smooth_episodes;

// A count model without merges (min_frequency beyond any count): every window of h rows has h·D tokens, so the
// token count is known in closed form.
token_targeted without_merges(double target, index initial_length = 10, index max_length = 0) {
  token_targeted_options o;
  o.chunker.initial_length = initial_length;
  o.chunker.max_length = max_length;
  o.chunker.target = target;
  o.min_frequency = std::numeric_limits<std::uint64_t>::max();
  return make_token_targeted(o);
}

// The rule at a crossing (tokens(h − 1) < T ≤ tokens(h), tokens(0) = 0) for a chunk of H rows, `at(h)` its start's
// token count at length h: H = h when strictly closer to T, else h − 1; or max_length when T is out of reach.
template <class F>
void check_crossing_rule(const F& at, index H, index longest, double target) {
  const bool kept = at(H) >= target && at(H - 1) < target;
  const bool before = H < longest && at(H) < target && at(H + 1) >= target;
  const bool capped = H == longest && at(H) < target;
  CHECK((kept || before || capped));
  if (kept && H > 1) CHECK(std::abs(at(H) - target) < std::abs(at(H - 1) - target));
  if (before) CHECK(std::abs(at(H) - target) <= std::abs(at(H + 1) - target));
}

// Tokens of the window w of a raw episode, with the tokenizer's own codec.
index tokens_of(const token_targeted& tok, const matrix_d& episode, window w) {
  return static_cast<index>(tok.encode(extract_window<double>(episode, w)).size());
}

TEST_CASE("tie rule on tokens: strict <, so a tie keeps H - 1; the closer length wins otherwise") {
  const auto data = smooth_episodes(3, 6, 2);
  // D = 2 and h·D tokens: T = 5 lies midway between h = 2 (4 tokens) and h = 3 (6 tokens), a tie.
  auto tie = without_merges(5.0);
  tie.fit(data);
  CHECK(tie.chunker().count_model().model().merges().empty());
  // Without merges the counts do not depend on the model: round 2 cuts round 1's token-targeted windows again, the
  // fit converges, and the count model is the codec.
  CHECK(tie.chunker().converged());
  CHECK(tie.chunker().rounds_run() == 2);
  CHECK(tie.chunker().count_model() == tie.codec());
  for (const window w : tie.windows(data[0])) CHECK(w.length == 2);
  // T = 5.5: 6 tokens are closer than 4.
  auto longer = without_merges(5.5);
  longer.fit(data);
  for (const window w : longer.windows(data[0])) CHECK(w.length == 3);
  // T = 7.2: 8 tokens (h = 4) are the closest of every length's h·D; the chunker finds them from every start.
  auto closest = without_merges(7.2);
  closest.fit(data);
  for (const window w : closest.windows(data[2])) {
    CHECK(w.length == 4);
    for (index h = 1; h <= closest.chunker().max_length(); ++h)
      CHECK(std::abs(static_cast<double>(tokens_of(closest, data[2], w)) - 7.2) <=
            std::abs(static_cast<double>(2 * h) - 7.2));
  }
  // T = 1: h = 1 has 2 tokens, |2 − 1| = |0 − 1| is a tie with the empty chunk, which is never taken.
  auto one = without_merges(1.0);
  one.fit(data);
  for (const window w : one.windows(data[0])) CHECK(w.length == 1);
}

TEST_CASE("episode end: valid starts, padding past the end, and max_length when the target is out of reach") {
  const auto data = smooth_episodes(4, 6, 2);
  // 2 tokens per row: T = 100 needs 50 rows, beyond max_length 12, so every window has max_length rows.
  auto far = without_merges(100.0, 4, 12);
  far.fit(data);
  const matrix_d& ep = data[1];
  const auto windows = far.windows(ep);
  REQUIRE(windows.size() == static_cast<std::size_t>(ep.rows() - 4 + 1));  // valid starts of initial length 4
  for (std::size_t i = 0; i < windows.size(); ++i) {
    CHECK(windows[i].start == static_cast<index>(i));
    CHECK(windows[i].length == 12);
  }
  // The last windows reach past the end: their padded rows repeat the last action (extract_window), and the
  // codec's tokens are the chunker's count.
  const window last = windows.back();
  CHECK(last.start + last.length > ep.rows());
  CHECK(tokens_of(far, ep, last) == 24);
  // A one-step episode has one start, 0.
  CHECK(far.windows(ep.topRows(1)) == std::vector<window>{{0, 12}});
}

TEST_CASE("each chunk's token count is the closest achievable to the target on smooth data") {
  const auto data = smooth_episodes(7, 30, 3);
  auto tok = make_token_targeted({.vocab_size = 256});
  tok.fit(data);
  const auto& model = tok.chunker().count_model();
  const double target = *tok.chunker().target();
  CHECK(target > 3.0);
  const index longest = tok.chunker().max_length();
  std::set<index> lengths;
  std::size_t checked = 0;
  for (std::size_t e = 0; e < 8; ++e) {
    const matrix_d ep = tok.normalizer().normalize(data[e]);
    // tokens(h) as the chunker counts them: the count model's code length of the window's rounded DCT
    detail::token_window_counter<> counter;
    counter.reset(ep, ep.rows() + longest, tok.transform(), tok.quantizer().scale(), model);
    for (const window w : tok.chunker().windows(ep, tok.measure())) {
      std::vector<index> n(static_cast<std::size_t>(longest + 1), 0);
      for (index h = 1; h <= longest; ++h) n[static_cast<std::size_t>(h)] = counter.tokens(w.start, h);
      // The count is the count model's code length (a window inside the alphabet: no symbol clamped).
      const matrix_i s = scale_round(tok.quantizer().scale())
                             .quantize(tok.transform().forward(extract_window<double>(ep, w)));
      if (s.minCoeff() >= model.alphabet().lo && s.maxCoeff() <= model.alphabet().hi)
        CHECK(static_cast<index>(model.encode(std::span<const symbol>(s.data(), static_cast<std::size_t>(s.size())))
                                     .size()) == n[static_cast<std::size_t>(w.length)]);
      // The rule at the crossing (n[0] = 0).
      const auto at = [&](index h) { return static_cast<double>(n[static_cast<std::size_t>(h)]); };
      const index H = w.length;
      check_crossing_rule(at, H, longest, target);
      // Where tokens grow with h up to one past the chunk, no shorter or one longer chunk is closer to T. (Over
      // every length they do not grow: a merge can shorten a code by a token when a row is added.)
      const index last = std::min(H + 1, longest);
      bool grows = true;
      for (index h = 1; h <= last; ++h) grows &= at(h) >= at(h - 1);
      if (!grows) continue;
      for (index h = 1; h <= last; ++h) CHECK(std::abs(at(H) - target) <= std::abs(at(h) - target));
      lengths.insert(w.length);
      ++checked;
    }
  }
  CHECK(checked > 100);
  CHECK(lengths.size() > 1);  // variable-length chunks
}

TEST_CASE("fit is deterministic: the same data gives the same file on any thread count") {
  const auto data = smooth_episodes(11, 24, 2);
  auto one = make_token_targeted({.vocab_size = 200});
  auto two = make_token_targeted({.vocab_size = 200});
  one.fit(data, fit_options{1});
  two.fit(data, fit_options{2});
  CHECK(one.to_json().dump() == two.to_json().dump());
  CHECK(one.chunker().rounds_run() >= 1);
  CHECK(one.chunker().rounds_run() <= token_targeted_chunker::default_rounds);
  for (const auto& ep : data) CHECK(one.windows(ep) == two.windows(ep));
  // One round is round 1 alone: the BPE of Stable-FAST's windows and the target under it.
  auto single = make_token_targeted({.chunker = {.rounds = 1}, .vocab_size = 200});
  single.fit(data);
  CHECK(single.chunker().rounds_run() == 1);
  CHECK_FALSE(single.chunker().converged());
}

TEST_CASE("decode infers H; actions_in agrees; save and load keep every window") {
  const auto data = smooth_episodes(5, 30, 3);
  auto tok = make_token_targeted({.vocab_size = 256});
  tok.fit(data);
  for (std::size_t e = 0; e < 4; ++e) {
    for (const auto& chunk : tok.chunk(data[e])) {
      const auto code = tok.encode(chunk);
      CHECK(actions_in(tok, code) == chunk.rows());
      const matrix_d back = tok.decode(code);
      REQUIRE(back.rows() == chunk.rows());
      // Rounding to 1/γ in the DCT domain moves a sample by at most √(2H)/(2γ) normalized units.
      const double bound = std::sqrt(2.0 * static_cast<double>(chunk.rows())) * 0.05;
      const matrix_d err = tok.normalizer().normalize(back) - tok.normalizer().normalize(chunk);
      CHECK(err.cwiseAbs().maxCoeff() <= bound);
    }
  }
  const test::scratch_dir scratch("token_targeted_test");
  const auto path = scratch / "tok.json";
  tok.save(path);
  const auto loaded = token_targeted::load(path);
  CHECK(loaded.chunker() == tok.chunker());
  for (std::size_t e = 0; e < data.size(); e += 7) CHECK(loaded.windows(data[e]) == tok.windows(data[e]));
  CHECK(token_targeted_chunker::from_json(json::parse(tok.chunker().to_json().dump())) == tok.chunker());
  CHECK(token_targeted_chunker::from_json(token_targeted_chunker{}.to_json()) == token_targeted_chunker{});
}

TEST_CASE("errors name the function, the value and the range") {
  using opts = token_targeted_chunker::options;
  CHECK_THROWS_WITH_AS(token_targeted_chunker(opts{.rounds = 0}),
                       "token_targeted_chunker: rounds is 0, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(token_targeted_chunker(opts{.target = -1.0}),
                       "token_targeted_chunker: target is -1, expected a finite value > 0", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(token_targeted_chunker(opts{.initial_length = 0}),
                       doctest::Contains("initial_length is 0, expected at least 1"), acttok::invalid_input);

  token_targeted unfitted = make_token_targeted();
  CHECK_THROWS_WITH_AS((void)unfitted.chunker().windows(matrix_d::Zero(5, 2), unfitted.measure()),
                       "token_targeted_chunker::windows: no count model and target (call fit, as the tokenizer does)",
                       acttok::invalid_input);
  // All-zero data: round 1's Stable-FAST calibration has nothing to target.
  CHECK_THROWS_WITH_AS(unfitted.fit(dataset<double>{matrix_d::Zero(30, 2)}),
                       doctest::Contains("token_targeted_chunker::fit: round 1 (Stable-FAST's windows): "
                                         "complexity_targeted_chunker::fit: the calibrated target complexity is 0"),
                       acttok::invalid_input);

  auto tok = make_token_targeted({.vocab_size = 128});
  tok.fit(smooth_episodes(2, 10, 2));
  CHECK_THROWS_WITH_AS((void)tok.chunker().windows(matrix_d(0, 2), tok.measure()),
                       "token_targeted_chunker::windows: episode is 0x2, expected at least 1 step and 1 dimension",
                       acttok::invalid_input);
  auto j = tok.chunker().to_json();
  j["rounds_run"] = 9;
  CHECK_THROWS_WITH_AS((void)token_targeted_chunker::from_json(j),
                       "token_targeted_chunker::from_json: field 'rounds_run' is 9, expected 0 to rounds (4)",
                       acttok::format_error);
  j = tok.chunker().to_json();
  j["starts"] = "sometimes";
  CHECK_THROWS_WITH_AS((void)token_targeted_chunker::from_json(j),
                       doctest::Contains("token_targeted_chunker::from_json: complexity_targeted_chunker::from_json: "
                                         "field 'starts' is 'sometimes'"),
                       acttok::format_error);
  j = tok.chunker().to_json();
  j["count_model"]["merges"] = json::array({json::array({0, 1})});
  CHECK_THROWS_WITH_AS((void)token_targeted_chunker::from_json(j), doctest::Contains("bpe::from_json: merges[0]"),
                       acttok::format_error);
}

// The tiles of an episode of n steps run from 0 to n (or past it), one after another.
void check_consecutive(const std::vector<window>& tiles, index n) {
  REQUIRE_FALSE(tiles.empty());
  CHECK(tiles.front().start == 0);
  for (std::size_t i = 1; i < tiles.size(); ++i) CHECK(tiles[i].start == tiles[i - 1].start + tiles[i - 1].length);
  CHECK(tiles.back().start < n);
  CHECK(tiles.back().start + tiles.back().length >= n);
}

TEST_CASE("after fit the chunker counts with the codec: each chunk's count is its code length") {
  const auto data = smooth_episodes(9, 30, 3);
  // One round: the count model is the BPE of Stable-FAST's windows, the codec that of the token-targeted windows
  // cut with it; the two differ, and the tokenizer hands its codec to the chunker.
  // Its windows can reach a little beyond the alphabet fitted on the earlier ones: saturated, as the counter does.
  auto tok = make_token_targeted({.chunker = {.rounds = 1}, .vocab_size = 256, .symbols = out_of_range::saturate});
  tok.fit(data);
  CHECK_FALSE(tok.chunker().converged());
  CHECK(tok.chunker().count_model() == tok.codec());
  const auto& model = tok.chunker().count_model();
  std::size_t checked = 0;
  for (std::size_t e = 0; e < 8; ++e) {
    const matrix_d ep = tok.normalizer().normalize(data[e]);
    detail::token_window_counter<> counter;
    counter.reset(ep, ep.rows() + tok.chunker().max_length(), tok.transform(), tok.quantizer().scale(), model);
    for (const window w : tok.windows(data[e])) {
      CHECK(tokens_of(tok, data[e], w) == counter.tokens(w.start, w.length));
      ++checked;
    }
  }
  CHECK(checked > 100);
  // The chunker alone keeps the count model of its last round.
  token_targeted_chunker alone = tok.chunker();
  CHECK_THROWS_WITH_AS(alone.count_with(bpe{}), "token_targeted_chunker::count_with: the codec is not fitted",
                       acttok::invalid_input);
}

TEST_CASE("tiles: an episode cut one chunk after another, each the rule's decision at its own start") {
  const auto data = smooth_episodes(13, 40, 3);
  // Training windows every 3 steps: most tiles start between two window starts.
  auto tok = make_token_targeted({.chunker = {.stride = 3}, .vocab_size = 256});
  tok.fit(data);
  const auto& model = tok.chunker().count_model();
  const double target = *tok.chunker().target();
  const index longest = tok.chunker().max_length();
  std::size_t between = 0, checked = 0;
  for (std::size_t e = 0; e < 10; ++e) {
    const matrix_d ep = tok.normalizer().normalize(data[e]);
    const auto tiles = tok.tiles(data[e]);
    check_consecutive(tiles, ep.rows());
    CHECK(tok.chunker().tiles(ep, tok.measure()) == tiles);
    detail::token_window_counter<> counter;
    counter.reset(ep, ep.rows() + longest, tok.transform(), tok.quantizer().scale(), model);
    for (const window w : tiles) {
      between += w.start % 3 != 0 ? 1U : 0U;
      // Stable-FAST's rule at the tile's own start (as the windows test checks it at window starts).
      const auto at = [&](index h) { return h == 0 ? 0.0 : static_cast<double>(counter.tokens(w.start, h)); };
      const index H = w.length;
      check_crossing_rule(at, H, longest, target);
      ++checked;
    }
  }
  CHECK(between > checked / 3);
  // Without merges the counts are h·D (D = 3): T = 5.5 is met by 2 rows (6 tokens) from every start.
  auto plain = without_merges(5.5);
  plain.fit(data);
  const auto tiles = plain.tiles(data[0]);
  check_consecutive(tiles, data[0].rows());
  for (std::size_t i = 0; i + 1 < tiles.size(); ++i) CHECK(tiles[i].length == 2);
  CHECK_THROWS_WITH_AS((void)make_token_targeted().chunker().tiles(matrix_d::Zero(5, 2), tok.measure()),
                       "token_targeted_chunker::tiles: no count model and target (call fit, as the tokenizer does)",
                       acttok::invalid_input);
}

TEST_CASE("Stable-FAST's tiles are its windows at every step's start, taken one after another") {
  const auto data = smooth_episodes(17, 40, 3);
  auto sparse = make_stable_fast({.chunker = {.stride = 4}, .vocab_size = 256});
  sparse.fit(data);
  // The same chunker with every step a start (the target, calibrated on every chunk of the initial length, does
  // not depend on the stride).
  complexity_targeted_chunker::options o;
  o.starts = chunk_starts::every_step;
  o.target = *sparse.chunker().target();
  const complexity_targeted_chunker every(o);
  std::size_t differs = 0;
  for (std::size_t e = 0; e < 10; ++e) {
    const matrix_d ep = sparse.normalizer().normalize(data[e]);
    const auto tiles = sparse.tiles(data[e]);
    check_consecutive(tiles, ep.rows());
    const auto all = every.windows(ep, sparse.measure());
    for (const window w : tiles) CHECK(w == all[static_cast<std::size_t>(w.start)]);
    // Tiling the sparse windows takes another start's length for a tile between two starts.
    differs += detail::tile(sparse.windows(data[e]), ep.rows()) != tiles ? 1U : 0U;
  }
  CHECK(differs > 0);
  // A fixed chunker's tiles are fixed_chunker(H, H).
  auto fixed = make_fast({.horizon = 7, .vocab_size = 256});
  fixed.fit(data);
  CHECK(fixed.tiles(data[3]) == fixed_chunker(7, 7).windows(data[3].rows()));
}

}  // namespace token_targeted_test
