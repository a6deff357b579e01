// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: loading acttok tokenizer files of every paradigm (any_tokenizer::load and each typed load /
// from_json), then using what loaded.
// Input: one mode byte, then the file text.
//   mode 0: the bytes as a file, through any_tokenizer::load (format, version, checksum, paradigm detection)
//   mode 1: the bytes as a file, through each typed load
//   mode 2: JSON with its checksum recomputed, through each typed from_json (so mutations reach the policy parsers
//           instead of stopping at the checksum: the checksum detects damage, it is not a defence against a file
//           written on purpose)
//   mode 3: as 2, written back to a file and loaded with any_tokenizer::load
// In every mode the text is first expanded by expand_nesting (0x01/0x02 + count: deep nesting from a few bytes).
// Loading may fail only with format_error. What loads must re-save to the same JSON and, when its sizes are
// modest, encode a chunk and decode codes without breaking the decode contract.
#include "acttok/core/checksum.hpp"
#include "fuzz_support.hpp"

namespace {

using namespace acttok;
using namespace acttok::fuzz;

// Largest integer in a JSON value, ignoring fields that hold ids or seeds rather than sizes.
std::uint64_t largest_size(const json& j) {
  std::uint64_t m = 0;
  if (j.is_number_integer() || j.is_number_unsigned()) {
    const auto v =
        j.is_number_unsigned() ? j.get<std::uint64_t>() : static_cast<std::uint64_t>(std::llabs(j.get<std::int64_t>()));
    return v;
  }
  if (j.is_number_float())
    return std::abs(j.get<double>()) < 1e18 ? static_cast<std::uint64_t>(std::abs(j.get<double>())) : ~0ULL;
  if (j.is_object()) {
    for (const auto& [k, v] : j.items())
      if (k != "seed" && k != "checksum" && k != "vocab_size" && k != "offset" && k != "min_token" && k != "alphabet")
        m = std::max(m, largest_size(v));
  } else if (j.is_array()) {
    for (const auto& v : j) m = std::max(m, largest_size(v));
  }
  return m;
}

template <class Tok>
void use(const Tok& t, const char* who) {
  // Re-saving is stable: what loaded serializes to text that loads back to the same text.
  const std::string text = t.to_json().dump();
  const std::string again = Tok::from_json(json::parse(text)).to_json().dump();
  require(text == again, who, "to_json(from_json(to_json(x))) differs from to_json(x)");
  if (!t.fitted() || t.dims() < 1 || t.dims() > 8 || t.chunker().max_length() > 64) return;
  if (largest_size(t.to_json()["tokenizer"]) > 4096) return;  // a file may ask for big work; that is not a bug

  const matrix_d chunk = walks(1, t.chunker().max_length(), t.dims(), 7).front();
  typename Tok::code code;
  try {
    code = t.encode(chunk);
  } catch (const invalid_input&) {
    return;  // e.g. coefficients outside the file's alphabet: a documented refusal
  }
  exercise_decode(t, std::span<const typename Tok::code_value>(code), decode_options{}, who);
  decode_options reference;
  reference.mode = decode_mode::reference;
  exercise_decode(t, std::span<const typename Tok::code_value>(code), reference, who);
}

template <class Tok>
void typed_from_json(const json& j, const char* who) {
  try {
    use(Tok::from_json(j), who);
  } catch (const format_error& e) {
    require_reason(e.what(), who);
  }
}

template <class Tok>
void typed_load(const std::filesystem::path& file, const char* who) {
  try {
    use(Tok::load(file), who);
  } catch (const format_error& e) {
    require_reason(e.what(), who);
  }
}

void any_load(const std::filesystem::path& file) {
  try {
    const any_tokenizer t = any_tokenizer::load(file);
    if (const auto* f = t.get<fast>()) use(*f, "fast");
    if (const auto* sf = t.get<stable_fast>()) use(*sf, "stable_fast");
    if (const auto* h = t.get<fast_hf>()) use(*h, "fast_hf");
    if (const auto* v = t.get<vq>()) use(*v, "vq");
    if (const auto* b = t.get<binning>()) use(*b, "binning");
    if (const auto* ff = t.get<fourier_flow>()) use(*ff, "fourier_flow");
    if (const auto* bs = t.get<bspline_tokenizer>()) use(*bs, "bspline");
  } catch (const format_error& e) {
    require_reason(e.what(), "any_tokenizer::load");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  byte_reader in(data, size);
  const unsigned mode = in.u8() % 4;
  const std::string expanded = expand_nesting(in.rest());
  const std::string_view text = expanded;
  const std::filesystem::path file = scratch_file("tokenizer.json");
  if (mode <= 1) {
    write_bytes(file, text);
    if (mode == 0) {
      any_load(file);
    } else {
      typed_load<fast>(file, "fast");
      typed_load<fast_hf>(file, "fast_hf");
      typed_load<stable_fast>(file, "stable_fast");
      typed_load<vq>(file, "vq");
      typed_load<binning>(file, "binning");
      typed_load<fourier_flow>(file, "fourier_flow");
      typed_load<bspline_tokenizer>(file, "bspline");
    }
    return 0;
  }
  json j;
  try {
    j = detail::parse_json(text, "fuzz");  // the depth limit, as every loader parses
  } catch (const format_error&) {
    return 0;
  } catch (const json::exception&) {
    return 0;
  }
  if (j.is_object() && j.contains("tokenizer")) j["checksum"] = detail::checksum_text(j["tokenizer"].dump());
  if (mode == 2) {
    typed_from_json<fast>(j, "fast");
    typed_from_json<fast_hf>(j, "fast_hf");
    typed_from_json<stable_fast>(j, "stable_fast");
    typed_from_json<vq>(j, "vq");
    typed_from_json<binning>(j, "binning");
    typed_from_json<fourier_flow>(j, "fourier_flow");
    typed_from_json<bspline_tokenizer>(j, "bspline");
  } else {
    write_bytes(file, j.dump());
    any_load(file);
  }
  return 0;
}
