// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE engine's training reproduces the Hugging Face BpeTrainer merge for merge (fixtures from the PyPI tokenizers engine).
#include "acttok/codec/detail/bpe_engine.hpp"

#include "../support/data.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

using acttok::token_id;
using acttok::detail::bpe_merge;
using acttok::detail::bpe_train_options;
using acttok::detail::bpe_word;

struct hf_case {
  std::int32_t alphabet = 0;
  std::vector<bpe_word> words;       // distinct words with counts, as HF's word-count map
  std::vector<bpe_word> lines;       // every line as its own word with count 1
  std::vector<bpe_merge> merges;     // HF's merges as ids
  std::size_t vocab_size = 0;
};

hf_case load(const std::string& name) {
  std::ifstream in(acttok::test::fixture("bpe_training_" + name + ".json"));
  REQUIRE(in.good());
  const auto j = nlohmann::json::parse(in);
  hf_case c;
  const auto vocab = j.at("vocab").get<std::map<std::string, token_id>>();
  c.vocab_size = vocab.size();
  // HF's alphabet: the characters of the data sorted by code point get ids 0..A-1 (the letters here are ASCII)
  std::set<char> letters;
  for (const auto& w : j.at("words")) for (char ch : w.get<std::string>()) letters.insert(ch);
  std::map<char, token_id> base;
  for (char ch : letters) {
    const auto id = static_cast<token_id>(base.size());
    base[ch] = id;
    CHECK(vocab.at(std::string(1, ch)) == id);
  }
  c.alphabet = static_cast<std::int32_t>(base.size());
  std::map<std::vector<token_id>, std::uint64_t> counts;
  for (const auto& w : j.at("words")) {
    std::vector<token_id> ids;
    for (char ch : w.get<std::string>()) ids.push_back(base.at(ch));
    ++counts[ids];
    c.lines.push_back({ids, 1});
  }
  for (const auto& [ids, n] : counts) c.words.push_back({ids, n});
  for (const auto& m : j.at("merges")) {
    std::string l, r;
    if (m.is_array()) {
      l = m.at(0).get<std::string>(), r = m.at(1).get<std::string>();
    } else {  // the older "left right" form
      const auto s = m.get<std::string>();
      l = s.substr(0, s.find(' ')), r = s.substr(s.find(' ') + 1);
    }
    c.merges.push_back({vocab.at(l), vocab.at(r), vocab.at(l + r)});
  }
  return c;
}

// HF saves its merges from a HashMap keyed by pair, so a pair merged twice keeps only its last rank.
std::vector<bpe_merge> as_saved_by_hf(const std::vector<bpe_merge>& merges) {
  std::vector<bpe_merge> out;
  std::set<std::pair<token_id, token_id>> later;
  for (auto it = merges.rbegin(); it != merges.rend(); ++it)
    if (later.insert({it->left, it->right}).second) out.insert(out.begin(), *it);
  return out;
}

}  // namespace

TEST_CASE("bpe training: merge sequence and ids equal the Hugging Face engine's") {
  for (const char* name : {"ties2", "runs3", "walk6", "wide16", "repeats"}) {
    CAPTURE(name);
    const hf_case c = load(name);
    REQUIRE(!c.merges.empty());
    // the engine's default BpeTrainer (what the fixture script trains with) has vocab_size 30000 and min_frequency 0
    bpe_train_options o{30000};
    o.min_frequency = 0;
    const auto model = acttok::detail::train_bpe(c.words, c.alphabet, o);
    CHECK(as_saved_by_hf(model.merges()) == c.merges);
    CHECK(static_cast<std::size_t>(model.vocab_size()) == c.vocab_size);
    // HF's word-count map sums duplicate lines; separate words with count 1 must train identically
    o.threads = 2;
    CHECK(acttok::detail::train_bpe(c.lines, c.alphabet, o).merges() == model.merges());
    // a smaller vocab_size stops the same loop earlier, so its merges are a prefix of HF's
    for (const std::int64_t extra : {std::int64_t{1}, std::int64_t{7}, static_cast<std::int64_t>(c.merges.size() / 2),
                                     static_cast<std::int64_t>(c.merges.size()) - 1}) {
      bpe_train_options small{c.alphabet + extra};
      small.min_frequency = 0;
      const auto cut = acttok::detail::train_bpe(c.words, c.alphabet, small).merges();
      CHECK(cut == std::vector<bpe_merge>(c.merges.begin(), c.merges.begin() + extra));
    }
  }
}
