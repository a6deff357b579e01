// SPDX-License-Identifier: Apache-2.0
// acttok tool: what every subcommand shares (data loading, usage errors, JSON code lines, timing).
#pragma once

#include "usage.hpp"

#include <acttok/any_tokenizer.hpp>
#include <acttok/core/stopwatch.hpp>
#include <acttok/io/labeled_dataset.hpp>

#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace acttok::tool {

/// Which built-in synthetic preset `--synthetic` picks when there is no --data.
struct synthetic_choice {
  std::string preset = "7d";  ///< "7d" (single arm) or "14d" (bimanual)
  int episodes = 0;           ///< 0: the generator's default
  std::uint64_t seed = 0;     ///< 0: the generator's default
};

/// `--data FILE` read with acttok::read_dataset (CSV, .npy, .npz, HDF5), or the built-in synthetic demonstrations
/// when `file` is empty, reading on `threads` workers (0: all cores). The returned `name` is what reports print.
/// @throws format_error from the readers (naming file, line or dataset, and the problem); usage_error for an
///         unknown preset
[[nodiscard]] labeled_dataset load_dataset(const std::optional<std::string>& file, const synthetic_choice& synth = {},
                                           unsigned threads = 0);

/// Where a dataset came from, for reports: the file path, or "built-in synthetic (<preset>)".
[[nodiscard]] std::string dataset_source(const std::optional<std::string>& file, const synthetic_choice& synth);

/// Loads `--tokenizer PATH`: an acttok tokenizer file (any paradigm), or a directory holding a Hugging Face FAST
/// tokenizer (tokenizer.json + processor_config.json).
/// @throws format_error naming the file and the problem
[[nodiscard]] any_tokenizer load_tokenizer(const std::string& path);

/// Splits "a,b , c" into {"a", "b", "c"}; empty items are a usage_error naming `what`.
[[nodiscard]] std::vector<std::string> split_list(std::string_view text, std::string_view what);

/// The registered paradigm names (any_tokenizer::names()) joined by `separator`, for help texts and messages.
[[nodiscard]] std::string registered_paradigms(std::string_view separator = ", ");

/// The paradigm names in the comparison's order, checked against any_tokenizer's list.
/// @throws usage_error naming an unknown name and listing the known ones
[[nodiscard]] std::vector<std::string> parse_paradigms(std::string_view text);

/// One code as a one-line JSON array: token ids as integers, reals in shortest round-trip form.
[[nodiscard]] std::string code_to_json(const any_code& code);

/// Appends code_to_json(code) to `out` (no string of its own per code).
void append_code_json(std::string& out, const any_code& code);

/// Parses one line of `acttok encode` output back into a code of the tokenizer's kind (token ids or reals).
/// @throws decode_error naming `line_number` and the problem (not JSON, not an array, a non-integer id, ...)
[[nodiscard]] any_code code_from_json(std::string_view line, std::size_t line_number, bool discrete);

/// Reads one line (without its LF) of at most `max_bytes` from `in`; false at the end of the input.
/// @throws decode_error "<where> line <n>: longer than the limit of <max_bytes> bytes (acttok::limits::line_bytes)"
///         as soon as the line passes the limit (a stream without line breaks, such as /dev/zero, is never held whole)
bool read_bounded_line(std::istream& in, std::string& line, std::size_t max_bytes, std::size_t line_number,
                       std::string_view where);

/// Writes `text` to `path` atomically; errors name the file.
void write_text_file(const std::string& path, const std::string& text, std::string_view what);

}  // namespace acttok::tool
