// SPDX-License-Identifier: Apache-2.0
// hf_bpe against the Hugging Face tokenizers engine: encode ids, decoded symbols and training, on the chunks of
// tests/fixtures/generate_hf_fixtures.py, for tokenizers trained by the engine and for tokenizers trained by acttok.
#include "acttok/codec/hf/files.hpp"
#include "acttok/codec/hf_bpe.hpp"

#include "hf_fixture_support.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace {

using namespace acttok;
using acttok::test::hf::fixtures;
using acttok::test::hf::generate;
using acttok::test::hf::hash;

std::vector<std::int64_t> pool() { return fixtures().at("pool").get<std::vector<std::int64_t>>(); }

// Whether every byte-level char of every symbol's code point is in the vocab (then nothing is skipped).
bool all_in_vocab(const hf_bpe& codec, const std::vector<symbol>& symbols) {
  for (const symbol s : symbols) {
    const auto cp = char32_t(std::max<std::int64_t>(std::int64_t{s} - codec.min_token(), 0));
    std::uint8_t bytes[4];
    const int n = acttok::hf::utf8_bytes(cp, bytes);
    for (int b = 0; b < n; ++b) {
      std::string c;
      acttok::hf::append_utf8(acttok::hf::byte_to_char(bytes[b]), c);
      if (!codec.id_of(c)) return false;
    }
  }
  return true;
}

struct tally {
  std::size_t chunks = 0, full = 0, roundtrips = 0, lossy = 0;
};

// Encode and decode every chunk of the tokenizer's encode sets; compare with the engine.
void check_encode_sets(const hf_bpe& codec, const json& entry, tally& t) {
  const auto p = pool();
  for (const auto& set : entry.at("encode")) {
    const auto& results = set.at("results");
    const auto& full = set.at("full");
    const auto count = set.at("count").get<std::uint32_t>();
    for (std::uint32_t i = 0; i < count; ++i) {
      const auto c = generate(set.at("gen"), i, p);
      const auto ids = codec.encode(c.symbols);
      ++t.chunks;
      const auto& r = results[i];
      if (ids.size() != r[0].get<std::size_t>() || hash(ids) != r[1].get<std::string>()) {
        FAIL_CHECK("encode differs from the engine: ", entry.at("source").get<std::string>(), "/",
                   entry.at("name").get<std::string>(), " set seed ", set.at("gen").at("seed").get<int>(), " chunk ", i,
                   " (", c.horizon, "x", c.dims, "): ", ids.size(), " ids vs ", r[0].get<std::size_t>());
        continue;
      }
      if (const auto it = full.find(std::to_string(i)); it != full.end()) {
        CHECK(ids == it->get<std::vector<token_id>>());
        ++t.full;
      }
      // Decode: the engine's decode of its ids, as code points.
      const auto reference = codec.decode_reference(ids);
      REQUIRE(reference.has_value());
      std::vector<std::int64_t> cps;
      for (const symbol s : reference.value()) cps.push_back(std::int64_t{s} - codec.min_token());
      CHECK_MESSAGE(hash(cps) == r[2].get<std::string>(), "decode differs from the engine, chunk ", i);
      const auto strict = codec.try_decode(ids);
      if (strict) {
        CHECK(strict.value() == reference.value());
      } else {
        // Valid ids can still give invalid UTF-8 when skipped chars cut a multi-byte code point.
        CHECK(strict.reason().find("not valid UTF-8") != std::string::npos);
        ++t.lossy;
      }
      if (all_in_vocab(codec, c.symbols)) {
        std::vector<symbol> clamped = c.symbols;
        for (auto& s : clamped) s = std::max(s, codec.min_token());  // the reference's clamp below min_token
        CHECK(reference.value() == clamped);
        ++t.roundtrips;
      }
    }
  }
  // Random id sequences: unknown ids and invalid UTF-8, decoded as the engine does.
  for (const auto& d : entry.at("decode")) {
    const auto ids = d.at("ids").get<std::vector<token_id>>();
    const auto text = d.at("text").get<std::vector<std::int64_t>>();
    const auto reference = codec.decode_reference(ids);
    REQUIRE(reference.has_value());
    std::vector<std::int64_t> cps;
    for (const symbol s : reference.value()) cps.push_back(std::int64_t{s} - codec.min_token());
    CHECK(cps == text);
    const auto strict = codec.try_decode(ids);
    if (strict) CHECK(strict.value() == reference.value());
  }
}

std::vector<std::vector<symbol>> training_chunks(const json& entry, bool fix) {
  const auto p = pool();
  std::vector<std::vector<symbol>> out;
  const auto count = entry.at("count").get<std::uint32_t>();
  for (std::uint32_t i = 0; i < count; ++i) {
    auto s = generate(entry.at("train"), i, p).symbols;
    if (fix) s = acttok::test::hf::fix_for_lines(std::move(s), entry.at("min_token").get<symbol>());
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> merge_strings(const hf_bpe& c) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [l, r] : c.merges()) out.emplace_back(c.token(l), c.token(r));
  return out;
}

// Single-char tokens: the trainer's alphabet (ids 0..A-1).
token_id alphabet_size(const hf_bpe& c) {
  token_id n = 0;
  for (token_id id = 0; id < c.vocab_size(); ++id) {
    std::vector<char32_t> cps;
    (void)acttok::hf::decode_utf8(c.token(id), cps);
    n += cps.size() == 1 ? 1 : 0;
  }
  return n;
}

}  // namespace

TEST_CASE("engine parity: engine-trained tokenizers encode and decode identically, and acttok trains the same") {
  if (fixtures().is_null()) {
    MESSAGE("skipped: tests/fixtures/hf_fixtures.json is missing (run generate_hf_fixtures.py)");
    return;
  }
  tally t;
  std::size_t tokenizers = 0;
  for (const auto& entry : fixtures().at("tokenizers")) {
    if (entry.at("source") != "engine") continue;
    const auto name = entry.at("name").get<std::string>();
    CAPTURE(name);
    const auto min_token = entry.at("min_token").get<symbol>();
    const hf_bpe engine = hf::read_tokenizer_json(test::fixture(entry.at("file").get<std::string>()), min_token);
    ++tokenizers;
    check_encode_sets(engine, entry, t);

    // Training with the engine's own (default BpeTrainer) settings reproduces its vocab and merges exactly; the
    // chunk "\n" stands for the newline every training line carries.
    auto chunks = training_chunks(entry, true);
    symbol hi = min_token;
    for (const auto& s : chunks) hi = std::max(hi, *std::max_element(s.begin(), s.end()));
    chunks.push_back({symbol(min_token + 10)});
    codec_fit_context ctx;
    ctx.alphabet = symbol_range{min_token, hi};
    hf_bpe same(hf_bpe_options{entry.at("vocab").get<std::int64_t>(), 0, 0, false});
    same.fit(chunks, ctx);
    REQUIRE(same.vocab_size() == engine.vocab_size());
    std::size_t differ = 0;
    for (token_id id = 0; id < engine.vocab_size(); ++id) differ += same.token(id) != engine.token(id) ? 1U : 0U;
    CHECK(differ == 0);
    CHECK(same.merges() == engine.merges());

    // FAST's fit() settings (initial alphabet chr(0..max-min), min_frequency 2): the merge sequence, as strings, is
    // a prefix of the engine's, and merged tokens' ids are the engine's shifted by the alphabet difference.
    chunks.pop_back();
    if (std::int64_t{hi} - min_token >= 0xD800) {
      MESSAGE(name, ": range too wide for fit()'s initial alphabet (the reference fails there too)");
      continue;
    }
    hf_bpe fitted(hf_bpe_options{std::int64_t{hi} - min_token + 1 + engine.vocab_size(), 2, 10000, true});
    fitted.fit(chunks, ctx);
    const auto mine = merge_strings(fitted), theirs = merge_strings(engine);
    REQUIRE(!mine.empty());
    const std::size_t common = std::min(mine.size(), theirs.size());
    CHECK(std::equal(mine.begin(), mine.begin() + std::ptrdiff_t(common), theirs.begin()));
    std::size_t id_mismatch = 0;
    for (std::size_t k = 0; k < common; ++k) {
      const auto tok = mine[k].first + mine[k].second;
      const auto a = fitted.id_of(tok), b = engine.id_of(tok);
      REQUIRE(a);
      REQUIRE(b);
      id_mismatch += (*a - alphabet_size(fitted)) != (*b - alphabet_size(engine)) ? 1U : 0U;
    }
    CHECK(id_mismatch == 0);
    MESSAGE(name, ": engine ", theirs.size(), " merges, fit() ", mine.size(), " (min_frequency 2)");
  }
  CHECK(tokenizers == 4);
  MESSAGE("engine-trained: ", t.chunks, " chunks (", t.full, " compared id by id, ", t.roundtrips,
          " exact round trips, ", t.lossy, " with invalid UTF-8 after skipped chars)");
}

TEST_CASE("engine parity: acttok-trained tokenizers written as Hugging Face files encode identically in the engine") {
  if (fixtures().is_null()) {
    MESSAGE("skipped: tests/fixtures/hf_fixtures.json is missing (run generate_hf_fixtures.py)");
    return;
  }
  const bool write = std::getenv("ACTTOK_HF_WRITE_FIXTURES") != nullptr;
  tally t;
  std::size_t compared = 0;
  for (const auto& entry : fixtures().at("tokenizers")) {
    if (entry.at("source") != "acttok") continue;
    const auto name = entry.at("name").get<std::string>();
    CAPTURE(name);
    // FAST's fit(): the alphabet is the data's own [min, max] (no context), min_frequency 2, full initial alphabet.
    hf_bpe fitted(hf_bpe_options{entry.at("vocab_size").get<std::int64_t>(), 2, 10000, true});
    fitted.fit(training_chunks(entry, false), codec_fit_context{});
    const auto dir = test::fixture(entry.at("dir").get<std::string>());
    hf_fast_config config;
    config.vocab_size = entry.at("vocab_size").get<std::int64_t>();
    config.min_token = fitted.min_token();
    if (write) {
      hf::write_directory(dir, fitted, config);
      MESSAGE("wrote ", dir.string(), " (now rerun generate_hf_fixtures.py)");
      continue;
    }
    if (!std::filesystem::exists(dir / "tokenizer.json")) {
      MESSAGE("skipped ", name, ": ", dir.string(), " not written (ACTTOK_HF_WRITE_FIXTURES=1, see the script header)");
      continue;
    }
    const auto loaded = hf::read_directory(dir);
    // The committed files are exactly what acttok's fit makes today (deterministic training, lossless files).
    CHECK(hf::tokenizer_json_text(loaded.codec) == hf::tokenizer_json_text(fitted));
    CHECK(loaded.config == config);
    CHECK(loaded.codec.min_token() == fitted.min_token());
    if (!entry.contains("encode")) {
      MESSAGE("skipped ", name, ": the engine has not encoded with it yet (rerun generate_hf_fixtures.py)");
      continue;
    }
    CHECK(entry.at("engine_vocab_size").get<std::int64_t>() == fitted.vocab_size());
    check_encode_sets(fitted, entry, t);
    ++compared;
  }
  if (!write) {
    CHECK(compared == 3);
    MESSAGE("acttok-trained: ", t.chunks, " chunks (", t.full, " compared id by id, ", t.roundtrips,
            " exact round trips, ", t.lossy, " with invalid UTF-8 after skipped chars)");
  }
}
