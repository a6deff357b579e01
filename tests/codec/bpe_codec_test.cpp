// SPDX-License-Identifier: Apache-2.0
// acttok: the native bpe codec: round trips (random and real data), errors, determinism, save/load.
#include "acttok/codec/bpe.hpp"

#include "../support/data.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace {

using acttok::bpe;
using acttok::codec_fit_context;
using acttok::symbol;
using acttok::symbol_range;
using acttok::token_id;

using chunks = std::vector<std::vector<symbol>>;

// Random-walk chunks over [lo, hi]: smooth like quantized actions, so pairs repeat and BPE compresses.
chunks random_walks(std::mt19937& rng, std::size_t n, std::size_t length, symbol lo, symbol hi) {
  std::uniform_int_distribution<int> step(-1, 1);
  chunks out(n);
  for (auto& c : out) {
    symbol x = (lo + hi) / 2;
    for (std::size_t i = 0; i < length; ++i) c.push_back(x = std::clamp(x + step(rng), lo, hi));
  }
  return out;
}

codec_fit_context context(symbol lo, symbol hi, unsigned threads = 0) {
  codec_fit_context ctx;
  ctx.dims = 1;
  ctx.alphabet = symbol_range{lo, hi};
  ctx.threads = threads;
  return ctx;
}

std::size_t total_length(const chunks& c) {
  std::size_t n = 0;
  for (const auto& s : c) n += s.size();
  return n;
}

// The shared CSV (header episode,t,a0..a{D-1}) as chunks of up to 10 rows per episode, round(10·x) row-major.
chunks csv_chunks(const std::filesystem::path& file, symbol& lo, symbol& hi) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::map<long, std::vector<std::vector<double>>> episodes;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');
    const long episode = std::stol(cell);
    std::getline(row, cell, ',');  // t
    std::vector<double> values;
    while (std::getline(row, cell, ',')) values.push_back(std::stod(cell));
    episodes[episode].push_back(values);
  }
  chunks out;
  lo = std::numeric_limits<symbol>::max(), hi = std::numeric_limits<symbol>::min();
  for (const auto& [id, rows] : episodes) {
    for (std::size_t r0 = 0; r0 < rows.size(); r0 += 10) {
      std::vector<symbol> c;
      for (std::size_t r = r0; r < std::min(rows.size(), r0 + 10); ++r)
        for (double v : rows[r]) {
          const auto s = static_cast<symbol>(std::nearbyint(10.0 * v));  // ties to even, like np.around
          lo = std::min(lo, s), hi = std::max(hi, s);
          c.push_back(s);
        }
      out.push_back(std::move(c));
    }
  }
  return out;
}

}  // namespace

TEST_CASE("bpe codec: fit, encode and decode round-trip random walks") {
  std::mt19937 rng(5);
  const auto train = random_walks(rng, 400, 70, -12, 12);
  bpe codec(bpe::options{300, 2});
  codec.fit(train, context(-12, 12));
  CHECK(codec.vocab_size() == 300);
  CHECK(codec.alphabet() == symbol_range{-12, 12});
  std::size_t tokens = 0;
  for (const auto& chunk : random_walks(rng, 100, 70, -12, 12)) {
    const auto code = codec.encode(chunk);
    tokens += code.size();
    for (token_id t : code) CHECK((t >= 0 && t < codec.vocab_size()));
    const auto back = codec.try_decode(code);
    REQUIRE(back.has_value());
    CHECK(back.value() == chunk);
  }
  CHECK(tokens * 2 < 100 * 70);  // at least 2x fewer tokens than symbols on this smooth data
  // symbols never seen in training but inside [lo, hi] are still in the alphabet
  const std::vector<symbol> edge{-12, 12, -12, 12};
  CHECK(codec.try_decode(codec.encode(edge)).value() == edge);
  CHECK(codec.try_decode(std::vector<token_id>{}).value().empty());
  CHECK(codec.encode(std::vector<symbol>{}).empty());
}

TEST_CASE("bpe codec: round trips on every shared dataset (round(10x), chunks of 10 rows)" *
          acttok::test::needs_shared_data) {
  for (const std::string name : acttok::test::shared_dataset_names) {
    CAPTURE(name);
    const auto file = acttok::test::shared_dataset(name);
    if (!file) {
      acttok::test::skip_missing_dataset(name);
      continue;
    }
    symbol lo = 0, hi = 0;
    const auto data = csv_chunks(*file, lo, hi);
    const std::int64_t alphabet = std::int64_t{hi} - lo + 1;
    bpe codec(bpe::options{alphabet + 512, 2});
    codec.fit(data, context(lo, hi));
    std::size_t tokens = 0;
    bool all_equal = true;
    for (const auto& chunk : data) {
      const auto code = codec.encode(chunk);
      tokens += code.size();
      all_equal = all_equal && codec.try_decode(code).value() == chunk;
    }
    CHECK(all_equal);
    CHECK(tokens <= total_length(data));
    MESSAGE(name, ": ", data.size(), " chunks, alphabet ", alphabet, ", vocab ", codec.vocab_size(), ", ",
            total_length(data), " symbols -> ", tokens, " tokens");
  }
}

TEST_CASE("bpe codec: the same data gives byte-identical JSON, for any order, duplication and thread count") {
  std::mt19937 rng(11);
  auto train = random_walks(rng, 300, 40, -6, 6);
  bpe a(bpe::options{120, 2});
  a.fit(train, context(-6, 6, 1));
  // reversed order: same words; every chunk twice: same counts doubled
  auto reversed = train;
  std::reverse(reversed.begin(), reversed.end());
  bpe b(bpe::options{120, 2});
  b.fit(reversed, context(-6, 6, 2));
  CHECK(a.to_json().dump() == b.to_json().dump());
  bpe c(bpe::options{120, 2});
  c.fit(train, context(-6, 6, 1));
  CHECK(a.to_json().dump() == c.to_json().dump());
  // duplicates are counted: doubling the data doubles counts, so min_frequency 4 on doubled data = 2 on the original
  auto doubled = train;
  doubled.insert(doubled.end(), train.begin(), train.end());
  bpe d(bpe::options{120, 4});
  d.fit(doubled, context(-6, 6));
  CHECK(d.model().merges() == a.model().merges());
}

TEST_CASE("bpe codec: save and load keep every encoding") {
  std::mt19937 rng(3);
  const auto train = random_walks(rng, 200, 50, 0, 20);
  bpe codec(bpe::options{150, 2});
  codec.fit(train, context(-3, 25));
  const std::string text = codec.to_json().dump();
  const bpe loaded = bpe::from_json(nlohmann::json::parse(text));
  CHECK(loaded == codec);
  CHECK(loaded.to_json().dump() == text);
  CHECK(loaded.alphabet() == symbol_range{-3, 25});
  for (const auto& chunk : random_walks(rng, 50, 50, -3, 25)) CHECK(loaded.encode(chunk) == codec.encode(chunk));
  // an unfitted codec saves and loads too
  const bpe empty = bpe::from_json(bpe(bpe::options{64, 1}).to_json());
  CHECK(empty.vocab_size() == 0);
  CHECK(empty.settings().vocab_size == 64);
}

TEST_CASE("bpe codec: errors name the function, the value, where, and the range") {
  using acttok::format_error;
  using acttok::invalid_input;
  std::mt19937 rng(8);
  const auto train = random_walks(rng, 50, 30, 0, 9);
  bpe unfitted;
  CHECK_THROWS_WITH_AS((void)unfitted.encode(std::vector<symbol>{1}), "bpe::encode: the codec is not fitted; call fit or from_json first",
                       invalid_input);
  CHECK(unfitted.try_decode(std::vector<token_id>{0}).reason() == "bpe::decode: the codec is not fitted; call fit or from_json first");
  CHECK_THROWS_WITH_AS(bpe(bpe::options{0, 2}), "bpe::bpe: options.vocab_size is 0; expected [1, 2147483647]", invalid_input);

  bpe codec(bpe::options{40, 2});
  CHECK_THROWS_WITH_AS(codec.fit(train, codec_fit_context{}),
                       "bpe::fit: ctx.alphabet is missing; the codec needs the quantizer's fitted symbol range [lo, hi]",
                       invalid_input);
  CHECK_THROWS_WITH_AS(codec.fit(train, context(3, 2)), doctest::Contains("ctx.alphabet is empty"), invalid_input);
  CHECK_THROWS_WITH_AS(codec.fit(train, context(0, 40)),
                       "bpe::fit: the alphabet [0, 40] has 41 symbols, more than vocab_size 40; raise vocab_size or "
                       "narrow the quantizer's range",
                       invalid_input);
  CHECK_THROWS_WITH_AS(codec.fit({}, context(0, 9)), "bpe::fit: no training sequences; expected at least one",
                       invalid_input);
  CHECK_THROWS_WITH_AS(codec.fit({{1, 2}, {3, 10}}, context(0, 9)),
                       "bpe::fit: symbol 10 at position 1 of sequence 1 is outside the alphabet [0, 9]", invalid_input);

  codec.fit(train, context(0, 9));
  CHECK_THROWS_WITH_AS((void)codec.encode(std::vector<symbol>{0, 4, -1}),
                       "bpe::encode: symbol -1 at position 2 is outside the alphabet [0, 9] the codec was fitted on",
                       invalid_input);
  const auto bad = codec.try_decode(std::vector<token_id>{1, 2, 40});
  CHECK(!bad.has_value());
  CHECK(bad.reason() == "bpe::decode: token 40 at position 2 is outside the vocabulary [0, 40)");
  CHECK(codec.try_decode(std::vector<token_id>{-1}).reason() ==
        "bpe::decode: token -1 at position 0 is outside the vocabulary [0, 40)");
  CHECK_THROWS_WITH_AS((void)codec.try_decode(std::vector<token_id>{7, -3}).value(),
                       doctest::Contains("token -3 at position 1 is outside the vocabulary"), acttok::decode_error);

  // damaged files
  auto j = codec.to_json();
  auto k = j;
  k["kind"] = "direct";
  CHECK_THROWS_WITH_AS(bpe::from_json(k), "bpe::from_json: kind is 'direct', expected 'bpe'", format_error);
  k = j;
  k.erase("merges");
  CHECK_THROWS_WITH_AS(bpe::from_json(k), doctest::Contains("field 'merges' is missing"), format_error);
  k = j;
  k["merges"][3] = {1, 2};
  CHECK_THROWS_WITH_AS(bpe::from_json(k), doctest::Contains("merges[3] is [1,2]; expected [left, right, result] ids"),
                       format_error);
  k = j;
  k["merges"][5][0] = 99;
  CHECK_THROWS_WITH_AS(bpe::from_json(k), doctest::Contains("merge 5 has left id 99; expected an id in [0, 15)"),
                       format_error);
  k = j;
  k["options"]["vocab_size"] = 20;
  CHECK_THROWS_WITH_AS(bpe::from_json(k), "bpe::from_json: the merges make 40 tokens, more than options.vocab_size 20",
                       format_error);
  k = j;
  k["alphabet"]["hi"] = -5;
  CHECK_THROWS_WITH_AS(bpe::from_json(k), doctest::Contains("alphabet [0, -5] has 0 symbols"), format_error);
}
