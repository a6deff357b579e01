// SPDX-License-Identifier: Apache-2.0
// Tests of complexity_targeted_chunker: Algorithm 1 (tie rule, padding, bound), calibration, fast = naive, files.
#include "acttok/chunk/complexity_targeted.hpp"
#include "acttok/normalize/quantile.hpp"
#include "acttok/tokenizer.hpp"

#include "../support/int_codec.hpp"

#include <doctest/doctest.h>

#include <random>
#include <vector>

namespace {

using namespace acttok;
using index = acttok::index;  // not ::index from <strings.h>
using test_tokenizer = tokenizer<quantile_normalizer, complexity_targeted_chunker, dct2, scale_round, test::offset_codec>;

// A measure that sees only the chunk length: complexity(h) = table[h - 1] (0 past the table). Records the chunks.
struct table_measure {
  std::vector<index> table;
  mutable std::vector<matrix_d> seen;
  index operator()(const matrix_d& chunk) const {
    seen.push_back(chunk);
    const auto h = static_cast<std::size_t>(chunk.rows());
    return h <= table.size() ? table[h - 1] : 0;
  }
};

complexity_targeted_chunker with_target(double c, index initial = 2, index max_length = 0, index stride = 1) {
  complexity_targeted_chunker::options o;
  o.initial_length = initial;
  o.max_length = max_length;
  o.stride = stride;
  o.target = c;
  return complexity_targeted_chunker(o);
}

// Random-walk episodes with noise: smooth stretches, pauses and jumps (a bit of everything the bounds meet).
dataset<double> random_episodes(unsigned seed, index count, index dims) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0.0, 0.03), noise(0.0, 0.004);
  std::uniform_int_distribution<index> length(3, 90);
  dataset<double> out;
  for (index e = 0; e < count; ++e) {
    matrix_d ep(length(rng), dims);
    for (index c = 0; c < dims; ++c) {
      double x = 0, v = 0;
      for (index r = 0; r < ep.rows(); ++r) {
        if (r % 23 == 11) v = 0;          // pause
        else v = 0.9 * v + step(rng);
        x += v;
        ep(r, c) = x + noise(rng) + (r % 37 == 36 ? 0.5 : 0.0);  // and a jump now and then
      }
    }
    out.push_back(ep);
  }
  return out;
}

TEST_CASE("the paper's levels and the default bound") {
  CHECK(initial_length_for(complexity_level::level1) == 5);
  CHECK(initial_length_for(complexity_level::level2) == 10);
  CHECK(initial_length_for(complexity_level::level3) == 30);
  CHECK(initial_length_for(complexity_level::level4) == 50);
  const auto k = complexity_targeted_chunker::at_level(complexity_level::level3, 2);
  CHECK(k.initial_length() == 30);
  CHECK(k.stride() == 2);
  CHECK(k.max_length() == 120);  // 4 × initial length
  CHECK_FALSE(k.target().has_value());
  CHECK(complexity_targeted_chunker{}.max_length() == 40);
  CHECK_THROWS_WITH_AS((void)initial_length_for(static_cast<complexity_level>(7)),
                       doctest::Contains("level 7 is not one of the paper's levels 1..4"), acttok::invalid_input);
}

TEST_CASE("tie rule: strict <, so a tie keeps H - 1; never an empty chunk") {
  const matrix_d ep = matrix_d::Zero(20, 1);
  // complexity(1) = 2, complexity(2) = 4: first length reaching C is 2.
  const table_measure m{{2, 4, 9, 9}};
  // C = 3: |4 − 3| = 1 equals |2 − 3| = 1, a tie: H − 1 = 1.
  CHECK(with_target(3.0).windows(ep, m).front() == window{0, 1});
  // C = 3.4: |4 − 3.4| = 0.6 < |2 − 3.4| = 1.4: keep H = 2.
  CHECK(with_target(3.4).windows(ep, m).front() == window{0, 2});
  // C = 2.6: 1.4 > 0.6: H − 1 = 1.
  CHECK(with_target(2.6).windows(ep, m).front() == window{0, 1});
  // H = 1 reaches C = 1 with complexity 2: |2 − 1| = |0 − 1| ties towards the empty chunk; H = 1 is kept.
  CHECK(with_target(1.0).windows(ep, m).front() == window{0, 1});
  // Growth continues while below C: complexity 2, 4, 9 with C = 8.5: H = 3 (|0.5| < |4.5|).
  CHECK(with_target(8.5).windows(ep, m).front() == window{0, 3});
}

TEST_CASE("starts: valid (initial-length windows that fit, as fixed_chunker) or every step") {
  auto k = with_target(1.0, 4, 0, 3);
  CHECK(k.starts(12) == std::vector<index>{0, 3, 6, 9});  // 9 + 4 reaches the end
  CHECK(k.starts(3) == std::vector<index>{0});            // shorter than the initial length: one start
  complexity_targeted_chunker::options o;
  o.initial_length = 4;
  o.stride = 3;
  o.target = 1.0;
  o.starts = chunk_starts::every_step;
  CHECK(complexity_targeted_chunker(o).starts(12) == std::vector<index>{0, 3, 6, 9});
  CHECK(complexity_targeted_chunker(o).starts(13) == std::vector<index>{0, 3, 6, 9, 12});
  CHECK(with_target(1.0, 4).starts(6) == std::vector<index>{0, 1, 2});
}

TEST_CASE("padding past the end repeats the last action; the upper bound caps H") {
  matrix_d ep(4, 2);
  ep << 1, 2, 3, 4, 5, 6, 7, 8;
  // complexity stays below C up to length 6, reaches it at 7: the window grows 3 rows past the end.
  const table_measure m{{1, 1, 1, 1, 1, 1, 5, 5}};
  const auto w = with_target(4.0, 2, 8).windows(ep, m);
  REQUIRE(w.size() == 3);
  CHECK(w[0] == window{0, 7});
  CHECK(w[2] == window{2, 7});
  // The last chunk the literal algorithm measured is start 2's at H = 7: rows 2, 3, then five copies of row 3.
  const matrix_d& seen = m.seen.back();
  REQUIRE(seen.rows() == 7);
  CHECK(seen.row(0) == ep.row(2));
  for (index r = 1; r < 7; ++r) CHECK(seen.row(r) == ep.row(3));
  CHECK(extract_window<double>(ep, w[2]) == seen);
  // Never reaching C: every window has exactly max_length rows.
  const table_measure low{{1, 1, 1, 1, 1, 1, 1, 1}};
  for (const window x : with_target(4.0, 2, 8).windows(ep, low)) CHECK(x.length == 8);
}

TEST_CASE("the fast path caps like the literal algorithm: a robot at rest never reaches C") {
  test_tokenizer tok(quantile_normalizer{}, with_target(5.5, 3, 12), dct2{}, scale_round{}, test::offset_codec{});
  dataset<double> data{matrix_d::Constant(30, 2, 0.3)};
  data[0].col(1).setLinSpaced(30, -1.0, 1.0);
  tok.fit(data);
  matrix_d rest = matrix_d::Constant(25, 2, 0.7);  // only the mean is non-zero: complexity <= D = 2 < 5.5
  const auto fast = tok.chunker().windows(rest, tok.measure());
  const auto naive = detail::naive_targeted_windows(tok.chunker(), rest, [&](const matrix_d& c) {
    return tok.complexity(c);
  });
  CHECK(fast == naive);
  for (const window w : fast) CHECK(w.length == 12);
}

TEST_CASE("calibration is the mean complexity over initial-length windows that fit (a hand computation)") {
  // measure = the sum of the chunk, so each window's complexity is known by hand.
  const auto sum = [](const matrix_d& c) { return static_cast<index>(c.sum()); };
  dataset<double> data{matrix_d(4, 1), matrix_d(1, 1)};
  data[0] << 0, 1, 2, 3;
  data[1] << 5;
  complexity_targeted_chunker::options o;
  o.initial_length = 2;
  complexity_targeted_chunker k(o);
  k.fit(data, sum);
  // [0,1] [1,2] [2,3] → 1, 3, 5; the 1-step episode gives its one padded window [5,5] → 10.
  CHECK(*k.target() == 19.0 / 4.0);
  CHECK_FALSE(k.target_given());
  // A given target is kept by fit.
  auto given = with_target(2.5);
  given.fit(data, sum);
  CHECK(*given.target() == 2.5);
}

TEST_CASE("fast windows and calibration equal the literal algorithm on random data") {
  // D = 12 has windows counted in blocks with the energies' early stop (narrower D counts every window whole).
  for (const index dims : {index{1}, index{3}, index{7}, index{12}}) {
    for (const unsigned seed : {1u, 2u, 3u}) {
      const auto data = random_episodes(seed * 31u + static_cast<unsigned>(dims), 6, dims);
      for (const auto rule : {chunk_starts::valid, chunk_starts::every_step}) {
        complexity_targeted_chunker::options o;
        o.initial_length = 4 + static_cast<index>(seed);
        o.stride = seed == 2 ? 3 : 1;
        o.starts = rule;
        test_tokenizer tok(quantile_normalizer{}, complexity_targeted_chunker(o), dct2{}, scale_round{},
                           test::offset_codec{});
        tok.fit(data);
        const auto measure = [&](const matrix_d& c) { return tok.complexity(c); };
        dataset<double> normalized;
        for (const auto& e : data) normalized.push_back(tok.normalizer().normalize(e));
        CAPTURE(dims);
        CAPTURE(seed);
        CHECK(*tok.chunker().target() ==
              detail::naive_targeted_calibration(o.initial_length, normalized, measure));
        for (const auto& e : normalized)
          CHECK(tok.chunker().windows(e, tok.measure()) == detail::naive_targeted_windows(tok.chunker(), e, measure));
      }
    }
  }
}

TEST_CASE("count_batch: exact counts equal the measure; a bracket below the target contains it") {
  const scale_round q;
  const dct2 t;
  // D = 5 counts every window whole; D = 12 counts long windows in blocks, stopping early with a bracket.
  auto data = random_episodes(11u, 3, 5);
  for (auto& e : random_episodes(12u, 3, 12)) data.push_back(e);
  matrix_d smooth(50, 12);  // few non-zero rows per dimension: long windows are counted in blocks
  for (index r = 0; r < smooth.rows(); ++r)
    for (index c = 0; c < smooth.cols(); ++c)
      smooth(r, c) = 0.3 * std::sin(0.05 * static_cast<double>(r) + static_cast<double>(c)) + 0.01 * static_cast<double>(r % 5);
  data.push_back(smooth);
  for (const auto& episode : data) {
    const index n = episode.rows();
    detail::dct_window_counter counter(episode, n + 70, q.scale());
    for (const index h : {index{1}, index{2}, index{3}, index{7}, index{16}, index{29}, index{45}, index{70}}) {
      std::vector<index> starts;
      for (index s = 0; s < n; s += 2) starts.push_back(s);
      std::vector<detail::dct_window_counter::batch_count> exact(starts.size()), below(starts.size());
      counter.count_batch(h, starts, 0.0, exact);  // target 0: every count exact
      std::vector<index> truth;
      for (const index s : starts) truth.push_back(q.count_nonzero<double>(t.forward(counter.view(s, h))));
      // Targets in the middle and at the low end of the counts: windows stop early, below the target or exact (a low
      // target is short work for the counter, and long windows then take the blocked path).
      std::vector<index> sorted = truth;
      std::sort(sorted.begin(), sorted.end());
      for (const double target : {static_cast<double>(sorted[sorted.size() / 2]) + 0.5,
                                  static_cast<double>(sorted[sorted.size() / 8]) + 0.5}) {
        counter.count_batch(h, starts, target, below);
        CAPTURE(h);
        CAPTURE(target);
        for (std::size_t i = 0; i < starts.size(); ++i) {
          CAPTURE(i);
          if (exact[i].unsure || below[i].unsure) continue;  // only the measure may decide those
          CHECK(exact[i].lo == truth[i]);
          CHECK(exact[i].hi == truth[i]);
          CHECK(below[i].lo <= truth[i]);
          CHECK(truth[i] <= below[i].hi);
          CHECK((below[i].lo == below[i].hi || static_cast<double>(below[i].hi) < target));
        }
      }
    }
  }
}

TEST_CASE("fast windows: identical on every DCT instruction set, and at rounding boundaries") {
  const auto data = random_episodes(5u, 4, 3);
  complexity_targeted_chunker::options o;
  o.initial_length = 6;
  test_tokenizer tok(quantile_normalizer{}, complexity_targeted_chunker(o), dct2{}, scale_round{}, test::offset_codec{});
  tok.fit(data);
  const auto measure = [&](const matrix_d& c) { return tok.complexity(c); };
  const auto detected = detail::active_simd_level();
  for (const auto level : {detail::simd_level::baseline, detail::simd_level::avx2, detail::simd_level::avx512}) {
    CAPTURE(static_cast<int>(detail::set_simd_level(level)));
    for (const auto& raw : data) {
      const matrix_d e = tok.normalizer().normalize(raw);
      CHECK(tok.chunker().windows(e, tok.measure()) == detail::naive_targeted_windows(tok.chunker(), e, measure));
    }
  }
  detail::set_simd_level(detected);

  // Constant stretches at 0.5/(γ√h): the mean coefficient γ·√h·x sits on the rounding tie of round-half-even for
  // h = 4, 9, 16, so the batch cannot decide it and the measure must (the windows still agree).
  matrix_d e(60, 2);
  for (index r = 0; r < 60; ++r) {
    const double hr = r < 20 ? 4.0 : (r < 40 ? 9.0 : 16.0);
    e(r, 0) = 0.05 / std::sqrt(hr);
    e(r, 1) = (r % 7 == 3) ? 0.3 : -0.025;
  }
  const auto k = with_target(3.5, 4, 20);
  const auto exact = [&](const matrix_d& c) { return tok.complexity(c); };
  CHECK(k.windows(e, tok.measure()) == detail::naive_targeted_windows(k, e, exact));
  detail::dct_window_counter counter(e, 80, 10.0);
  std::vector<detail::dct_window_counter::batch_count> c(1);
  const index start[] = {0};
  counter.count_batch(4, start, 0.0, c);
  CHECK(c[0].unsure);  // γ·X_0 = 0.5 up to rounding: undecidable here
}

// A tokenizer whose measure (dct2 + scale_round with this γ) the fast path recognises; nothing needs fitting.
test_tokenizer measuring(double scale) {
  return test_tokenizer(quantile_normalizer{}, complexity_targeted_chunker{}, dct2{}, scale_round{scale},
                        test::offset_codec{});
}

complexity_targeted_chunker chunker_for(double target, index initial, index max_length, index stride,
                                        chunk_starts rule) {
  complexity_targeted_chunker::options o;
  o.initial_length = initial;
  o.max_length = max_length;
  o.stride = stride;
  o.starts = rule;
  o.target = target;
  return complexity_targeted_chunker(o);
}

// The fast windows of `e` equal the literal algorithm's; returns the literal ones.
std::vector<window> same_as_naive(const complexity_targeted_chunker& k, const matrix_d& e, const test_tokenizer& tok) {
  const auto naive = detail::naive_targeted_windows(k, e, [&](const matrix_d& c) { return tok.complexity(c); });
  CHECK(k.windows(e, tok.measure()) == naive);
  return naive;
}

// Episodes built to sit on the bounds' and the quantizer's edges (γ = 10 unless noted in the name).
std::vector<std::pair<std::string, matrix_d>> adversarial_episodes() {
  std::vector<std::pair<std::string, matrix_d>> out;
  out.emplace_back("zeros", matrix_d::Zero(12, 2));
  out.emplace_back("constant", matrix_d::Constant(15, 3, 0.37));
  // The mean coefficient of an h-row constant window is √h·x: γ·√h·x = 0.5 (the round-half-even tie, a zero
  // symbol) for h = 1, 4, 9, 16, 25, just above and just below it for the other columns.
  for (const double rel : {1.0, 1.0 + 1e-15, 1.0 - 1e-15, 1.0 + 1e-9, 1.0 - 1e-9, 1.0 + 1e-6}) {
    matrix_d e(30, 5);
    const double hs[] = {1, 4, 9, 16, 25};
    for (index c = 0; c < 5; ++c) e.col(c).setConstant(rel * 0.05 / std::sqrt(hs[c]));
    out.emplace_back("mean at the tie x" + std::to_string(rel), e);
  }
  // One higher-frequency coefficient at exactly ±0.5/γ (basis row k of length 8, scaled), then a quiet tail.
  for (const index k : {index{1}, index{3}, index{7}}) {
    const auto& b = dct2::basis<double>(8);
    matrix_d e = matrix_d::Constant(20, 2, 0.0);
    for (index n = 0; n < 8; ++n) {
      e(n, 0) = 0.05 * b(k, n);
      e(n, 1) = -0.05 * (1.0 + 1e-13) * b(k, n);
    }
    out.emplace_back("basis row " + std::to_string(k) + " at the tie", e);
  }
  // Symbols at half-integers: γx = ±1.5, ±2.5 (ties that round to even, non-zero) for one-row windows.
  matrix_d half(16, 2);
  for (index r = 0; r < 16; ++r) {
    half(r, 0) = (r % 2 == 0 ? 0.15 : -0.25);
    half(r, 1) = 0.05 * static_cast<double>(r % 3);
  }
  out.emplace_back("half-integers", half);
  // A tiny variance around a constant: Σ_{k≥1} X_k² = h·var near τ² = (0.5/γ)², so the energy bound is tight.
  for (const double delta : {0.05 / std::sqrt(2.0), 0.05 / std::sqrt(2.0) * (1 + 1e-12), 0.0354, 0.0353}) {
    matrix_d e(24, 1);
    for (index r = 0; r < 24; ++r) e(r, 0) = 0.3 + (r % 2 == 0 ? delta : -delta);
    out.emplace_back("alternating around a constant", e);
  }
  // Huge values: x² overflows to infinity in the energies (1e160), or nearly so (1e150); 1e300 itself.
  matrix_d huge(18, 3);
  for (index r = 0; r < 18; ++r) {
    huge(r, 0) = r % 5 == 0 ? 1e160 : 0.1;
    huge(r, 1) = r < 9 ? -1e150 : 1e150;
    huge(r, 2) = r == 7 ? 1e300 : 0.0;
  }
  out.emplace_back("huge", huge);
  // Subnormal values: every symbol is zero, nothing reaches C, except one ordinary step.
  matrix_d tiny(14, 2);
  for (index r = 0; r < 14; ++r) {
    tiny(r, 0) = r % 2 == 0 ? 4.9e-324 : -1e-310;
    tiny(r, 1) = r < 10 ? 1e-310 : 0.8;
  }
  out.emplace_back("subnormal", tiny);
  out.emplace_back("one step", matrix_d::Constant(1, 1, 0.9));
  matrix_d two(2, 1);
  two << -0.4, 0.6;
  out.emplace_back("two steps", two);
  return out;
}

TEST_CASE("fast windows equal the literal algorithm on adversarial episodes, every rule, bound and scale") {
  std::size_t capped = 0, windows = 0;
  for (const double scale : {10.0, 1.0, 1000.0}) {
    const auto tok = measuring(scale);
    for (const auto& [name, e] : adversarial_episodes()) {
      CAPTURE(name);
      CAPTURE(scale);
      const auto d = static_cast<double>(e.cols());
      for (const double target : {0.5, 1.0, 1.5, d, d + 0.5, 2.0 * d, 3.0 * d + 1.0}) {
        for (const index initial : {index{1}, index{2}, index{5}}) {
          for (const index max_length : {initial, 3 * initial + 1}) {
            for (const auto rule : {chunk_starts::valid, chunk_starts::every_step}) {
              for (const index stride : {index{1}, index{2}}) {
                CAPTURE(target);
                CAPTURE(initial);
                CAPTURE(max_length);
                const auto k = chunker_for(target, initial, max_length, stride, rule);
                for (const window w : same_as_naive(k, e, tok)) {
                  ++windows;
                  if (w.length == max_length) ++capped;
                }
              }
            }
          }
        }
      }
    }
  }
  // The cases reach both ends: windows capped at max_length (C out of reach) and windows that stop before it.
  CHECK(capped > 0);
  CHECK(capped < windows);
}

TEST_CASE("the tie data sits where the fast path cannot decide: the measure decides") {
  // γ·X_0 of the 4-row window of 0.025 is 0.5 to rounding: count_batch must report it unsure, not guess.
  const matrix_d e = matrix_d::Constant(8, 1, 0.05 / 2.0);
  detail::dct_window_counter counter(e, 12, 10.0);
  std::vector<detail::dct_window_counter::batch_count> c(1);
  const index start[] = {0};
  counter.count_batch(4, start, 0.0, c);
  CHECK(c[0].unsure);
  // And a constant far from any tie is decided (one non-zero symbol, the mean).
  detail::dct_window_counter clear(matrix_d::Constant(8, 1, 0.3), 12, 10.0);
  clear.count_batch(4, start, 0.0, c);
  CHECK_FALSE(c[0].unsure);
  CHECK(c[0].lo == 1);
  CHECK(c[0].hi == 1);
}

TEST_CASE("D = 1 and H = 1: a one-row window reaching C keeps its row (the tie prefers no empty chunk)") {
  const auto tok = measuring(10.0);
  matrix_d e(6, 1);
  e << 0.3, 0.0, -0.7, 0.04, 0.06, 0.0;
  // Only one length allowed: every window has it.
  for (const window w : same_as_naive(chunker_for(1.0, 1, 1, 1, chunk_starts::every_step), e, tok)) CHECK(w.length == 1);
  // C = 1: a non-zero first row reaches C at H = 1 with |1 − 1| < |0 − 1|: H = 1.
  const auto w = same_as_naive(chunker_for(1.0, 1, 4, 1, chunk_starts::every_step), e, tok);
  REQUIRE(w.size() == 6);
  CHECK(w[0].length == 1);
  CHECK(w[2].length == 1);
  // C = 0.5: the tie |1 − 0.5| = |0 − 0.5| prefers H − 1 = 0, so H = 1 is kept.
  CHECK(same_as_naive(chunker_for(0.5, 1, 4, 1, chunk_starts::every_step), e, tok)[0].length == 1);
}

TEST_CASE("upper_bound covers the measure's count of every shorter window, and stops at its limit") {
  const auto tok = measuring(10.0);
  auto episodes = random_episodes(17u, 4, 3);
  for (const auto& [name, e] : adversarial_episodes()) episodes.push_back(e);
  std::size_t tight = 0;
  for (const auto& e : episodes) {
    const index n = e.rows();
    detail::dct_window_counter counter(e, n + 40, 10.0);
    for (index t = 0; t < n; t += 3) {
      index longest_count = 0;  // max count over h' ≤ h
      for (index h = 1; h <= 40; ++h) {
        longest_count = std::max(longest_count, tok.complexity(counter.view(t, h)));
        const index bound = counter.upper_bound(t, h);
        CAPTURE(t);
        CAPTURE(h);
        CHECK(bound >= longest_count);
        CHECK(bound <= h * e.cols());
        if (bound < h * e.cols()) ++tight;
        // With a limit the search may stop early, but never below the limit unless it is the bound itself.
        const index limit = std::max<index>(1, bound / 2);
        const index stopped = counter.upper_bound(t, h, limit);
        CHECK((stopped == bound || stopped >= limit));
      }
    }
  }
  CHECK(tight > 0);  // the bound is not just the trivial h·D
}

TEST_CASE("the counter prepares rows on demand: counts and bounds do not depend on the order windows are asked in") {
  const auto tok = measuring(10.0);
  for (const auto& e : random_episodes(23u, 3, 4)) {
    const index n = e.rows(), rows = n + 60;
    // One counter asked about its last rows first (everything prepared at once), one asked window by window from
    // the front (prepared in steps): both exact, both bounds above the measure's count.
    detail::dct_window_counter far(e, rows, 10.0), near(e, rows, 10.0);
    std::vector<detail::dct_window_counter::batch_count> c(1);
    far.count_batch(60, std::vector<index>{n}, 0.0, c);
    CHECK((c[0].unsure || c[0].lo == tok.complexity(far.view(n, 60))));
    for (index t = 0; t + 1 < rows; t += 7)
      for (const index h : {index{1}, index{5}, index{13}, index{40}}) {
        if (t + h > rows) continue;
        CAPTURE(t);
        CAPTURE(h);
        const std::vector<index> start{t};
        std::vector<detail::dct_window_counter::batch_count> a(1), b(1);
        near.count_batch(h, start, 0.0, a);
        far.count_batch(h, start, 0.0, b);
        const index truth = tok.complexity(near.view(t, h));
        if (!a[0].unsure) CHECK(a[0].lo == truth);
        if (!b[0].unsure) CHECK(b[0].lo == truth);
        CHECK(near.upper_bound(t, h) >= truth);
        CHECK(far.upper_bound(t, h) >= truth);
      }
  }
}

TEST_CASE("fast windows equal the literal algorithm on random options, integer targets (ties) and scales") {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<index> dims(1, 12), len(1, 60), initial(1, 12), extra(0, 20), stride(1, 3);
  std::uniform_int_distribution<int> kind(0, 3), scale_pick(0, 2);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int trial = 0; trial < 150; ++trial) {
    const index d = dims(rng);
    matrix_d e(len(rng), d);
    for (index c = 0; c < d; ++c) {
      double x = 0.2 * noise(rng);
      const int how = kind(rng);
      for (index r = 0; r < e.rows(); ++r) {
        if (how == 0) x += 0.02 * noise(rng);                      // slow drift
        else if (how == 1) x = (r / 7) % 2 == 0 ? 0.4 : -0.3;      // steps
        else if (how == 2) x += r % 11 == 0 ? 0.3 * noise(rng) : 0; // constant stretches with jumps
        else x = 0.05 * noise(rng);                                 // noise around 0
        e(r, c) = x;
      }
    }
    const double scales[] = {10.0, 3.0, 40.0};
    const auto tok = measuring(scales[scale_pick(rng)]);
    const index init = initial(rng);
    // Integer targets make |count(H) − C| = |count(H − 1) − C| ties common; half-integers never tie.
    const double target = static_cast<double>(std::uniform_int_distribution<index>(1, 3 * init * d)(rng)) +
                          (trial % 3 == 0 ? 0.5 : 0.0);
    const auto rule = trial % 2 == 0 ? chunk_starts::valid : chunk_starts::every_step;
    CAPTURE(trial);
    (void)same_as_naive(chunker_for(target, init, init + extra(rng), stride(rng), rule), e, tok);
  }
}

TEST_CASE("save and load keep the fitted target bit for bit") {
  auto k = with_target(1.0 / 3.0, 7, 30, 2);
  const auto j = k.to_json();
  CHECK(j.at("kind") == "complexity_targeted");
  CHECK(j.at("target_given") == true);
  const auto back = complexity_targeted_chunker::from_json(json::parse(j.dump()));
  CHECK(back == k);
  CHECK(*back.target() == 1.0 / 3.0);
  // Calibrated (not given) and unfitted chunkers round-trip too.
  complexity_targeted_chunker fitted;
  fitted.fit(dataset<double>{matrix_d::Random(40, 3)}, [](const matrix_d& c) { return c.rows() + 1; });
  CHECK(complexity_targeted_chunker::from_json(json::parse(fitted.to_json().dump())) == fitted);
  CHECK(complexity_targeted_chunker::from_json(complexity_targeted_chunker{}.to_json()) == complexity_targeted_chunker{});
}

TEST_CASE("errors name the function, the value and the range") {
  using opts = complexity_targeted_chunker::options;
  CHECK_THROWS_WITH_AS(complexity_targeted_chunker(opts{.initial_length = 0}),
                       "complexity_targeted_chunker: initial_length is 0, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(complexity_targeted_chunker(opts{.stride = -2}),
                       "complexity_targeted_chunker: stride is -2, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(complexity_targeted_chunker(opts{.initial_length = 10, .max_length = 9}),
                       "complexity_targeted_chunker: max_length is 9, expected at least initial_length (10)",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(complexity_targeted_chunker(opts{.target = 0.0}),
                       "complexity_targeted_chunker: target is 0, expected a finite value > 0", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(complexity_targeted_chunker(opts{.target = std::nan("")}),
                       doctest::Contains("target is nan, expected a finite value > 0"), acttok::invalid_input);

  const auto rows = [](const matrix_d& c) { return c.rows(); };
  complexity_targeted_chunker unfitted;
  CHECK_THROWS_WITH_AS((void)unfitted.windows(matrix_d::Zero(5, 2), rows),
                       "complexity_targeted_chunker::windows: no target complexity (call fit, as the tokenizer does, "
                       "or give options.target)",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)with_target(2.0).windows(matrix_d(0, 2), rows),
                       "complexity_targeted_chunker::windows: episode is 0x2, expected at least 1 step and 1 dimension",
                       acttok::invalid_input);
  matrix_d bad = matrix_d::Zero(5, 2);
  bad(3, 1) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS((void)with_target(2.0).windows(bad, rows),
                       "complexity_targeted_chunker::windows: episode row 3 dim 1 is inf, expected a finite value",
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS(unfitted.fit(dataset<double>{}, rows),
                       "complexity_targeted_chunker::fit: the dataset has no episodes", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(unfitted.fit(dataset<double>{matrix_d::Zero(4, 1), bad}, rows),
                       "complexity_targeted_chunker::fit: episode 1 row 3 dim 1 is inf, expected a finite value",
                       acttok::invalid_input);
  // All-zero data quantizes to zeros everywhere: no length can target complexity 0.
  test_tokenizer tok;
  CHECK_THROWS_WITH_AS(tok.fit(dataset<double>{matrix_d::Zero(30, 2)}),
                       "complexity_targeted_chunker::fit: the calibrated target complexity is 0 (every chunk of 10 "
                       "steps quantizes to zeros), expected > 0; give options.target",
                       acttok::invalid_input);

  auto j = with_target(2.0).to_json();
  j["starts"] = "sometimes";
  CHECK_THROWS_WITH_AS((void)complexity_targeted_chunker::from_json(j),
                       "complexity_targeted_chunker::from_json: field 'starts' is 'sometimes', expected valid or "
                       "every_step",
                       acttok::format_error);
  j = with_target(2.0).to_json();
  j["target"] = nullptr;
  CHECK_THROWS_WITH_AS((void)complexity_targeted_chunker::from_json(j),
                       "complexity_targeted_chunker::from_json: field 'target' is null but 'target_given' is true",
                       acttok::format_error);
  j = with_target(2.0).to_json();
  j["target"] = -1.5;
  CHECK_THROWS_WITH_AS((void)complexity_targeted_chunker::from_json(j),
                       "complexity_targeted_chunker::from_json: field 'target' is -1.5, expected a finite value > 0",
                       acttok::format_error);
  j = with_target(2.0).to_json();
  j.erase("max_length");
  CHECK_THROWS_WITH_AS((void)complexity_targeted_chunker::from_json(j),
                       "complexity_targeted_chunker::from_json: field 'max_length' is missing", acttok::format_error);
  j = with_target(2.0, 10).to_json();
  j["max_length"] = 3;
  CHECK_THROWS_WITH_AS((void)complexity_targeted_chunker::from_json(j),
                       doctest::Contains("max_length is 3, expected at least initial_length (10)"),
                       acttok::format_error);
}

}  // namespace
