// SPDX-License-Identifier: Apache-2.0
// Reading and writing tokenizer.json / processor_config.json / tokenizer_config.json; format errors name the field.
#include "acttok/codec/hf/files.hpp"

#include "../support/data.hpp"
#include "../support/files.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <string>

using namespace acttok;

namespace {
json layout() {
  return json::parse(R"({"version":"1.0","truncation":null,"padding":null,"added_tokens":[],"normalizer":null,
    "pre_tokenizer":{"type":"ByteLevel","add_prefix_space":false,"trim_offsets":true,"use_regex":true},
    "post_processor":{"type":"ByteLevel","add_prefix_space":true,"trim_offsets":false,"use_regex":true},
    "decoder":{"type":"ByteLevel","add_prefix_space":true,"trim_offsets":true,"use_regex":true},
    "model":{"type":"BPE","dropout":null,"unk_token":null,"continuing_subword_prefix":null,"end_of_word_suffix":null,
      "fuse_unk":false,"byte_fallback":false,"ignore_merges":false,
      "vocab":{"a":0,"b":1,"c":2,"ab":3,"abc":4},"merges":[["a","b"],["ab","c"]]}})");
}
hf_bpe parse(const json& j) { return hf::parse_tokenizer_json(j.dump()); }
}  // namespace

TEST_CASE("files: tokenizer.json with merges as pairs or as \"a b\" strings, written back losslessly") {
  const auto c = parse(layout());
  CHECK(c.encode(std::vector<symbol>{'a', 'b', 'c'}) == std::vector<token_id>{4});
  json legacy = layout();
  legacy["model"]["merges"] = json::array({"a b", "ab c"});
  CHECK(hf::tokenizer_json_text(parse(legacy)) == hf::tokenizer_json_text(c));
  const auto text = hf::tokenizer_json_text(c);
  CHECK(json::parse(text) == layout());  // exactly the layout tokenizers saves
  CHECK(hf::tokenizer_json_text(hf::parse_tokenizer_json(text)) == text);
}

TEST_CASE("files: unsupported or malformed tokenizer.json fields are format_errors naming the field") {
  const auto fails = [](const char* pointer, const json& value, const char* expected) {
    json j = layout();
    j[json::json_pointer(pointer)] = value;
    CHECK_THROWS_WITH_AS((void)parse(j), doctest::Contains(expected), format_error);
  };
  fails("/normalizer", json{{"type", "NFC"}}, "tokenizer.json.normalizer is");
  fails("/model/dropout", 0.1, "model.dropout is 0.1");
  fails("/model/byte_fallback", true, "model.byte_fallback is true");
  fails("/model/unk_token", "<unk>", "model.unk_token is \"<unk>\"");
  fails("/model/type", "WordPiece", "model.type is \"WordPiece\"");
  fails("/pre_tokenizer", json{{"type", "Whitespace"}}, "pre_tokenizer.type is \"Whitespace\"");
  fails("/pre_tokenizer/add_prefix_space", true, "pre_tokenizer.add_prefix_space is true");
  fails("/decoder", nullptr, "decoder is null");
  fails("/added_tokens", json::array({json{{"id", 5}}}), "added_tokens has 1 entries");
  fails("/model/merges/1", json::array({"ab", "d"}), "model.merges[1]: right token 'd' is not in the vocab");
  fails("/model/merges/0", "a  b", "model.merges[0] is \"a  b\"");
  fails("/model/vocab/a", -3, "model.vocab['a'] is -3");
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_json("{"), doctest::Contains("not valid JSON"), format_error);
  CHECK_THROWS_WITH_AS((void)hf::read_tokenizer_json("/nonexistent/tokenizer.json"),
                       doctest::Contains("cannot open"), format_error);
}

TEST_CASE("files: processor_config.json round-trips (scale bit-exactly) and checks its fields") {
  hf_fast_config c{0.1 + 0.2, 2048, -354, std::nullopt, acttok::index{7}};
  const auto back = hf::parse_processor_config(hf::processor_config_text(c));
  CHECK(back == c);
  CHECK(back.scale == 0.1 + 0.2);
  const auto fplus = hf::parse_processor_config(
      R"({"action_dim": null, "time_horizon": 0, "min_token": -354, "scale": 10, "vocab_size": 2048,
          "processor_class": "UniversalActionProcessor", "auto_map": {}})");
  CHECK(fplus == hf_fast_config{10.0, 2048, -354, std::nullopt, std::nullopt});  // 0 counts as unset, like `or`
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(R"({"scale": 10, "vocab_size": 8})"),
                       doctest::Contains("field 'min_token' is missing"), format_error);
  CHECK_THROWS_WITH_AS((void)hf::parse_processor_config(R"({"scale": -1, "vocab_size": 8, "min_token": 0})"),
                       doctest::Contains("field 'scale' is -1"), format_error);
  CHECK_THROWS_WITH_AS(
      (void)hf::parse_processor_config(R"({"scale": 1, "vocab_size": 8, "min_token": 0, "action_dim": "x"})"),
      doctest::Contains("field 'action_dim'"), format_error);
  CHECK(hf::parse_tokenizer_config(hf::tokenizer_config_text()) == false);
  CHECK(hf::parse_tokenizer_config(R"({"clean_up_tokenization_spaces": true})"));
  CHECK_THROWS_WITH_AS((void)hf::parse_tokenizer_config(R"({"clean_up_tokenization_spaces": 1})"),
                       doctest::Contains("clean_up_tokenization_spaces"), format_error);
}

TEST_CASE("files: a directory with the three files is a tokenizer") {
  const acttok::test::scratch_dir scratch("hf_files_test");
  const auto dir = scratch / "hf";
  auto codec = parse(layout());
  codec.set_min_token(-5);
  const hf_fast_config config{10.0, 1024, -5, acttok::index{10}, acttok::index{7}};
  hf::write_directory(dir, codec, config);
  for (const auto& entry : std::filesystem::directory_iterator(dir))  // written atomically: no temporaries left
    CHECK(entry.path().extension() != ".partial");
  const auto loaded = hf::read_directory(dir);
  CHECK(loaded.config == config);
  CHECK(loaded.codec.min_token() == -5);
  CHECK(hf::tokenizer_json_text(loaded.codec) == hf::tokenizer_json_text(codec));
  CHECK_THROWS_WITH_AS(hf::write_directory(dir, codec, hf_fast_config{10.0, 1024, 0, {}, {}}),
                       doctest::Contains("config.min_token is 0"), invalid_input);
}
