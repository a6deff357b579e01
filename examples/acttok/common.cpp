// SPDX-License-Identifier: Apache-2.0
// acttok tool: data loading, list parsing and JSON code lines shared by the subcommands.
#include "common.hpp"

#include <acttok/core/file.hpp>
#include <acttok/core/serialize.hpp>
#include <acttok/data/synthetic.hpp>
#include <acttok/io/reader.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <utility>

namespace acttok::tool {

labeled_dataset load_dataset(const std::optional<std::string>& file, const synthetic_choice& synth, unsigned threads) {
  if (file) return read_dataset(*file, {}, threads);
  synthetic_options opt;
  if (synth.preset == "7d") {
    opt = synthetic_options::single_arm();
  } else if (synth.preset == "14d") {
    opt = synthetic_options::bimanual();
  } else {
    throw usage_error("--synthetic: unknown preset '" + synth.preset + "', expected 7d or 14d");
  }
  if (synth.episodes > 0) opt.episodes = static_cast<index>(synth.episodes);
  if (synth.seed != 0) opt.seed = synth.seed;
  return generate_synthetic(opt);
}

std::string dataset_source(const std::optional<std::string>& file, const synthetic_choice& synth) {
  return file ? *file : "built-in synthetic demonstrations (" + synth.preset + ")";
}

any_tokenizer load_tokenizer(const std::string& path) { return any_tokenizer::load(path); }

std::vector<std::string> split_list(std::string_view text, std::string_view what) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = text.find(',', pos);
    std::string_view item = text.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (item.empty())
      throw usage_error(std::string(what) + ": empty item at position " + std::to_string(out.size() + 1) + " of '" +
                        std::string(text) + "'");
    out.emplace_back(item);
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return out;
}

std::string registered_paradigms(std::string_view separator) {
  std::string joined;
  for (const auto& n : any_tokenizer::names()) {
    if (!joined.empty()) joined += separator;
    joined += n;
  }
  return joined;
}

std::vector<std::string> parse_paradigms(std::string_view text) {
  const std::vector<std::string> registered = any_tokenizer::names();
  if (text == "all") return registered;
  const std::string known = registered_paradigms();
  auto names = split_list(text, "--paradigms");
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& n = names[i];
    if (std::find(registered.begin(), registered.end(), n) == registered.end())
      throw usage_error("--paradigms: unknown paradigm '" + n + "', expected one of " + known + " (or all)");
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), n) !=
        names.begin() + static_cast<std::ptrdiff_t>(i))
      throw usage_error("--paradigms: '" + n + "' is listed twice");
  }
  return names;
}

std::string code_to_json(const any_code& code) {
  std::string s;
  append_code_json(s, code);
  return s;
}

void append_code_json(std::string& out, const any_code& code) {
  if (const auto* ids = std::get_if<std::vector<token_id>>(&code)) {
    // The same text as nlohmann's dump ("[1,2,3]"), without building a JSON value per chunk: at most 11 characters
    // and a comma per id, written in place.
    const std::size_t start = out.size();
    out.resize(start + ids->size() * 12 + 2);
    char* p = out.data() + start;
    char* const end = out.data() + out.size();
    *p++ = '[';
    for (std::size_t i = 0; i < ids->size(); ++i) {
      if (i > 0) *p++ = ',';
      p = std::to_chars(p, end, (*ids)[i]).ptr;
    }
    *p++ = ']';
    out.resize(static_cast<std::size_t>(p - out.data()));
    return;
  }
  // nlohmann writes doubles in shortest round-trip form, so `decode` reads back the very same reals.
  out += nlohmann::json(std::get<std::vector<double>>(code)).dump();
}

any_code code_from_json(std::string_view line, std::size_t line_number, bool discrete) {
  const auto where = "decode: stdin line " + std::to_string(line_number);
  nlohmann::json j;
  try {
    j = detail::parse_json<decode_error>(line, where);
  } catch (const nlohmann::json::exception& e) {  // parse_error, or out_of_range for 1e400
    detail::raise<decode_error>(where, ": not valid JSON (", e.what(), ")");
  }
  if (!j.is_array()) detail::raise<decode_error>(where, ": expected a JSON array of ", discrete ? "token ids" : "reals",
                                                 ", found ", j.type_name());
  if (discrete) {
    std::vector<token_id> ids;
    ids.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      const auto& v = j[i];
      // Token ids are integers in int32 range; 3.0 or "3" is a malformed line, not an id.
      if (!v.is_number_integer())
        detail::raise<decode_error>(where, ": element ", i, " is ", v.dump(), ", expected an integer token id");
      // Above INT64_MAX nlohmann holds an unsigned value: read it as one (as int64 it would print as negative).
      const bool in_range = v.is_number_unsigned() ? std::in_range<token_id>(v.get<std::uint64_t>())
                                                   : std::in_range<token_id>(v.get<std::int64_t>());
      if (!in_range)
        detail::raise<decode_error>(where, ": element ", i, " is ", v.dump(), ", outside the 32-bit token id range");
      ids.push_back(static_cast<token_id>(v.get<std::int64_t>()));
    }
    return ids;
  }
  std::vector<double> reals;
  reals.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number())
      detail::raise<decode_error>(where, ": element ", i, " is ", j[i].dump(), ", expected a number");
    reals.push_back(j[i].get<double>());
  }
  return reals;
}

bool read_bounded_line(std::istream& in, std::string& line, std::size_t max_bytes, std::size_t line_number,
                       std::string_view where) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  bool any = false;
  for (int c = buf->sbumpc(); c != std::char_traits<char>::eof(); c = buf->sbumpc()) {
    any = true;
    if (c == '\n') break;
    if (line.size() == max_bytes)
      detail::raise<decode_error>(where, " line ", line_number, ": longer than the limit of ", max_bytes,
                                  " bytes (acttok::limits::line_bytes)");
    line.push_back(static_cast<char>(c));
  }
  return any;
}

void write_text_file(const std::string& path, const std::string& text, std::string_view what) {
  detail::write_file_atomically(path, text, what);
}

}  // namespace acttok::tool
