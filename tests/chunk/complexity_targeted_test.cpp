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
  for (const index dims : {index{1}, index{3}, index{7}}) {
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
  const auto data = random_episodes(11u, 3, 5);
  for (const auto& episode : data) {
    const index n = episode.rows();
    detail::dct_window_counter counter(episode, n + 30, q.scale());
    for (const index h : {index{1}, index{2}, index{3}, index{7}, index{16}, index{29}}) {
      std::vector<index> starts;
      for (index s = 0; s < n; s += 2) starts.push_back(s);
      std::vector<detail::dct_window_counter::batch_count> exact(starts.size()), below(starts.size());
      counter.count_batch(h, starts, 0.0, exact);  // target 0: every count exact
      std::vector<index> truth;
      for (const index s : starts) truth.push_back(q.count_nonzero<double>(t.forward(counter.view(s, h))));
      // A target in the middle of the counts: windows stop early, below it or exact.
      const double target = static_cast<double>(truth[truth.size() / 2]) + 0.5;
      counter.count_batch(h, starts, target, below);
      CAPTURE(h);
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
