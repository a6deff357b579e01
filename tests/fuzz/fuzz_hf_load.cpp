// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: reading Hugging Face FAST files (tokenizer.json, processor_config.json,
// tokenizer_config.json, and a whole directory of them), then using the codec that loaded.
// Input: one mode byte, 4 bytes of min_token (mode 0), then the text. Mode 3 splits the text at the first two
// "\n---\n" separators into tokenizer.json, processor_config.json and tokenizer_config.json (absent when empty).
// The text is first expanded by expand_nesting (0x01/0x02 + count: deep nesting from a few bytes).
// Reading may fail only with format_error. A codec that loads must survive: the acttok JSON round trip and the
// tokenizer.json round trip give the same codec; decoding any id, all ids, and encoding small symbols keep the
// decode contract (try_decode and decode_reference never throw; encode takes any scalar-value offsets).
#include "acttok/codec/hf/files.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace acttok;
using namespace acttok::fuzz;

void use(const hf_bpe& c) {
  const std::string mine = c.to_json().dump();
  require(hf_bpe::from_json(json::parse(mine)).to_json().dump() == mine, "hf_bpe", "to_json round trip differs");
  const hf_bpe reread =
      hf::parse_tokenizer_json(hf::tokenizer_json_text(c), c.min_token(), c.flags().clean_up_tokenization_spaces);
  require(reread.to_json().dump() == mine, "hf_bpe", "tokenizer.json round trip differs");

  // Every id alone (up to 256 of them), then all of them in one code.
  std::vector<token_id> all;
  const auto n = static_cast<token_id>(std::min<std::int64_t>(c.vocab_size(), 256));
  for (token_id id = -1; id <= n; ++id) {
    const token_id one[] = {id};
    (void)c.try_decode(one);
    (void)c.decode_reference(one);
    if (id >= 0) all.push_back(id);
  }
  (void)c.try_decode(all);
  (void)c.decode_reference(all);

  // Small offsets from min_token are scalar values: encode must take them (it may skip characters the vocabulary
  // cannot spell, like the engine, so what it emits need not decode strictly), and decoding that must not throw.
  if (c.min_token() > std::numeric_limits<symbol>::max() - 40) return;
  std::vector<symbol> symbols;
  for (int k = 0; k < 24; ++k) symbols.push_back(c.min_token() + (k * 7) % 40);
  const auto ids = c.encode(symbols);
  (void)c.try_decode(ids);
  (void)c.decode_reference(ids);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  byte_reader in(data, size);
  const unsigned mode = in.u8() % 4;
  const auto min_token = static_cast<symbol>(mode == 0 ? in.u32() : 0);
  const std::string expanded = expand_nesting(in.rest());
  byte_reader text_in(reinterpret_cast<const std::uint8_t*>(expanded.data()), expanded.size());
  try {
    if (mode == 0) {
      const bool clean = (min_token & 1) != 0;
      use(hf::parse_tokenizer_json(text_in.rest(), min_token, clean));
    } else if (mode == 1) {
      (void)hf::parse_processor_config(text_in.rest());
    } else if (mode == 2) {
      (void)hf::parse_tokenizer_config(text_in.rest());
    } else {
      const std::string_view text = text_in.rest();
      constexpr std::string_view sep = "\n---\n";
      const std::size_t a = std::min(text.find(sep), text.size());
      const std::string_view rest = text.substr(std::min(a + sep.size(), text.size()));
      const std::size_t b = std::min(rest.find(sep), rest.size());
      const std::filesystem::path dir = scratch_file("hf");
      std::filesystem::create_directories(dir);
      write_bytes(dir / "tokenizer.json", text.substr(0, a));
      write_bytes(dir / "processor_config.json", rest.substr(0, b));
      const std::string_view config = rest.substr(std::min(b + sep.size(), rest.size()));
      if (config.empty()) {
        std::filesystem::remove(dir / "tokenizer_config.json");
      } else {
        write_bytes(dir / "tokenizer_config.json", config);
      }
      const hf::fast_directory d = hf::read_directory(dir);
      require(d.codec.min_token() == d.config.min_token, "read_directory", "min_token not taken from the config");
      use(d.codec);
    }
  } catch (const format_error&) {
    // the documented refusal
  }
  return 0;
}
