// SPDX-License-Identifier: Apache-2.0
// Bad-input table, Hugging Face files: malformed or unsupported fields of tokenizer.json, processor_config.json and
// tokenizer_config.json get format_error naming the file and the field.
#include <doctest/doctest.h>

#include "acttok/codec/hf/files.hpp"
#include "badinput_support.hpp"

using namespace acttok;

namespace {

const hf_bpe& codec() { return test::fitted_fast_hf().codec(); }

json good_tokenizer_json() { return json::parse(hf::tokenizer_json_text(codec())); }

/// parse_tokenizer_json of `j` throws format_error containing `text`.
void check_tokenizer_json(const json& j, const std::string& text) {
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json(j.dump(), codec().min_token()), doctest::Contains(text.c_str()),
                       format_error);
}

/// A token whose string is printable (messages quote token strings).
std::string first_token() {
  for (token_id id = 0; id < codec().vocab_size(); ++id) {
    if (!codec().has_token(id)) continue;
    const std::string& t = codec().token(id);
    bool printable = true;
    for (const char ch : t) printable = printable && static_cast<unsigned char>(ch) > 0x20 && ch != '\'' && ch != '\\';
    if (printable) return t;
  }
  FAIL("no printable token");
  return {};
}

}  // namespace

TEST_CASE("bad input: tokenizer.json that is not JSON or not an object") {
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json("{\"model\": "),
                       doctest::Contains("tokenizer.json: not valid JSON: "), format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json("[1, 2]"), "tokenizer.json: expected a JSON object, found array",
                       format_error);
}

TEST_CASE("bad input: malformed tokenizer.json model fields (HF)") {
  auto j = good_tokenizer_json();
  j["model"]["type"] = "WordPiece";
  check_tokenizer_json(j, "tokenizer.json.model.type is \"WordPiece\", expected \"BPE\"");

  j = good_tokenizer_json();
  j["model"].erase("vocab");
  check_tokenizer_json(j, "tokenizer.json.model.vocab is missing or not an object of token → id");

  j = good_tokenizer_json();
  j["model"]["vocab"][first_token()] = -4;
  check_tokenizer_json(j, "is -4, expected an id in [0, 2147483647]");

  j = good_tokenizer_json();
  j["model"]["vocab"][first_token()] = "zero";
  check_tokenizer_json(j, "is \"zero\", expected an id in [0, 2147483647]");

  j = good_tokenizer_json();
  j["model"]["vocab"]["ZZZ-extra"] = 0;  // a second token with id 0
  check_tokenizer_json(j, "is also the id of");

  j = good_tokenizer_json();
  j["model"]["merges"] = "a b";
  check_tokenizer_json(j, "tokenizer.json.model.merges is not an array");

  j = good_tokenizer_json();
  REQUIRE(j["model"]["merges"].size() > 3);
  j["model"]["merges"][3] = "a b c";
  check_tokenizer_json(j,
                       "tokenizer.json.model.merges[3] is \"a b c\", expected \"left right\" with exactly one space");

  j = good_tokenizer_json();
  j["model"]["merges"][2] = json::array({1, 2});
  check_tokenizer_json(j, "tokenizer.json.model.merges[2] is [1,2], expected \"left right\" or [\"left\", \"right\"]");

  j = good_tokenizer_json();
  j["model"]["merges"][1] = json::array({"\xE2\x82\xAC\xE2\x82\xAC", first_token()});
  check_tokenizer_json(j, "tokenizer.json.model.merges[1]: left token");

  j = good_tokenizer_json();
  j["model"]["dropout"] = 0.1;
  check_tokenizer_json(j, "tokenizer.json.model.dropout is 0.1, but only null is supported");

  j = good_tokenizer_json();
  j["model"]["unk_token"] = "<unk>";
  check_tokenizer_json(j, "tokenizer.json.model.unk_token is \"<unk>\", but only null is supported");

  j = good_tokenizer_json();
  j["model"]["byte_fallback"] = true;
  check_tokenizer_json(j, "tokenizer.json.model.byte_fallback is true, but only false (or null) is supported");
}

TEST_CASE("bad input: unsupported tokenizer.json pipeline fields (HF)") {
  auto j = good_tokenizer_json();
  j["pre_tokenizer"]["type"] = "Whitespace";
  check_tokenizer_json(j, "tokenizer.json.pre_tokenizer.type is \"Whitespace\", expected \"ByteLevel\"");

  j = good_tokenizer_json();
  j["pre_tokenizer"]["add_prefix_space"] = true;
  check_tokenizer_json(j,
                       "tokenizer.json.pre_tokenizer.add_prefix_space is true, but only false (or null) is supported");

  j = good_tokenizer_json();
  j["decoder"] = nullptr;
  check_tokenizer_json(j, "tokenizer.json.decoder is null, expected a ByteLevel decoder");

  j = good_tokenizer_json();
  j["normalizer"] = {{"type", "NFC"}};
  check_tokenizer_json(j, "tokenizer.json.normalizer is {\"type\":\"NFC\"}, but only null is supported");

  j = good_tokenizer_json();
  j["added_tokens"] = json::array({{{"id", 0}, {"content", "<s>"}}});
  check_tokenizer_json(j, "tokenizer.json.added_tokens has 1 entries, but only [] is supported");

  j = good_tokenizer_json();
  j["truncation"] = {{"max_length", 8}};
  check_tokenizer_json(j, "tokenizer.json.truncation is");
}

TEST_CASE("bad input: malformed processor_config.json (HF)") {
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(R"({"scale": 0, "vocab_size": 1024, "min_token": -5})"),
                       "processor_config.json: field 'scale' is 0, expected a finite number > 0", format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(R"({"scale": 10, "vocab_size": 0, "min_token": -5})"),
                       "processor_config.json: field 'vocab_size' is 0, expected an integer >= 1", format_error);
  CHECK_THROWS_WITH_AS(
      (void)hf::parse_processor_config(R"({"scale": 10, "vocab_size": 1024, "min_token": 3000000000})"),
      "processor_config.json: field 'min_token' is 3000000000, expected an integer in the int32 range", format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(R"({"scale": 10, "vocab_size": 1024})"),
                       doctest::Contains("field 'min_token' is missing"), format_error);
  CHECK_THROWS_WITH_AS(
      (void)hf::parse_processor_config(R"({"scale": 10, "vocab_size": 1024, "min_token": 0, "action_dim": -2})"),
      "processor_config.json: field 'action_dim' is -2, expected null or a non-negative integer", format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(
                           R"({"scale": 10, "vocab_size": 1024, "min_token": 0, "processor_class": "Other"})"),
                       doctest::Contains("field 'processor_class' is \"Other\""), format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_config(R"({"clean_up_tokenization_spaces": "yes"})"),
                       "tokenizer_config.json: field 'clean_up_tokenization_spaces' is \"yes\", expected a bool",
                       format_error);
}

TEST_CASE("bad input: missing or incomplete Hugging Face directory") {
  const test::scratch_dir dir("hfdir");
  CHECK_THROWS_WITH_AS((void)hf::read_directory(dir.path), doctest::Contains("cannot open"), format_error);
  hf_fast_config config;
  config.min_token = codec().min_token();
  hf::write_directory(dir.path, codec(), config);
  CHECK(hf::tokenizer_json_text(hf::read_directory(dir.path).codec) == hf::tokenizer_json_text(codec()));
  std::filesystem::remove(dir / "tokenizer.json");
  CHECK_THROWS_WITH_AS((void)hf::read_directory(dir.path), doctest::Contains("read_tokenizer_json: cannot open"),
                       format_error);
}
