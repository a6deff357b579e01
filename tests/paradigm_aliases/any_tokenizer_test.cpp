// SPDX-License-Identifier: Apache-2.0
// Every paradigm through the one interface: fit, encode, decode, save, load — by name at run time.
#include <doctest/doctest.h>

#include "acttok/any_tokenizer.hpp"
#include "acttok/data/synthetic.hpp"

#include <filesystem>

TEST_CASE("every paradigm fits, encodes, decodes, saves and loads through any_tokenizer") {
  acttok::synthetic_options so;
  so.episodes = 8;
  const auto demos = acttok::generate_synthetic(so);
  const auto dir = std::filesystem::temp_directory_path() / "acttok_any_tokenizer_test";
  std::filesystem::create_directories(dir);
  for (const auto name : acttok::any_tokenizer::paradigm_names) {
    CAPTURE(name);
    acttok::any_tokenizer tok = acttok::any_tokenizer::make(name, {.horizon = 10, .vocab_size = 512});
    tok.fit(demos.episodes);
    REQUIRE(tok.fitted());
    CHECK(tok.name() == name);
    const auto chunks = tok.chunk(demos.episodes[0]);
    REQUIRE_FALSE(chunks.empty());
    const auto code = tok.encode(chunks[3]);
    CHECK(acttok::any_tokenizer::size(code) > 0);
    const acttok::matrix_d back = tok.decode(code);
    REQUIRE(back.rows() == chunks[3].rows());
    // Reconstruction in the normalized space is close for every paradigm (they are all lossy, boundedly).
    const double err = (tok.normalize(back) - tok.normalize(chunks[3])).cwiseAbs().mean();
    CHECK(err < 0.25);
    const auto path = dir / (std::string(name) + ".json");
    tok.save(path);
    const auto loaded = acttok::any_tokenizer::load(path);
    CHECK(loaded.name() == name);
    CHECK(loaded.encode(chunks[3]) == code);
    CHECK(loaded.to_json().dump() == tok.to_json().dump());
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("any_tokenizer errors") {
  CHECK_THROWS_WITH_AS((void)acttok::any_tokenizer::make("fats"),
                       "any_tokenizer::make: unknown paradigm 'fats', expected one of fast, vq, binning, "
                       "fourier-flow, bspline",
                       acttok::invalid_input);
  acttok::synthetic_options so;
  so.episodes = 3;
  auto tok = acttok::any_tokenizer::make("fast", {.vocab_size = 400});
  tok.fit(acttok::generate_synthetic(so).episodes);
  const acttok::any_code reals = std::vector<double>{0.5, 0.25};
  CHECK_THROWS_WITH_AS((void)tok.decode(reals),
                       "any_tokenizer::decode: a continuous code was given to the fast tokenizer, which expects token ids",
                       acttok::decode_error);
}
