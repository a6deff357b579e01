// SPDX-License-Identifier: Apache-2.0
// Bad-input table, hostile sizes: JSON nested 100,000 deep, files of gigabytes or without end, codes and options
// that would make decode or encode allocate by a number written in them. Each is refused before the allocation with
// a typed error naming the value and the limit (acttok::limits), and each limit can be raised.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <vector>

#include "acttok/codec/hf/files.hpp"
#include "acttok/io/reader.hpp"
#include "badinput_support.hpp"

using namespace acttok;
using acttok::test::scratch_dir;
using acttok::test::slurp;
using acttok::test::spit;

namespace {

/// `[[[...]]]` nested `depth` deep inside an object field.
std::string deep_object(std::size_t depth) {
  return "{\"a\":" + std::string(depth - 1, '[') + std::string(depth - 1, ']') + "}";
}

/// A tokenizer file's JSON with its checksum recomputed after an edit (what an attacker can do).
json resigned(json j) {
  j["checksum"] = detail::checksum_text(j["tokenizer"].dump());
  return j;
}

/// A regular file of `bytes` bytes that occupies no disk space (a sparse file).
void sparse_file(const std::filesystem::path& file, off_t bytes) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(::ftruncate(fd, bytes) == 0);
  ::close(fd);
}

}  // namespace

TEST_CASE("bad input: JSON nested deeper than the limit") {
  CHECK(detail::json_nesting_depth("1") == 0);
  CHECK(detail::json_nesting_depth("[[1], {\"a\": [2]}]") == 3);
  CHECK(detail::json_nesting_depth(R"(["[[[\"[[", {"k]": "}"}])") == 2);  // brackets in strings do not count

  // The scan refuses 100,000 levels before nlohmann builds (and recursively destroys) anything.
  const std::string deep = deep_object(100'000);
  CHECK_THROWS_WITH_AS((void)detail::parse_json(deep, "x"),
                       "x: JSON nesting depth 100000 is more than the limit of 256 (acttok::limits::json_depth)",
                       format_error);
  CHECK_THROWS_WITH_AS((void)detail::parse_json<decode_error>(deep, "x"), doctest::Contains("depth 100000"),
                       decode_error);
  // 256 levels parse; the caller can raise the limit.
  CHECK(detail::parse_json(deep_object(256), "x").is_object());
  CHECK_THROWS_WITH_AS((void)detail::parse_json(deep_object(257), "x"), doctest::Contains("depth 257 is more"),
                       format_error);
  CHECK(detail::parse_json(deep_object(1000), "x", 1000).is_object());

  const scratch_dir dir("limits_depth");
  spit(dir / "deep.json", deep);
  const std::string file = (dir / "deep.json").string();
  CHECK_THROWS_WITH_AS((void)fast::load(file),
                       ("tokenizer::load: '" + file +
                        "': JSON nesting depth 100000 is more than the limit of 256 (acttok::limits::json_depth)")
                           .c_str(),
                       format_error);
  CHECK_THROWS_WITH_AS((void)any_tokenizer::load(file),
                       ("any_tokenizer::load: '" + file + "': JSON nesting depth 100000 is more than the limit of 256 "
                                                          "(acttok::limits::json_depth)")
                           .c_str(),
                       format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json(deep),
                       "tokenizer.json: JSON nesting depth 100000 is more than the limit of 256 "
                       "(acttok::limits::json_depth)",
                       format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(deep), doctest::Contains("processor_config.json: JSON nesting"),
                       format_error);
}

TEST_CASE("bad input: files larger than the limit or without an end") {
  const scratch_dir dir("limits_size");
  test::fitted_fast().save(dir / "fast.json");
  const std::string file = (dir / "fast.json").string();
  const auto bytes = std::filesystem::file_size(file);
  CHECK_THROWS_WITH_AS((void)fast::load(file, {.json_bytes = 100}),
                       ("tokenizer::load: '" + file + "' has " + std::to_string(bytes) +
                        " bytes, more than the limit of 100 (acttok::limits::json_bytes)")
                           .c_str(),
                       format_error);
  CHECK(fast::load(file, {.json_bytes = bytes}).dims() == 3);  // exactly at the limit is fine

  // A 2 GiB sparse file is refused by its size before a byte is read.
  sparse_file(dir / "huge.json", off_t{2} << 30);
  sparse_file(dir / "huge.csv", off_t{2} << 30);
  const std::string huge_json = (dir / "huge.json").string(), huge_csv = (dir / "huge.csv").string();
  CHECK_THROWS_WITH_AS((void)fast::load(huge_json),
                       ("tokenizer::load: '" + huge_json +
                        "' has 2147483648 bytes, more than the limit of 67108864 (acttok::limits::json_bytes)")
                           .c_str(),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_dataset(huge_csv),
                       ("acttok::read_dataset: " + huge_csv +
                        ": has 2147483648 bytes, more than the limit of 1073741824 (acttok::limits::file_bytes)")
                           .c_str(),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_csv(huge_csv), doctest::Contains(": has 2147483648 bytes, more than the limit"),
                       format_error);

  // /dev/zero reports no size and never ends: the read stops at the limit, a CSV line at the line limit.
  CHECK_THROWS_WITH_AS((void)fast::load("/dev/zero"),
                       "tokenizer::load: '/dev/zero' holds more than the limit of 67108864 bytes "
                       "(acttok::limits::json_bytes)",
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_csv("/dev/zero"),
                       "acttok::read_csv: /dev/zero:1: the line is longer than the limit of 16777216 bytes "
                       "(acttok::limits::line_bytes)",
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_csv("/dev/zero", {.line_bytes = 4096}),
                       doctest::Contains("/dev/zero:1: the line is longer than the limit of 4096 bytes"),
                       format_error);
}

TEST_CASE("bad input: decode options beyond the limits") {
  const fast& tok = test::fitted_fast();  // H = 8, D = 3
  const auto code = tok.encode(test::first_chunk(tok));
  for (const decode_mode mode : {decode_mode::strict, decode_mode::reference, decode_mode::relaxed}) {
    CAPTURE(static_cast<int>(mode));
    CHECK_THROWS_WITH_AS((void)tok.try_decode(code, {.horizon = -3, .mode = mode}),
                         "tokenizer::decode: horizon is -3, expected in [1, 4096] (acttok::limits::chunk_length)",
                         invalid_input);
    CHECK_THROWS_WITH_AS((void)tok.try_decode(code, {.horizon = 0, .mode = mode}),
                         "tokenizer::decode: horizon is 0, expected in [1, 4096] (acttok::limits::chunk_length)",
                         invalid_input);
    CHECK_THROWS_WITH_AS((void)tok.try_decode(code, {.horizon = 20'000, .mode = mode}),
                         "tokenizer::decode: horizon is 20000, expected in [1, 4096] (acttok::limits::chunk_length)",
                         invalid_input);
    CHECK_THROWS_WITH_AS((void)tok.try_decode(code, {.dims = 1'000'000'000, .mode = mode}),
                         "tokenizer::decode: dims is 1000000000, more than the limit of 1024 (acttok::limits::dims)",
                         invalid_input);
    CHECK_THROWS_WITH_AS(
        (void)tok.try_decode(code, {.render_length = 1'000'000'000, .mode = mode}),
        "tokenizer::decode: render_length is 1000000000, more than the limit of 65536 (acttok::limits::render_length)",
        invalid_input);
  }
  // Raised limits let the same options through (the reference mode renders its zeros at that length).
  decode_options raised{.horizon = 5000, .mode = decode_mode::reference};
  raised.limits.chunk_length = 5000;
  const auto long_zero = tok.try_decode(code, raised);
  REQUIRE(long_zero.has_value());
  CHECK(long_zero.value().rows() == 5000);
}

TEST_CASE("bad input: codes longer than the limits") {
  const fast& tok = test::fitted_fast();  // D = 3: at most 4096 × 3 values
  const std::vector<token_id> long_code(100'000, 0);
  const auto r = tok.try_decode(long_code);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.reason() == "tokenizer::decode: the code has 100000 values, more than the limit of 12288 "
                      "(acttok::limits::chunk_length 4096 rows × D = 3)");
  decode_options relaxed{.mode = decode_mode::relaxed};
  CHECK(tok.try_decode(long_code, relaxed).reason() == r.reason());  // every mode: limits come before leniency

  // A code within 12288 values whose tokens expand to more than 4096 rows fails before rendering.
  token_id longest = 0;
  for (token_id id = 0; id < tok.vocab_size(); ++id)
    if (tok.codec().model().expansion(id).size() > tok.codec().model().expansion(longest).size()) longest = id;
  const std::size_t per_token = tok.codec().model().expansion(longest).size();
  REQUIRE(per_token >= 2);
  const std::vector<token_id> expanding(12'288, longest);
  CHECK(tok.try_decode(expanding).reason() ==
        "tokenizer::decode: the code decodes to " + std::to_string(4096 * per_token) + " coefficient rows (" +
            std::to_string(12'288 * per_token) + " symbols), more than the limit of 4096 (acttok::limits::chunk_length)");

  // Continuous codes likewise.
  const std::vector<double> reals(200'000, 0.0);
  CHECK(test::fitted_fourier_flow().try_decode(reals).reason() ==
        "tokenizer::decode: the code has 200000 values, more than the limit of 12288 "
        "(acttok::limits::chunk_length 4096 rows × D = 3)");
}

TEST_CASE("bad input: a chunk longer than the limit given to encode") {
  const matrix_d huge = matrix_d::Zero(1'000'000, 3);
  CHECK_THROWS_WITH_AS((void)test::fitted_fast().encode(huge),
                       "tokenizer::encode: the chunk's row count is 1000000, more than the limit of 4096 "
                       "(acttok::limits::chunk_length)",
                       invalid_input);
  CHECK_THROWS_WITH_AS((void)test::fitted_fourier_flow().encode(huge), doctest::Contains("row count is 1000000"),
                       invalid_input);
  const matrix_d wide = matrix_d::Zero(8, 2000);
  CHECK_THROWS_WITH_AS((void)test::fitted_fast().encode(wide),
                       "tokenizer::encode: the chunk's dimension count is 2000, more than the limit of 1024 "
                       "(acttok::limits::dims)",
                       invalid_input);
  const matrix_d longer = matrix_d::Zero(5000, 3);  // a raised limit lets it through
  CHECK(!test::fitted_fourier_flow().encode(longer, {.chunk_length = 5000}).empty());
}

TEST_CASE("bad input: tokenizer files whose sizes are inconsistent or beyond the limits (checksum valid)") {
  const json good = test::fitted_fast().to_json();
  json dims = good;
  dims["tokenizer"]["dims"] = 1'000'000'000;
  CHECK_THROWS_WITH_AS((void)fast::from_json(resigned(dims)),
                       "tokenizer::load: field 'dims' is 1000000000, more than the limit of 1024 (acttok::limits::dims)",
                       format_error);
  json horizon = good;
  horizon["tokenizer"]["chunker"]["horizon"] = 1'000'000'000;
  CHECK_THROWS_WITH_AS((void)fast::from_json(resigned(horizon)),
                       "tokenizer::load: the chunker's longest chunk is 1000000000, more than the limit of 4096 "
                       "(acttok::limits::chunk_length)",
                       format_error);
  CHECK(fast::from_json(resigned(horizon), {.chunk_length = 1'000'000'000}).chunker().max_length() == 1'000'000'000);

  json vocab = test::fitted_fast_hf().to_json();
  vocab["tokenizer"]["codec"]["options"]["vocab_size"] = -5;
  CHECK_THROWS_WITH_AS((void)fast_hf::from_json(resigned(vocab)),
                       "hf_bpe::from_json: options: field 'vocab_size' is -5, expected >= 1", format_error);

  json alphabet = good;
  alphabet["tokenizer"]["codec"]["options"]["vocab_size"] = 2147483647;
  alphabet["tokenizer"]["codec"]["alphabet"] = {{"lo", -1000000000}, {"hi", 1000000000}};
  CHECK_THROWS_WITH_AS((void)fast::from_json(resigned(alphabet)),
                       "bpe::from_json: the alphabet's size is 2000000001, more than the limit of 1048576 "
                       "(acttok::limits::vocab_size)",
                       format_error);
}

TEST_CASE("bad input: Hugging Face files with ids or sizes beyond the limits") {
  json j = json::parse(hf::tokenizer_json_text(test::fitted_fast_hf().codec()));
  auto& vocab = j["model"]["vocab"];
  std::string token;  // a printable one (messages escape the others, e.g. FAST's chr(0))
  for (const auto& [key, id] : vocab.items())
    if (token.empty() && key.find_first_of("'\\") == std::string::npos &&
        std::all_of(key.begin(), key.end(), [](char c) { return static_cast<unsigned char>(c) > 0x20; }))
      token = key;
  REQUIRE_FALSE(token.empty());
  for (const std::int64_t id : {std::int64_t{2147483647}, std::int64_t{50'000'000}}) {
    vocab[token] = id;
    CAPTURE(id);
    CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json(j.dump()),
                         ("tokenizer.json.model.vocab['" + token + "'] is " + std::to_string(id) +
                          ", more than the largest id 1048575 allowed (acttok::limits::vocab_size)")
                             .c_str(),
                         format_error);
  }

  const scratch_dir dir("limits_hf");
  export_hf(test::fitted_fast_hf(), dir.path);
  json config = json::parse(slurp(dir / "processor_config.json"));
  config["time_horizon"] = 1'000'000'000;
  spit(dir / "processor_config.json", config.dump());
  CHECK_THROWS_WITH_AS((void)import_hf(dir.path),
                       ("import_hf: " + (dir / "processor_config.json").string() +
                        ": field 'time_horizon' is 1000000000, more than the limit of 4096 (acttok::limits::chunk_length)")
                           .c_str(),
                       format_error);
  config["time_horizon"] = 8;
  config["action_dim"] = 1'000'000'000;
  spit(dir / "processor_config.json", config.dump());
  CHECK_THROWS_WITH_AS((void)import_hf(dir.path), doctest::Contains("field 'action_dim' is 1000000000, more than the "
                                                                    "limit of 1024 (acttok::limits::dims)"),
                       format_error);
}
