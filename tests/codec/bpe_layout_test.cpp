// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE trainer's storage choices (narrow/wide nodes, handed-over words, compact lists) keep HF's merges.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "acttok/codec/bpe.hpp"
#include "acttok/codec/detail/bpe_engine.hpp"

namespace {

using acttok::token_id;
using acttok::detail::bpe_merge;
using acttok::detail::bpe_train_options;
using acttok::detail::bpe_word;

std::vector<bpe_word> walk_words(std::size_t count, std::size_t length, token_id values, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<token_id> step(-1, 1);
  std::uniform_int_distribution<std::uint64_t> repeat(1, 3);
  std::vector<bpe_word> words(count);
  for (auto& w : words) {
    token_id x = values / 2;
    for (std::size_t i = 0; i < length; ++i)
      w.symbols.push_back(x = std::clamp<token_id>(x + step(rng), 0, values - 1));
    w.count = repeat(rng);
  }
  return words;
}

template <class Nodes>
std::vector<bpe_merge> train_with(const std::vector<bpe_word>& words, std::int32_t alphabet,
                                  const bpe_train_options& o) {
  acttok::detail::bpe_trainer<Nodes> trainer(words, nullptr, alphabet, o);
  return trainer.run();
}

}  // namespace

TEST_CASE("bpe trainer: 4-byte and 8-byte node layouts give the same merges") {
  for (const unsigned seed : {1U, 2U, 3U}) {
    CAPTURE(seed);
    const auto words = walk_words(400, 90, 12, seed);
    bpe_train_options o{5000};
    o.min_frequency = seed == 3 ? 0 : 2;  // min_frequency 0 runs until the queue is empty
    o.max_token_length = seed == 2 ? 6 : 0;
    o.threads = seed;
    const auto narrow = train_with<acttok::detail::bpe_narrow_nodes>(words, 12, o);
    const auto wide = train_with<acttok::detail::bpe_wide_nodes>(words, 12, o);
    CHECK(narrow.size() > 500);  // long enough for tokens spanning many positions (back links, long distances)
    CHECK(narrow == wide);
  }
}

TEST_CASE("bpe trainer: ids or words too large for 4-byte nodes fall back to 8-byte nodes") {
  // a vocab_size beyond 65535 selects wide nodes; with min_frequency stopping first the merges are unchanged
  const auto words = walk_words(60, 40, 10, 9);
  bpe_train_options o{3000};
  o.min_frequency = 3;
  const auto small = acttok::detail::train_bpe(words, 10, o).merges();
  o.vocab_size = 70000;
  const auto big = acttok::detail::train_bpe(words, 10, o).merges();
  REQUIRE(small.size() > 100);
  REQUIRE(small.size() < 3000 - 10);  // min_frequency stopped it, not vocab_size
  CHECK(big == small);
  // a word of 70,000 symbols (node links are distances within a word) trains like the same data split wide
  std::vector<bpe_word> one{{{}, 1}};
  for (const auto& w : walk_words(1, 70000, 4, 5)) one[0].symbols = w.symbols;
  bpe_train_options t{40};
  const auto via_api = acttok::detail::train_bpe(one, 4, t).merges();
  CHECK(via_api == train_with<acttok::detail::bpe_wide_nodes>(one, 4, t));
  CHECK(via_api.size() == 36);
}

TEST_CASE("bpe trainer: the merges do not depend on the order of the words") {
  // hf_bpe::fit hands the trainer its words in hash-map order, as the HF engine does: only counts and sets decide
  for (const unsigned seed : {5U, 6U}) {
    CAPTURE(seed);
    auto words = walk_words(300, 60, 10, seed);
    bpe_train_options o{800};
    o.threads = seed - 4;
    const auto in_order = acttok::detail::train_bpe(std::span<const bpe_word>(words), 10, o).merges();
    REQUIRE(in_order.size() > 300);
    std::reverse(words.begin(), words.end());
    CHECK(acttok::detail::train_bpe(std::span<const bpe_word>(words), 10, o).merges() == in_order);
    std::shuffle(words.begin(), words.end(), std::mt19937(seed));
    CHECK(acttok::detail::train_bpe(std::span<const bpe_word>(words), 10, o).merges() == in_order);
  }
}

TEST_CASE("bpe trainer: handing the words over frees them and trains identically") {
  auto words = walk_words(200, 50, 8, 4);
  const bpe_train_options o{300};
  const auto kept = acttok::detail::train_bpe(std::span<const bpe_word>(words), 8, o);
  const auto counts = [&] {
    std::vector<std::uint64_t> c;
    for (const auto& w : words) c.push_back(w.count);
    return c;
  }();
  const auto moved = acttok::detail::train_bpe(std::move(words), 8, o);
  CHECK(moved == kept);
  for (std::size_t i = 0; i < words.size(); ++i) {  // NOLINT(bugprone-use-after-move): documented to keep counts
    CHECK(words[i].symbols.empty());
    CHECK(words[i].count == counts[i]);
  }
}

TEST_CASE("bpe position lists: inline up to two, heap beyond, back inline on truncation") {
  acttok::detail::bpe_pos_list list;
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < 100; ++i) {
    list.push_back(i * 3);
    expected.push_back(i * 3);
    REQUIRE(std::vector<std::uint32_t>(list.view().begin(), list.view().end()) == expected);
  }
  list.truncate(40);
  expected.resize(40);
  CHECK(std::vector<std::uint32_t>(list.view().begin(), list.view().end()) == expected);
  list.truncate(2);
  list.push_back(7);
  CHECK(std::vector<std::uint32_t>(list.view().begin(), list.view().end()) == std::vector<std::uint32_t>{0, 3, 7});
  list.truncate(0);
  CHECK(list.size() == 0);
}

TEST_CASE("bpe word sets: single words inline, stored sets survive compaction") {
  acttok::detail::bpe_word_sets sets;
  const auto collect = [&](std::uint32_t h) {
    std::vector<std::uint32_t> out;
    sets.for_each(h, [&](std::uint32_t w) { out.push_back(w); });
    return out;
  };
  CHECK(collect(acttok::detail::bpe_word_sets::single | 12345U) == std::vector<std::uint32_t>{12345});
  // many sets released out of order force compactions; the survivors must still decode
  std::vector<std::uint32_t> handles;
  std::vector<std::vector<std::uint32_t>> contents;
  for (std::uint32_t s = 0; s < 3000; ++s) {
    std::vector<std::uint8_t> bytes;
    std::vector<std::uint32_t> ws;
    std::uint32_t last = acttok::detail::bpe_word_sets::none;
    for (std::uint32_t k = 0; k < 2 + s % 700; ++k) {
      const std::uint32_t w = s + k * (1 + s % 300);
      acttok::detail::bpe_word_sets::append(bytes, last, w);
      ws.push_back(last = w);
    }
    handles.push_back(sets.add(bytes));
    contents.push_back(ws);
    if (s % 3 != 0) sets.release(handles[s - s % 3]), handles[s - s % 3] = acttok::detail::bpe_word_sets::none;
  }
  for (std::size_t s = 0; s < handles.size(); ++s)
    if (handles[s] != acttok::detail::bpe_word_sets::none) REQUIRE(collect(handles[s]) == contents[s]);
}
