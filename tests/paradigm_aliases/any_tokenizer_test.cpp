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

TEST_CASE("a Hugging Face directory loads as fast-hf") {
  const auto tok = acttok::any_tokenizer::load(std::filesystem::path(ACTTOK_FIXTURE_DIR) / "hf_acttok_small");
  CHECK(tok.name() == "fast-hf");
  CHECK(tok.is_discrete());
  CHECK(tok.vocab_size() > 0);
}

TEST_CASE("any_tokenizer errors") {
  CHECK_THROWS_WITH_AS((void)acttok::any_tokenizer::make("fats"),
                       "any_tokenizer::make: unknown paradigm 'fats', expected one of fast, stable-fast, vq, binning, "
                       "fourier-flow, bspline (or fast-hf, the Hugging Face compatible FAST)",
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

TEST_CASE("try_decode never throws on bad code: wrong-length continuous codes and out-of-alphabet symbols") {
  acttok::synthetic_options so;
  so.episodes = 3;
  const auto data = acttok::generate_synthetic(so).episodes;
  auto fourier = acttok::make_fourier_flow({.horizon = 10, .keep = 5});
  fourier.fit(data);
  const std::vector<double> nine(9, 0.1);  // not a multiple of D = 7
  CHECK_FALSE(fourier.try_decode(nine).has_value());
  const std::vector<double> three_rows(21, 0.1);  // 3 coefficient rows, but K = 5 are kept
  const auto r = fourier.try_decode(three_rows);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason() == "tokenizer::decode: the code decodes to 3 coefficient rows (21 symbols), expected 5 for horizon 10");
  auto bins = acttok::make_binning({.horizon = 2});
  bins.fit(data);
  // relaxed mode pads with symbol 0, which OpenVLA's bins (1..256) do not have: a failure, not an exception.
  const std::vector<acttok::token_id> one(3, 5);
  const auto padded = bins.try_decode(one, {.mode = acttok::decode_mode::relaxed});
  CHECK_FALSE(padded.has_value());
  CHECK(padded.reason().find("uniform_bins") != std::string::npos);
}
