// SPDX-License-Identifier: Apache-2.0
// acttok: read and write the Hugging Face FAST files (tokenizer.json, processor_config.json, tokenizer_config.json).
#pragma once

#include "acttok/codec/hf_bpe.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/file.hpp"
#include "acttok/core/limits.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok {

/// The FAST processor's settings, as in `processor_config.json` (the UniversalActionProcessor constructor).
struct hf_fast_config {
  double scale = 10.0;                 ///< γ: coefficients are np.around(γ·DCT)
  std::int64_t vocab_size = 1024;      ///< the fit() target (not necessarily the vocab's actual size)
  symbol min_token = 0;                ///< the symbol of chr(0)
  std::optional<index> time_horizon;   ///< T; null (or 0: the reference's `or` treats it as unset) = unknown
  std::optional<index> action_dim;     ///< D; likewise
  friend bool operator==(const hf_fast_config&, const hf_fast_config&) = default;
};

namespace hf {

namespace detail {

using ordered_json = nlohmann::ordered_json;

template <class Tag = void>
[[nodiscard]] inline lazy_t<Tag, json> parse(std::string_view text, std::string_view where, const limits& lim) {
  try {
    return acttok::detail::parse_json(text, where, lim.json_depth);
  } catch (const json::exception& e) {
    acttok::detail::raise<format_error>(where, ": not valid JSON: ", e.what());
  }
}

// A token for a message: as is when printable, else JSON-escaped without its quotes (FAST's alphabet starts at
// chr(0), and a NUL would end the message's C string).
[[nodiscard]] inline std::string quotable(const std::string& token) {
  for (const char c : token)
    if (static_cast<unsigned char>(c) < 0x20 || c == '\'' || c == '\\' || c == 0x7F) {
      const std::string escaped = json(token).dump();
      return escaped.substr(1, escaped.size() - 2);
    }
  return token;
}

// `object[field]` if present and not null.
template <class Tag = void>
[[nodiscard]] inline const lazy_t<Tag, json>* field(const lazy_t<Tag, json>& object, std::string_view name) {
  const auto it = object.find(name);
  return it == object.end() || it->is_null() ? nullptr : &*it;
}

// A field that must be absent, null, or equal to `expected` (a setting acttok does not emulate otherwise).
template <class Tag = void>
inline void require_value(const lazy_t<Tag, json>& object, std::string_view where, std::string_view name,
                          const lazy_t<Tag, json>& expected, std::string_view why) {
  const auto* f = field(object, name);
  if (f != nullptr && *f != expected)
    acttok::detail::raise<format_error>(where, ".", name, " is ", f->dump(), ", but only ", expected.dump(),
                                        " (or null) is supported: ", why);
}

template <class Tag = void>
inline void require_null(const lazy_t<Tag, json>& object, std::string_view where, std::string_view name,
                         std::string_view why) {
  const json* f = field(object, name);
  if (f != nullptr)
    acttok::detail::raise<format_error>(where, ".", name, " is ", f->dump(), ", but only null is supported: ", why);
}

// A ByteLevel component (pre_tokenizer, decoder, post_processor) with its type checked.
template <class Tag = void>
inline const lazy_t<Tag, json>& byte_level_section(const lazy_t<Tag, json>& root, std::string_view where,
                                                   std::string_view name) {
  const json* s = field(root, name);
  if (s == nullptr || !s->is_object())
    acttok::detail::raise<format_error>(where, ".", name, " is ", s == nullptr ? "null" : s->type_name(),
                                        ", expected a ByteLevel ", name);
  const json* type = field(*s, "type");
  if (type == nullptr || !type->is_string() || type->get<std::string>() != "ByteLevel")
    acttok::detail::raise<format_error>(where, ".", name, ".type is ", type == nullptr ? "null" : type->dump(),
                                        ", expected \"ByteLevel\" (only the byte-level BPE layout of FAST is supported)");
  return *s;
}

template <class Tag = void>
[[nodiscard]] inline std::optional<index> optional_dim(const lazy_t<Tag, json>& j, std::string_view where,
                                                       std::string_view name) {
  const json* f = field(j, name);
  if (f == nullptr) return std::nullopt;
  if (!f->is_number_integer() || f->get<std::int64_t>() < 0)
    acttok::detail::raise<format_error>(where, ": field '", name, "' is ", f->dump(),
                                        ", expected null or a non-negative integer");
  const auto v = f->get<std::int64_t>();
  if (v == 0) return std::nullopt;  // the reference's `x or fallback` treats 0 as unset
  return index(v);
}

}  // namespace detail

/// Parses a tokenizer.json text in the layout FAST's fit() saves (tokenizers 0.2x): model BPE (vocab + merges, as
/// "a b" strings or [a, b] pairs; no dropout, unk_token, byte_fallback, subword prefix/suffix), normalizer null,
/// pre_tokenizer ByteLevel with add_prefix_space false and use_regex true, decoder ByteLevel, post_processor null or
/// ByteLevel, added_tokens empty, truncation and padding null.
/// @param min_token  the processor's min_token (tokenizer.json does not hold it)
/// @param clean_up   transformers' clean_up_tokenization_spaces (from tokenizer_config.json)
/// @param lim        bounds the nesting (json_depth) and the largest id (vocab_size: the codec allocates by it)
/// @throws format_error naming the field for anything malformed or unsupported
template <class Tag = void>
[[nodiscard]] inline hf_bpe parse_tokenizer_json(std::string_view text, symbol min_token = 0, bool clean_up = false,
                                                 std::string_view where = "tokenizer.json", const limits& lim = {}) {
  const json root = detail::parse(text, where, lim);
  if (!root.is_object()) acttok::detail::raise<format_error>(where, ": expected a JSON object, found ", root.type_name());
  detail::require_null(root, where, "normalizer", "FAST tokenizers have no normalizer");
  detail::require_null(root, where, "truncation", "truncation would cut chunks");
  detail::require_null(root, where, "padding", "padding would add ids");
  if (const json* added = detail::field(root, "added_tokens"); added != nullptr && !(added->is_array() && added->empty()))
    acttok::detail::raise<format_error>(where, ".added_tokens has ", added->is_array() ? added->size() : 1,
                                        " entries, but only [] is supported (FAST's fit() adds no special tokens)");

  const json& pre = detail::byte_level_section(root, where, "pre_tokenizer");
  detail::require_value(pre, std::string(where) + ".pre_tokenizer", "add_prefix_space", false,
                        "fit() uses ByteLevel(add_prefix_space=False)");
  detail::require_value(pre, std::string(where) + ".pre_tokenizer", "use_regex", true,
                        "the GPT-2 split is part of the format");
  (void)detail::byte_level_section(root, where, "decoder");
  if (detail::field(root, "post_processor") != nullptr) (void)detail::byte_level_section(root, where, "post_processor");

  const json* model = detail::field(root, "model");
  if (model == nullptr || !model->is_object())
    acttok::detail::raise<format_error>(where, ".model is missing or not an object");
  const std::string mw = std::string(where) + ".model";
  if (const json* type = detail::field(*model, "type"); type != nullptr && *type != "BPE")
    acttok::detail::raise<format_error>(mw, ".type is ", type->dump(), ", expected \"BPE\"");
  if (const json* d = detail::field(*model, "dropout");
      d != nullptr && !(d->is_number() && d->get<double>() == 0.0))
    acttok::detail::raise<format_error>(mw, ".dropout is ", d->dump(),
                                        ", but only null is supported (dropout makes encoding random)");
  detail::require_null(*model, mw, "unk_token", "fit() trains without an unk token (unknown chars are skipped)");
  detail::require_null(*model, mw, "continuing_subword_prefix", "byte-level BPE uses none");
  detail::require_null(*model, mw, "end_of_word_suffix", "byte-level BPE uses none");
  detail::require_value(*model, mw, "byte_fallback", false, "fit() trains without byte fallback");
  hf_bpe_flags flags;
  flags.clean_up_tokenization_spaces = clean_up;
  if (const json* im = detail::field(*model, "ignore_merges"); im != nullptr) {
    if (!im->is_boolean()) acttok::detail::raise<format_error>(mw, ".ignore_merges is ", im->dump(), ", expected a bool");
    flags.ignore_merges = im->get<bool>();
  }

  const json* vocab_j = detail::field(*model, "vocab");
  if (vocab_j == nullptr || !vocab_j->is_object())
    acttok::detail::raise<format_error>(mw, ".vocab is missing or not an object of token → id");
  std::vector<std::pair<std::string, token_id>> vocab;
  vocab.reserve(vocab_j->size());
  for (const auto& [token, id] : vocab_j->items()) {
    if (!id.is_number_integer() || id.template get<std::int64_t>() < 0 ||
        id.template get<std::int64_t>() > std::numeric_limits<token_id>::max())
      acttok::detail::raise<format_error>(mw, ".vocab['", detail::quotable(token), "'] is ", id.dump(),
                                          ", expected an id in [0, 2147483647]");
    if (id.template get<std::int64_t>() >= lim.vocab_size)
      acttok::detail::raise<format_error>(mw, ".vocab['", detail::quotable(token), "'] is ", id.dump(),
                                          ", more than the largest id ", lim.vocab_size - 1,
                                          " allowed (acttok::limits::vocab_size)");
    vocab.emplace_back(token, token_id(id.template get<std::int64_t>()));
  }
  const json* merges_j = detail::field(*model, "merges");
  std::vector<std::pair<std::string, std::string>> merges;
  if (merges_j != nullptr) {
    if (!merges_j->is_array()) acttok::detail::raise<format_error>(mw, ".merges is not an array");
    merges.reserve(merges_j->size());
    for (std::size_t i = 0; i < merges_j->size(); ++i) {
      const json& m = (*merges_j)[i];
      if (m.is_string()) {
        // Legacy "a b": exactly one space (tokenizers serialization.rs splits on ' ' and wants two parts).
        const auto s = m.template get<std::string>();
        const auto sp = s.find(' ');
        if (sp == std::string::npos || s.find(' ', sp + 1) != std::string::npos)
          acttok::detail::raise<format_error>(mw, ".merges[", i, "] is ", m.dump(),
                                              ", expected \"left right\" with exactly one space");
        merges.emplace_back(s.substr(0, sp), s.substr(sp + 1));
      } else if (m.is_array() && m.size() == 2 && m[0].is_string() && m[1].is_string()) {
        merges.emplace_back(m[0].template get<std::string>(), m[1].template get<std::string>());
      } else {
        acttok::detail::raise<format_error>(mw, ".merges[", i, "] is ", m.dump(),
                                            ", expected \"left right\" or [\"left\", \"right\"]");
      }
    }
  }
  return hf_bpe(min_token, vocab, merges, flags, mw);
}

/// Reads tokenizer.json. @throws format_error (see parse_tokenizer_json) or if the file cannot be read
template <class = void>
[[nodiscard]] inline hf_bpe read_tokenizer_json(const std::filesystem::path& path, symbol min_token = 0,
                                                bool clean_up = false, const limits& lim = {}) {
  return parse_tokenizer_json(acttok::detail::read_file(path, "read_tokenizer_json", lim.json_bytes), min_token,
                              clean_up, path.filename().string(), lim);
}

/// tokenizer.json text as tokenizers 0.23 saves a ByteLevelBPETokenizer (fields in its order, merges as pairs,
/// vocab in id order, pretty-printed), loadable by the engine and by transformers' PreTrainedTokenizerFast.
template <class Tag = void>
[[nodiscard]] inline std::string tokenizer_json_text(const hf_bpe& codec) {
  using ordered_json = lazy_t<Tag, detail::ordered_json>;  // its class is compiled where this is used
  ordered_json vocab = ordered_json::object();
  for (token_id id = 0; id < codec.vocab_size(); ++id)
    if (codec.has_token(id)) vocab[codec.token(id)] = id;
  ordered_json merges = ordered_json::array();
  for (const auto& [l, r] : codec.merges()) merges.push_back(ordered_json::array({codec.token(l), codec.token(r)}));
  const auto byte_level = [](bool add_prefix_space, bool trim_offsets) {
    return ordered_json{{"type", "ByteLevel"},
                        {"add_prefix_space", add_prefix_space},
                        {"trim_offsets", trim_offsets},
                        {"use_regex", true}};
  };
  ordered_json root;
  root["version"] = "1.0";
  root["truncation"] = nullptr;
  root["padding"] = nullptr;
  root["added_tokens"] = ordered_json::array();
  root["normalizer"] = nullptr;
  root["pre_tokenizer"] = byte_level(false, true);   // ByteLevel(add_prefix_space=False)
  root["post_processor"] = byte_level(true, false);  // processors.ByteLevel(trim_offsets=False)
  root["decoder"] = byte_level(true, true);          // decoders.ByteLevel()
  root["model"] = ordered_json{{"type", "BPE"},
                               {"dropout", nullptr},
                               {"unk_token", nullptr},
                               {"continuing_subword_prefix", nullptr},
                               {"end_of_word_suffix", nullptr},
                               {"fuse_unk", false},
                               {"byte_fallback", false},
                               {"ignore_merges", codec.flags().ignore_merges},
                               {"vocab", std::move(vocab)},
                               {"merges", std::move(merges)}};
  return root.dump(2) + "\n";
}

/// Writes tokenizer.json atomically (temporary file, fsync, rename). @throws error if the file cannot be written
template <class = void>
inline void write_tokenizer_json(const hf_bpe& codec, const std::filesystem::path& path) {
  acttok::detail::write_file_atomically(path, tokenizer_json_text(codec), "write_tokenizer_json");
}

/// Parses processor_config.json: scale (number > 0), vocab_size (integer >= 1), min_token (int32), time_horizon and
/// action_dim (null or integer >= 0; 0 means unset), processor_class "UniversalActionProcessor" when present.
/// @throws format_error naming the field
template <class Tag = void>
[[nodiscard]] inline hf_fast_config parse_processor_config(std::string_view text,
                                                           std::string_view where = "processor_config.json",
                                                           const limits& lim = {}) {
  const json j = detail::parse(text, where, lim);
  if (!j.is_object()) acttok::detail::raise<format_error>(where, ": expected a JSON object, found ", j.type_name());
  hf_fast_config c;
  const json* scale = detail::field(j, "scale");
  if (scale == nullptr || !scale->is_number() || !(scale->get<double>() > 0) ||
      !std::isfinite(scale->get<double>()))
    acttok::detail::raise<format_error>(where, ": field 'scale' is ", scale == nullptr ? "missing" : scale->dump(),
                                        ", expected a finite number > 0");
  c.scale = scale->get<double>();
  const json* vs = detail::field(j, "vocab_size");
  if (vs == nullptr || !vs->is_number_integer() || vs->get<std::int64_t>() < 1)
    acttok::detail::raise<format_error>(where, ": field 'vocab_size' is ", vs == nullptr ? "missing" : vs->dump(),
                                        ", expected an integer >= 1");
  c.vocab_size = vs->get<std::int64_t>();
  const json* mt = detail::field(j, "min_token");
  if (mt == nullptr || !mt->is_number_integer() || mt->get<std::int64_t>() < std::numeric_limits<symbol>::min() ||
      mt->get<std::int64_t>() > std::numeric_limits<symbol>::max())
    acttok::detail::raise<format_error>(where, ": field 'min_token' is ", mt == nullptr ? "missing" : mt->dump(),
                                        ", expected an integer in the int32 range");
  c.min_token = symbol(mt->get<std::int64_t>());
  c.time_horizon = detail::optional_dim(j, where, "time_horizon");
  c.action_dim = detail::optional_dim(j, where, "action_dim");
  if (const json* pc = detail::field(j, "processor_class");
      pc != nullptr && !(pc->is_string() && pc->get<std::string>() == "UniversalActionProcessor"))
    acttok::detail::raise<format_error>(where, ": field 'processor_class' is ", pc->dump(),
                                        ", expected \"UniversalActionProcessor\"");
  return c;
}

/// Reads processor_config.json. @throws format_error
template <class = void>
[[nodiscard]] inline hf_fast_config read_processor_config(const std::filesystem::path& path, const limits& lim = {}) {
  return parse_processor_config(acttok::detail::read_file(path, "read_processor_config", lim.json_bytes),
                                path.filename().string(), lim);
}

/// processor_config.json text as the reference's save_pretrained writes it (auto_map names the reference's
/// processing_action_tokenizer.py, which must sit beside it for `AutoProcessor.from_pretrained`).
template <class Tag = void>
[[nodiscard]] inline std::string processor_config_text(const hf_fast_config& c) {
  using ordered_json = lazy_t<Tag, detail::ordered_json>;
  ordered_json j;
  j["action_dim"] = c.action_dim ? ordered_json(*c.action_dim) : ordered_json(nullptr);
  j["auto_map"] = {{"AutoProcessor", "processing_action_tokenizer.UniversalActionProcessor"}};
  j["min_token"] = c.min_token;
  j["processor_class"] = "UniversalActionProcessor";
  j["scale"] = c.scale;  // shortest round-trip form: reads back bit-exactly
  j["time_horizon"] = c.time_horizon ? ordered_json(*c.time_horizon) : ordered_json(nullptr);
  j["vocab_size"] = c.vocab_size;
  return j.dump(2) + "\n";
}

/// Writes processor_config.json atomically. @throws error if the file cannot be written
template <class = void>
inline void write_processor_config(const hf_fast_config& c, const std::filesystem::path& path) {
  acttok::detail::write_file_atomically(path, processor_config_text(c), "write_processor_config");
}

/// Parses tokenizer_config.json and returns clean_up_tokenization_spaces (false when absent: fit() writes false and
/// recent transformers default to false; a file from an older transformers that relied on its True default must
/// say so explicitly). @throws format_error naming the field
template <class Tag = void>
[[nodiscard]] inline bool parse_tokenizer_config(std::string_view text,
                                                 std::string_view where = "tokenizer_config.json",
                                                 const limits& lim = {}) {
  const json j = detail::parse(text, where, lim);
  if (!j.is_object()) acttok::detail::raise<format_error>(where, ": expected a JSON object, found ", j.type_name());
  const json* f = detail::field(j, "clean_up_tokenization_spaces");
  if (f == nullptr) return false;
  if (!f->is_boolean())
    acttok::detail::raise<format_error>(where, ": field 'clean_up_tokenization_spaces' is ", f->dump(),
                                        ", expected a bool");
  return f->get<bool>();
}

/// tokenizer_config.json as PreTrainedTokenizerFast.save_pretrained writes it for fit() (model_max_length left at
/// its default).
template <class Tag = void>
[[nodiscard]] inline std::string tokenizer_config_text(bool clean_up = false) {
  using ordered_json = lazy_t<Tag, detail::ordered_json>;
  ordered_json j;
  j["added_tokens_decoder"] = ordered_json::object();
  j["clean_up_tokenization_spaces"] = clean_up;
  j["tokenizer_class"] = "PreTrainedTokenizerFast";
  return j.dump(2) + "\n";
}

/// A Hugging Face FAST directory: the codec (min_token and clean-up taken from the configs) and the processor config.
struct fast_directory {
  hf_bpe codec;
  hf_fast_config config;
};

/// Reads `dir`/tokenizer.json, `dir`/processor_config.json and, if present, `dir`/tokenizer_config.json.
/// @throws format_error naming the file and field
template <class = void>
[[nodiscard]] inline fast_directory read_directory(const std::filesystem::path& dir, const limits& lim = {}) {
  const auto config = read_processor_config(dir / "processor_config.json", lim);
  bool clean_up = false;
  if (std::filesystem::exists(dir / "tokenizer_config.json"))
    clean_up = parse_tokenizer_config(
        acttok::detail::read_file(dir / "tokenizer_config.json", "read_directory", lim.json_bytes),
        "tokenizer_config.json", lim);
  return fast_directory{read_tokenizer_json(dir / "tokenizer.json", config.min_token, clean_up, lim), config};
}

/// Writes tokenizer.json, processor_config.json and tokenizer_config.json into `dir` (created if needed), each
/// atomically: a failure never leaves a half-written file in place of a good one.
/// @throws invalid_input if config.min_token differs from codec.min_token(); error if writing fails
template <class = void>
inline void write_directory(const std::filesystem::path& dir, const hf_bpe& codec, const hf_fast_config& config) {
  if (config.min_token != codec.min_token())
    acttok::detail::raise<invalid_input>("hf::write_directory: config.min_token is ", config.min_token,
                                         " but the codec's min_token is ", codec.min_token(), "; expected equal");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) acttok::detail::raise<error>("hf::write_directory: cannot create '", dir.string(), "': ", ec.message());
  write_tokenizer_json(codec, dir / "tokenizer.json");
  write_processor_config(config, dir / "processor_config.json");
  acttok::detail::write_file_atomically(dir / "tokenizer_config.json",
                                        tokenizer_config_text(codec.flags().clean_up_tokenization_spaces),
                                        "hf::write_directory");
}

}  // namespace hf
}  // namespace acttok
