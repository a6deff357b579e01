// SPDX-License-Identifier: Apache-2.0
// acttok tool: data loading, list parsing and JSON code lines shared by the subcommands.
#include "common.hpp"

#include <acttok/core/file.hpp>
#include <acttok/core/serialize.hpp>
#include <acttok/data/synthetic.hpp>
#include <acttok/io/reader.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace acttok::tool {

labeled_dataset load_dataset(const std::optional<std::string>& file, const synthetic_choice& synth) {
  if (file) return read_dataset(*file);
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

any_tokenizer make_paradigm(const std::string& name, const paradigm_options& po, bool saturate) {
  if (saturate && name == "fast") {
    fast_options f;
    f.horizon = po.horizon;
    f.stride = po.stride;
    f.scale = po.scale;
    f.vocab_size = po.vocab_size;
    f.symbols = out_of_range::saturate;
    return {"fast", make_fast(f)};
  }
  if (saturate && name == "stable-fast") {
    stable_fast_options so;
    so.chunker.initial_length = po.horizon;
    so.chunker.stride = po.stride;
    so.scale = po.scale;
    so.vocab_size = po.vocab_size;
    so.symbols = out_of_range::saturate;
    return {"stable-fast", make_stable_fast(so)};
  }
  if (saturate && name == "bspline") {
    // make_bspline's settings, with the bins clipping values outside the range fitted on the training data.
    const index degree = std::min<index>(4, std::max<index>(po.horizon - 1, 0));
    const index ctrl = std::max(degree + 1, (po.horizon + 1) / 2);
    uniform_bins::options bins;
    bins.bins = 256;
    bins.conv = uniform_bins::convention::plain;
    bins.fit_range = true;
    bins.clip_out_of_range = true;
    return {"bspline", bspline_tokenizer(quantile_normalizer{}, fixed_chunker(po.horizon, po.stride),
                                         bspline(bspline::options{.degree = degree, .control_points = ctrl}),
                                         uniform_bins(bins), direct{})};
  }
  return any_tokenizer::make(name, po);
}

index symbols_beyond_alphabet(const any_tokenizer& tok, const matrix_d& chunk) {
  const auto count = [&](const auto& t) -> index {
    const auto alphabet = t.quantizer().alphabet();
    if (!alphabet) return 0;
    // The tokenizer's own normalizer and transform, and FAST's rounding (ties to even, as nearbyint does).
    const matrix_d c = t.transform().forward(t.normalizer().normalize(chunk));
    const double g = t.quantizer().scale();
    index n = 0;
    for (index i = 0; i < c.size(); ++i) {
      const double s = std::nearbyint(g * c.data()[i]);
      n += s < alphabet->lo || s > alphabet->hi ? 1 : 0;
    }
    return n;
  };
  if (const auto* b = tok.get<bspline_tokenizer>()) {
    const matrix_d c = b->transform().forward(b->normalizer().normalize(chunk));
    const double lo = b->quantizer().lo(), hi = b->quantizer().hi();
    return static_cast<index>((c.array() < lo || c.array() > hi).count());
  }
  if (const auto* f = tok.get<fast>()) return count(*f);
  if (const auto* s = tok.get<stable_fast>()) return count(*s);
  return 0;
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

std::vector<std::string> parse_paradigms(std::string_view text) {
  std::string known;
  for (const auto n : any_tokenizer::paradigm_names) known += (known.empty() ? "" : ", ") + std::string(n);
  if (text == "all") {
    std::vector<std::string> all;
    for (const auto n : any_tokenizer::paradigm_names) all.emplace_back(n);
    return all;
  }
  auto names = split_list(text, "--paradigms");
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto& n = names[i];
    if (std::find(std::begin(any_tokenizer::paradigm_names), std::end(any_tokenizer::paradigm_names), n) ==
        std::end(any_tokenizer::paradigm_names))
      throw usage_error("--paradigms: unknown paradigm '" + n + "', expected one of " + known + " (or all)");
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), n) !=
        names.begin() + static_cast<std::ptrdiff_t>(i))
      throw usage_error("--paradigms: '" + n + "' is listed twice");
  }
  return names;
}

std::string code_to_json(const any_code& code) {
  // nlohmann writes doubles in shortest round-trip form, so `decode` reads back the very same reals.
  return std::visit([](const auto& v) { return nlohmann::json(v).dump(); }, code);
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
