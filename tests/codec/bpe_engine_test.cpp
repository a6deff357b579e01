// SPDX-License-Identifier: Apache-2.0
// acttok: tests of the BPE engine against slow, literal references (HF Word::merge_all, BpeTrainer::do_train).
#include "acttok/codec/detail/bpe_engine.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <random>
#include <span>
#include <set>
#include <utility>
#include <vector>

namespace {

using acttok::token_id;
using acttok::detail::bpe_merge;
using acttok::detail::bpe_model;
using acttok::detail::bpe_train_options;
using acttok::detail::bpe_word;
using pair_t = std::pair<token_id, token_id>;

// Slow encode: repeatedly merge the lowest-rank pair (the rank of a pair's last entry), leftmost on ties.
std::vector<token_id> slow_encode(const std::vector<bpe_merge>& merges, std::vector<token_id> s) {
  std::map<pair_t, std::size_t> rank;
  for (std::size_t i = 0; i < merges.size(); ++i) rank[{merges[i].left, merges[i].right}] = i;
  while (s.size() > 1) {
    std::size_t best = merges.size(), at = 0;
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      const auto it = rank.find({s[i], s[i + 1]});
      if (it != rank.end() && it->second < best) best = it->second, at = i;
    }
    if (best == merges.size()) break;
    s[at] = merges[best].result;
    s.erase(s.begin() + static_cast<std::ptrdiff_t>(at) + 1);
  }
  return s;
}

// Slow trainer that follows HF BpeTrainer::do_train and Word::merge literally: words as vectors that are scanned
// and shifted, pair_counts and where_to_update as maps, the queue as a list searched for its maximum (count, then
// the smaller pair, then the entry queued first — acttok's rule where HF's order is HashMap-dependent).
std::vector<bpe_merge> slow_train(const std::vector<bpe_word>& input, std::int32_t alphabet,
                                  const bpe_train_options& o) {
  struct sym {
    token_id c;
    std::size_t len;
  };
  std::vector<std::vector<sym>> words;
  std::vector<std::int64_t> counts;
  for (const auto& w : input) {
    std::vector<sym> v;
    for (token_id c : w.symbols) v.push_back({c, 1});
    words.push_back(v);
    counts.push_back(static_cast<std::int64_t>(w.count));
  }
  std::map<std::vector<token_id>, token_id> word_to_id;
  std::vector<std::vector<token_id>> id_to_word;
  for (token_id i = 0; i < alphabet; ++i) word_to_id[{i}] = i, id_to_word.push_back({i});
  std::map<pair_t, std::int64_t> pair_counts;
  std::map<pair_t, std::set<std::size_t>> where_to_update;
  for (std::size_t i = 0; i < words.size(); ++i)
    for (std::size_t j = 0; j + 1 < words[i].size(); ++j) {
      const pair_t p{words[i][j].c, words[i][j + 1].c};
      pair_counts[p] += counts[i];
      where_to_update[p].insert(i);
    }
  struct qe {
    std::int64_t count;
    pair_t pair;
    std::uint64_t seq;
    std::set<std::size_t> pos;
  };
  std::vector<qe> queue;
  std::uint64_t seq = 0;
  auto drain = [&] {
    for (auto& [p, pos] : where_to_update)
      if (pair_counts[p] > 0) queue.push_back({pair_counts[p], p, seq++, std::move(pos)});
    where_to_update.clear();
  };
  drain();
  const std::size_t max_len = o.max_token_length == 0 ? SIZE_MAX : o.max_token_length;
  std::vector<bpe_merge> merges;
  while (static_cast<std::int64_t>(word_to_id.size()) < o.vocab_size && !queue.empty()) {
    auto best = queue.begin();
    for (auto it = queue.begin(); it != queue.end(); ++it) {
      if (it->count != best->count ? it->count > best->count
                                   : (it->pair != best->pair ? it->pair < best->pair : it->seq < best->seq))
        best = it;
    }
    qe top = std::move(*best);
    queue.erase(best);
    if (top.count != pair_counts[top.pair]) {
      top.count = pair_counts[top.pair];
      top.seq = seq++;
      queue.push_back(std::move(top));
      continue;
    }
    if (top.count < 1 || o.min_frequency > static_cast<std::uint64_t>(top.count)) break;
    std::vector<token_id> token = id_to_word[static_cast<std::size_t>(top.pair.first)];
    const auto& b = id_to_word[static_cast<std::size_t>(top.pair.second)];
    token.insert(token.end(), b.begin(), b.end());
    token_id id;
    if (auto it = word_to_id.find(token); it != word_to_id.end()) {
      id = it->second;
    } else {
      id = static_cast<token_id>(id_to_word.size());
      word_to_id[token] = id;
      id_to_word.push_back(token);
    }
    merges.push_back({top.pair.first, top.pair.second, id});
    for (std::size_t iw : top.pos) {
      auto& s = words[iw];
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (!(s[i].c == top.pair.first && i + 1 < s.size() && s[i + 1].c == top.pair.second)) continue;
        const sym first = s[i], second = s[i + 1];
        const sym merged{id, first.len + second.len};
        std::vector<std::pair<pair_t, int>> changes;
        if (i > 0) {
          changes.push_back({{s[i - 1].c, first.c}, -1});
          if (s[i - 1].len + merged.len < max_len) changes.push_back({{s[i - 1].c, id}, 1});
        }
        s.insert(s.begin() + static_cast<std::ptrdiff_t>(i), merged);
        s.erase(s.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        s.erase(s.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        if (i < s.size() - 1) {
          changes.push_back({{second.c, s[i + 1].c}, -1});
          if (s[i + 1].len + merged.len < max_len) changes.push_back({{id, s[i + 1].c}, 1});
        }
        for (const auto& [p, change] : changes) {
          pair_counts[p] += change * counts[iw];
          if (change > 0) where_to_update[p].insert(iw);
        }
      }
    }
    drain();
  }
  return merges;
}

std::vector<bpe_word> random_words(std::mt19937& rng, std::int32_t alphabet) {
  std::uniform_int_distribution<int> n_words(1, 25), length(0, 14), count(1, 3), runs(0, 3);
  std::uniform_int_distribution<token_id> letter(0, alphabet - 1);
  std::vector<bpe_word> words(static_cast<std::size_t>(n_words(rng)));
  for (auto& w : words) {
    const int n = length(rng);
    for (int i = 0; i < n; ++i) {
      // runs of one letter make the overlapping "aaaa" windows common
      const token_id c = letter(rng);
      for (int k = runs(rng) == 0 ? 3 : 1; k > 0; --k) w.symbols.push_back(c);
    }
    w.count = static_cast<std::uint64_t>(count(rng));
  }
  return words;
}

// A valid merge list built at random (duplicates and re-created tokens included), to test encode beyond what
// training produces.
std::vector<bpe_merge> random_merges(std::mt19937& rng, std::int32_t alphabet, int n) {
  acttok::detail::bpe_vocab vocab(alphabet);
  std::vector<bpe_merge> merges;
  for (int i = 0; i < n; ++i) {
    std::uniform_int_distribution<token_id> any(0, static_cast<token_id>(vocab.size() - 1));
    const token_id l = any(rng), r = any(rng);
    token_id id = vocab.find_concat(l, r);
    if (id < 0) id = vocab.add_concat(l, r);
    merges.push_back({l, r, id});
  }
  return merges;
}

// Even trials: a random merge list of up to `size` merges (it may re-create tokens); odd trials: a model trained on
// random words up to `size` merges.
std::vector<bpe_merge> random_or_trained_merges(std::mt19937& rng, std::int32_t alphabet, int trial, int size) {
  if (trial % 2 == 0) return random_merges(rng, alphabet, 1 + trial % size);
  bpe_train_options o{alphabet + size};
  o.min_frequency = 0;
  return acttok::detail::train_bpe(random_words(rng, alphabet), alphabet, o).merges();
}

// `n` words of `length` symbols walking by −1, 0 or +1 from `start`, clamped to [0, hi]; each counted once.
std::vector<bpe_word> walk_words(std::mt19937& rng, std::size_t n, int length, token_id start, token_id hi) {
  std::uniform_int_distribution<token_id> step(-1, 1);
  std::vector<bpe_word> words(n);
  for (auto& w : words) {
    token_id x = start;
    for (int i = 0; i < length; ++i) w.symbols.push_back(x = std::clamp(x + step(rng), 0, hi));
    w.count = 1;
  }
  return words;
}

// Every way encode can take (a forced path falls back to the heap where it does not apply).
constexpr bpe_model::encode_path every_path[] = {bpe_model::encode_path::automatic, bpe_model::encode_path::by_heap,
                                                 bpe_model::encode_path::by_level, bpe_model::encode_path::by_scan};

std::vector<token_id> encoded(const bpe_model& model, std::span<const token_id> symbols, bpe_model::encode_path path) {
  std::vector<token_id> out{-7};  // encode appends: what is there stays
  model.encode(symbols, out, path);
  REQUIRE(out.front() == -7);
  return {out.begin() + 1, out.end()};
}

}  // namespace

TEST_CASE("bpe engine: training matches the literal HF reference on random word sets") {
  std::mt19937 rng(12345);
  int length_limited = 0, stopped_early = 0, filled = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const std::int32_t alphabet = 1 + trial % 4;
    const auto words = random_words(rng, alphabet);
    bpe_train_options o{alphabet + (trial * 7) % 45};
    o.min_frequency = static_cast<std::uint64_t>(trial % 4);
    o.max_token_length = trial % 5 == 0 ? 0 : static_cast<std::size_t>(1 + trial % 6);
    o.threads = 1 + static_cast<unsigned>(trial % 2);
    const auto expected = slow_train(words, alphabet, o);
    const auto model = acttok::detail::train_bpe(words, alphabet, o);
    CAPTURE(trial);
    REQUIRE(model.merges() == expected);
    (model.vocab_size() < o.vocab_size ? stopped_early : filled) += 1;
    if (o.max_token_length != 0) {
      bpe_train_options unlimited = o;
      unlimited.max_token_length = 0;
      length_limited += acttok::detail::train_bpe(words, alphabet, unlimited).merges() != expected ? 1 : 0;
      for (const auto& m : model.merges()) {
        // HF's `len + len < max_length` is strict: only base pairs (counted before any merge) reach the limit
        const bool base_pair = m.left < alphabet && m.right < alphabet;
        CHECK((base_pair || model.expansion(m.result).size() < o.max_token_length));
      }
    }
  }
  // the behaviours the reference exists for must actually have been exercised
  CHECK(length_limited > 20);
  CHECK(stopped_early > 20);
  CHECK(filled > 20);
}

TEST_CASE("bpe engine: training stops at vocab_size, min_frequency and an empty queue") {
  // "abab" x1 and "ab" x1: (a, b) has count 3, then (ab, ab) count 1
  const std::vector<bpe_word> words{{{0, 1, 0, 1}, 1}, {{0, 1}, 1}};
  bpe_train_options o{100};
  o.min_frequency = 0;
  CHECK(acttok::detail::train_bpe(words, 2, o).merges() == std::vector<bpe_merge>{{0, 1, 2}, {2, 2, 3}});
  o.min_frequency = 2;
  CHECK(acttok::detail::train_bpe(words, 2, o).merges() == std::vector<bpe_merge>{{0, 1, 2}});
  o.min_frequency = 4;
  CHECK(acttok::detail::train_bpe(words, 2, o).merges().empty());
  o = bpe_train_options{3};
  o.min_frequency = 0;
  CHECK(acttok::detail::train_bpe(words, 2, o).vocab_size() == 3);
  o.vocab_size = 2;  // the alphabet alone fills it
  CHECK(acttok::detail::train_bpe(words, 2, o).merges().empty());
}

TEST_CASE("bpe engine: overlapping windows count twice, as in HF") {
  // "aaa": (a, a) counts 2 although only one merge fits; "aaaa" becomes (aa)(aa)
  const std::vector<bpe_word> words{{{0, 0, 0, 0}, 1}};
  bpe_train_options o{10};
  o.min_frequency = 0;
  const auto model = acttok::detail::train_bpe(words, 1, o);
  CHECK(model.merges() == std::vector<bpe_merge>{{0, 0, 1}, {1, 1, 2}});
  std::vector<token_id> out;
  model.encode(std::vector<token_id>{0, 0, 0, 0, 0}, out);
  CHECK(out == std::vector<token_id>{2, 0});
}

TEST_CASE("bpe engine: encode matches the slow reference") {
  std::mt19937 rng(777);
  for (int trial = 0; trial < 300; ++trial) {
    const std::int32_t alphabet = 1 + trial % 5;
    const auto merges = random_or_trained_merges(rng, alphabet, trial, 30);
    const bpe_model model(alphabet, merges);
    for (const auto& w : random_words(rng, alphabet)) {
      std::vector<token_id> out{-7};  // encode appends
      model.encode(w.symbols, out);
      CAPTURE(trial);
      REQUIRE(std::vector<token_id>(out.begin() + 1, out.end()) == slow_encode(merges, w.symbols));
      std::vector<token_id> back;
      for (std::size_t i = 1; i < out.size(); ++i)
        for (token_id b : model.expansion(out[i])) back.push_back(b);
      CHECK(back == w.symbols);
    }
  }
}

TEST_CASE("bpe engine: training gives the same model for any thread count") {
  std::mt19937 rng(99);
  std::vector<bpe_word> words(3000);
  std::uniform_int_distribution<token_id> step(-1, 1);
  for (auto& w : words) {
    token_id x = 8;
    for (int i = 0; i < 60; ++i) w.symbols.push_back(x = std::clamp(x + step(rng), 0, 15));
    w.count = 1;
  }
  bpe_train_options o{200};
  o.threads = 1;
  const auto one = acttok::detail::train_bpe(words, 16, o);
  o.threads = 3;
  CHECK(acttok::detail::train_bpe(words, 16, o) == one);
  CHECK(one.vocab_size() == 200);
}

TEST_CASE("bpe engine: model validation names the merge") {
  using acttok::format_error;
  CHECK_THROWS_WITH_AS(bpe_model(0, {}), doctest::Contains("alphabet_size is 0"), format_error);
  CHECK_THROWS_WITH_AS(bpe_model(2, {{0, 2, 2}}), doctest::Contains("merge 0 has right id 2; expected an id in [0, 2)"),
                       format_error);
  CHECK_THROWS_WITH_AS(bpe_model(2, {{0, 1, 2}, {-1, 1, 3}}),
                       doctest::Contains("merge 1 has left id -1; expected an id in [0, 3)"), format_error);
  CHECK_THROWS_WITH_AS(bpe_model(2, {{0, 1, 5}}), doctest::Contains("merge 0 (0, 1) has result id 5; expected 2"),
                       format_error);
  // (0, 12) = "aab" already exists as (2, 1): the result must be that token
  CHECK_THROWS_WITH_AS(bpe_model(2, {{0, 0, 2}, {2, 1, 3}, {0, 1, 4}, {0, 4, 5}}),
                       doctest::Contains("merge 3 (0, 4) has result id 5; expected 3 (the existing token"),
                       format_error);
  // a doubling merge list is refused before it allocates 2^40 symbols
  std::vector<bpe_merge> doubling;
  for (token_id i = 0; i < 40; ++i) doubling.push_back({i, i, i + 1});
  CHECK_THROWS_WITH_AS(bpe_model(1, doubling), doctest::Contains("token expansions are limited"), format_error);
  const bpe_model ok(2, {{0, 1, 2}, {0, 1, 2}});  // a duplicate pair is legal (HF records re-merges)
  CHECK(ok.vocab_size() == 3);
  CHECK(ok.rank(0, 1) == 1);  // the later entry wins
  CHECK_THROWS_WITH_AS((void)ok.expansion(3), doctest::Contains("token 3 is outside the vocabulary [0, 3)"),
                       acttok::invalid_input);
  std::vector<token_id> out;
  CHECK_THROWS_WITH_AS(ok.encode(std::vector<token_id>{0, 2}, out),
                       doctest::Contains("base id 2 at position 1 is outside the alphabet [0, 2)"),
                       acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)acttok::detail::train_bpe(std::vector<bpe_word>{{{0, 1}, 1}, {{1, 3}, 1}}, 2,
                                                       bpe_train_options{10}),
                       doctest::Contains("symbol 3 at position 1 of word 1 is outside the alphabet [0, 2)"),
                       acttok::invalid_input);
}

TEST_CASE("bpe engine: encode of long sequences matches the slow reference") {
  // long words make deep heaps, many in-place key updates and long merged tokens
  std::mt19937 rng(4242);
  const auto train = walk_words(rng, 200, 300, 4, 8);
  const auto model = acttok::detail::train_bpe(train, 9, bpe_train_options{400});
  for (int trial = 0; trial < 6; ++trial) {
    const std::vector<token_id> s = walk_words(rng, 1, 200 + 100 * trial, 4, 8).front().symbols;
    std::vector<token_id> out;
    model.encode(s, out);
    CAPTURE(trial);
    CHECK(out.size() < s.size() / 3);  // the merges really apply
    CHECK(out == slow_encode(model.merges(), s));
  }
}

TEST_CASE("bpe engine: every encode path equals the slow reference with and without the dense table of base pairs") {
  // Alphabet 300 keeps the dense base-pair table (300² entries); 400 is past its limit, so the first ranks are
  // hashed. Walks over the upper ids, so the large alphabet's pairs really occur; lengths 2 and 3 take encode_short.
  std::mt19937 rng(97531);
  for (const token_id alphabet : {300, 400}) {
    const auto train = walk_words(rng, 100, 400, alphabet - 20, alphabet - 1);
    const auto model = acttok::detail::train_bpe(train, alphabet, bpe_train_options{alphabet + 300});
    REQUIRE(model.rank_monotone());
    for (int length : {2, 3, 4, 50, 64, 65, 400}) {
      for (const auto& w : walk_words(rng, 20, length, alphabet - 10, alphabet - 1)) {
        CAPTURE(alphabet);
        CAPTURE(length);
        const auto expected = slow_encode(model.merges(), w.symbols);
        for (const auto path : every_path) {
          CAPTURE(static_cast<int>(path));
          REQUIRE(encoded(model, w.symbols, path) == expected);
        }
      }
    }
  }
}

TEST_CASE("bpe engine: the scan, rank-level and heap paths equal the slow reference") {
  // Random merge lists re-create tokens (merge results that already exist), which can make a model non-monotone;
  // trained models on runs exercise left == right levels (a a a ...). Both paths must agree with the reference.
  std::mt19937 rng(2468);
  int monotone = 0, not_monotone = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::int32_t alphabet = 1 + trial % 6;
    const auto merges = random_or_trained_merges(rng, alphabet, trial, 40);
    const bpe_model model(alphabet, merges);
    (model.rank_monotone() ? monotone : not_monotone) += 1;
    for (const auto& w : random_words(rng, alphabet)) {
      CAPTURE(trial);
      const auto expected = slow_encode(merges, w.symbols);
      for (const auto path : every_path) {
        CAPTURE(static_cast<int>(path));
        REQUIRE(encoded(model, w.symbols, path) == expected);
      }
    }
  }
  CHECK(monotone > 100);
  CHECK(not_monotone > 10);
  // A re-created token used by an earlier-ranked merge: (a b) c = a (b c) = abc, and (abc, d) ranks before (a, bc).
  const bpe_model recreated(4, {{0, 1, 4}, {4, 2, 5}, {5, 3, 6}, {1, 2, 7}, {0, 7, 5}});
  CHECK_FALSE(recreated.rank_monotone());
  std::vector<token_id> out;
  recreated.encode(std::vector<token_id>{1, 2, 0, 1, 2, 3}, out);  // b c a b c d: (a b) first, then (ab c), (abc d)
  CHECK(out == slow_encode(recreated.merges(), {1, 2, 0, 1, 2, 3}));
  CHECK(bpe_model(2, {{0, 1, 2}, {2, 2, 3}}).rank_monotone());
}

TEST_CASE("bpe engine: one thread's scratch serves models of different sizes in turn") {
  // The per-thread level bitmaps are shared by every model a thread uses; they must be clean between calls.
  std::mt19937 rng(1357);
  std::vector<bpe_model> models;
  std::vector<std::vector<bpe_merge>> lists;
  for (int k = 0; k < 6; ++k) {
    bpe_train_options o{3 + 20 * (k + 1)};
    o.min_frequency = 0;
    lists.push_back(acttok::detail::train_bpe(random_words(rng, 3), 3, o).merges());
    models.emplace_back(3, lists.back());
  }
  for (int round = 0; round < 50; ++round) {
    const auto k = static_cast<std::size_t>(rng() % models.size());
    for (const auto& w : random_words(rng, 3)) {
      std::vector<token_id> out;
      models[k].encode(w.symbols, out);
      REQUIRE(out == slow_encode(lists[k], w.symbols));
    }
  }
}

TEST_CASE("bpe engine: the threaded scan of long position lists gives the serial trainer's merges") {
  // 1.4M symbols over 3 values: the first merges' lists hold over 2^17 positions, the threshold of the threaded
  // scan, so threads = 2 and 3 take it while threads = 1 scans serially.
  std::mt19937 rng(31337);
  const auto words = walk_words(rng, 2000, 700, 1, 2);
  bpe_train_options o{3 + 60};
  o.min_frequency = 0;
  o.threads = 1;
  const auto serial = acttok::detail::train_bpe(words, 3, o);
  CHECK(serial.merges().size() == 60);
  for (unsigned t : {2U, 3U}) {
    o.threads = t;
    CHECK(acttok::detail::train_bpe(words, 3, o) == serial);
  }
}
