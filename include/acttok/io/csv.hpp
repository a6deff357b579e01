// SPDX-License-Identifier: Apache-2.0
// acttok: read and write the episode CSV format of the shared datasets (`episode,t,a0,...,a{D-1}`).
#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/limits.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/labeled_dataset.hpp"

namespace acttok {
namespace detail {

/// At most `limit` characters of `s` for a message, with "..." when cut (a binary file read as CSV has no line
/// breaks; its "header" must not become a megabyte-long message).
template <class = void>
[[nodiscard]] inline std::string excerpt(std::string_view s, std::size_t limit = 80) {
  if (s.size() <= limit) return std::string(s);
  return std::string(s.substr(0, limit)) + "...";
}

/// Strips spaces and tabs around a field (hand-edited files sometimes have them; the format itself has none).
template <class = void>
[[nodiscard]] inline std::string_view trim_field(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

/// Writes `v` exactly as Python's `repr(float)` does (shortest round-trip digits; fixed notation when the decimal
/// exponent is in [-4, 16), else `d.ddde±XX`; integral values keep a trailing ".0"). The shared CSV files are written
/// this way, so reading and re-writing one reproduces it byte for byte. Returns the end of the written text; `out`
/// needs 32 chars.
template <class = void>
inline char* format_python_repr(double v, char* out) noexcept {
  // Shortest round-trip digits in scientific form, e.g. "-1.2345e-07"; the rest is only re-layout of those digits.
  std::array<char, 40> sci{};
  const auto r = std::to_chars(sci.data(), sci.data() + sci.size(), v, std::chars_format::scientific);
  const char* p = sci.data();
  char* o = out;
  if (*p == '-') *o++ = *p++;
  std::array<char, 24> digits{};
  int ndigits = 0;
  while (p < r.ptr && *p != 'e') {
    if (*p != '.') digits[static_cast<std::size_t>(ndigits++)] = *p;
    ++p;
  }
  int exponent = 0;
  if (p < r.ptr) {  // skip 'e', parse the signed exponent
    ++p;
    const bool negative = *p == '-';
    if (*p == '-' || *p == '+') ++p;
    while (p < r.ptr) exponent = exponent * 10 + (*p++ - '0');
    if (negative) exponent = -exponent;
  }
  const int decpt = exponent + 1;  // value = 0.d1d2... × 10^decpt, CPython's convention
  const auto digit = [&](int i) { return digits[static_cast<std::size_t>(i)]; };
  if (decpt > -4 && decpt <= 16) {
    if (decpt <= 0) {
      *o++ = '0';
      *o++ = '.';
      for (int i = 0; i < -decpt; ++i) *o++ = '0';
      for (int i = 0; i < ndigits; ++i) *o++ = digit(i);
    } else if (decpt < ndigits) {
      for (int i = 0; i < decpt; ++i) *o++ = digit(i);
      *o++ = '.';
      for (int i = decpt; i < ndigits; ++i) *o++ = digit(i);
    } else {
      for (int i = 0; i < ndigits; ++i) *o++ = digit(i);
      for (int i = ndigits; i < decpt; ++i) *o++ = '0';
      *o++ = '.';
      *o++ = '0';
    }
  } else {
    *o++ = digit(0);
    if (ndigits > 1) {
      *o++ = '.';
      for (int i = 1; i < ndigits; ++i) *o++ = digit(i);
    }
    *o++ = 'e';
    *o++ = exponent < 0 ? '-' : '+';
    const int magnitude = exponent < 0 ? -exponent : exponent;
    if (magnitude < 10) *o++ = '0';
    o = std::to_chars(o, o + 4, magnitude).ptr;
  }
  return o;
}

/// Parses a whole field as a non-negative integer (the `episode` and `t` columns).
template <class = void>
[[nodiscard]] inline bool parse_index_field(std::string_view s, std::int64_t& value) noexcept {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && value >= 0;
}

/// Reads a text file line by line through a reusable block buffer, so a large file is never held in memory whole
/// (on machines where page faults are expensive, touching an extra copy of an 18 MB file costs more than parsing).
/// Lines are returned without their LF and without a CR before it; a view is valid until the next call. A file
/// larger than lim.file_bytes, or a line longer than lim.line_bytes (a device such as /dev/zero has no line breaks
/// and no size), is a format_error before it is held in memory.
class csv_line_reader {
 public:
  csv_line_reader(const std::filesystem::path& file, std::string_view where, const limits& lim = {})
      : file_(file.string()), where_(where), max_line_(lim.line_bytes) {
    std::error_code ec;
    const auto status = std::filesystem::status(file, ec);
    if (!std::filesystem::exists(status)) raise<format_error>(where, ": ", file_, ": no such file");
    if (std::filesystem::is_directory(status))
      raise<format_error>(where, ": ", file_, ": is a directory, expected a file");
    in_.open(file, std::ios::binary);
    if (!in_) raise<format_error>(where, ": ", file_, ": cannot be opened for reading");
    // One block for small files, 1 MiB blocks for large ones (the buffer grows if a single line is longer).
    const auto size = std::filesystem::file_size(file, ec);
    if (!ec && std::filesystem::is_regular_file(status) && size > lim.file_bytes)
      raise<format_error>(where, ": ", file_, ": has ", size, " bytes, more than the limit of ", lim.file_bytes,
                          " (acttok::limits::file_bytes)");
    buffer_.resize(ec ? std::size_t{1} << 16
                      : std::clamp<std::size_t>(static_cast<std::size_t>(size) + 1, 4096, 1 << 20));
  }

  /// The next line, or false at the end of the file.
  bool next(std::string_view& line) {
    while (true) {
      const char* base = buffer_.data();
      if (const void* nl = std::memchr(base + begin_, '\n', end_ - begin_)) {
        const auto pos = static_cast<std::size_t>(static_cast<const char*>(nl) - base);
        line = std::string_view(base + begin_, pos - begin_);
        begin_ = pos + 1;
        ++lines_;
        break;
      }
      if (eof_) {
        if (begin_ == end_) return false;
        line = std::string_view(base + begin_, end_ - begin_);  // last line without a final newline
        begin_ = end_;
        ++lines_;
        break;
      }
      refill();
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }

  /// Bytes read from the file so far (to tell an empty file from a file of blank lines).
  [[nodiscard]] std::size_t bytes_read() const noexcept { return total_; }

 private:
  void refill() {
    // Keep the partial line, grow the buffer if that line fills it, then read another block after it.
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (end_ > max_line_)
      raise<format_error>(where_, ": ", file_, ":", lines_ + 1, ": the line is longer than the limit of ", max_line_,
                          " bytes (acttok::limits::line_bytes)");
    if (end_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);
    in_.read(buffer_.data() + end_, static_cast<std::streamsize>(buffer_.size() - end_));
    const auto got = static_cast<std::size_t>(in_.gcount());
    if (in_.bad()) raise<format_error>(where_, ": ", file_, ": read error after ", total_, " bytes");
    if (got == 0 || in_.eof()) eof_ = true;
    if (total_ == 0 && got >= 3 && std::memcmp(buffer_.data(), "\xEF\xBB\xBF", 3) == 0) begin_ = 3;  // UTF-8 BOM
    end_ += got;
    total_ += got;
  }

  std::string file_;
  std::string_view where_;
  std::ifstream in_;
  std::vector<char> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::size_t total_ = 0;
  std::size_t max_line_;
  std::size_t lines_ = 0;
  bool eof_ = false;
};

}  // namespace detail

/// Reads an episode CSV file: a header `episode,t,<name>,...` (the shared data uses `a0,...,a{D-1}`), then one row
/// per control step; episodes are contiguous with indices 0, 1, 2, ... and `t` runs 0, 1, 2, ... within each
/// episode. Accepts LF or CRLF line ends, a UTF-8 byte-order mark, spaces around fields and blank lines at the very
/// end. Values are parsed with std::from_chars (exact, locale-independent; the 36k×26 shared file takes well under a
/// second).
/// @param file  the CSV file; the dataset's name is the parent folder for `.../<set>/actions.csv`, else the stem
/// @returns     one N_i×D episode per episode index; `columns` holds the header's names after `episode,t`
/// @throws format_error  one line naming the file, the line number and the problem: missing or empty file, bad
///                       header, ragged row (found n fields, expected m), non-numeric field (quoted), NaN/Inf, an
///                       episode index that is not contiguous and increasing from 0, `t` not restarting at 0 or not
///                       consecutive, a header without rows
/// @see docs/file-formats.md (the CSV layout)
template <class = void>
[[nodiscard]] inline labeled_dataset read_csv(const std::filesystem::path& file, const limits& lim = {}) {
  constexpr std::string_view where = "acttok::read_csv";
  detail::csv_line_reader lines(file, where, lim);
  const std::string fname = file.string();
  std::string_view header;
  if (!lines.next(header))
    detail::raise<format_error>(where, ": ", fname, ": the file is empty, expected a header line");

  // Header.
  labeled_dataset out;
  out.name = detail::dataset_name_for(file);
  {
    std::vector<std::string_view> names;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = header.find(',', start);
      names.push_back(
          detail::trim_field(header.substr(start, comma == std::string_view::npos ? comma : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (names.size() < 3 || names[0] != "episode" || names[1] != "t")
      detail::raise<format_error>(where, ": ", fname, ":1: bad header '", detail::excerpt(header),
                                  "', expected 'episode,t,' followed by at least one action column (e.g. a0,a1,...)");
    std::unordered_set<std::string_view> seen;
    for (std::size_t i = 2; i < names.size(); ++i) {
      if (names[i].empty())
        detail::raise<format_error>(where, ": ", fname, ":1: bad header: column ", i + 1, " has an empty name");
      if (names[i].find_first_of("\"\r") != std::string_view::npos)
        detail::raise<format_error>(where, ": ", fname, ":1: bad header: column ", i + 1, " name '",
                                    detail::excerpt(names[i]),
                                    "' contains a quote or a carriage return (the format has no quoting)");
      if (!seen.insert(names[i]).second)
        detail::raise<format_error>(where, ": ", fname, ":1: bad header: column name '", detail::excerpt(names[i]),
                                    "' appears twice");
      out.columns.emplace_back(names[i]);
    }
  }
  const std::size_t dims = out.columns.size();
  const std::size_t fields_expected = dims + 2;

  // Rows. The current episode's values collect in one reused buffer and become a matrix when the episode ends, so
  // each value is stored once in a fresh allocation (the copy per episode is cheap; page faults are not).
  std::vector<double> current;
  std::vector<double> row(dims);
  index current_rows = 0;
  const auto d = static_cast<index>(dims);
  const auto flush = [&] {
    if (current_rows > 0) out.episodes.emplace_back(Eigen::Map<const matrix_d>(current.data(), current_rows, d));
    current.clear();
    current_rows = 0;
  };
  std::int64_t current_episode = -1;
  std::int64_t previous_t = -1;
  std::size_t line_no = 1;
  std::size_t blank_line = 0;  // first blank line not yet followed by data (blank lines are fine only at the end)
  std::string_view line;
  while (lines.next(line)) {
    ++line_no;
    if (detail::trim_field(line).empty()) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0)
      detail::raise<format_error>(where, ": ", fname, ":", blank_line, ": empty line, expected ", fields_expected,
                                  " fields");
    std::size_t field_index = 0;
    std::size_t start = 0;
    std::int64_t episode_value = 0;
    std::int64_t t_value = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::size_t stop = comma == std::string_view::npos ? line.size() : comma;
      if (field_index >= fields_expected) {
        // Too many fields: count them all so the message gives the real number.
        std::size_t found = field_index + 1;
        for (std::size_t i = stop; i < line.size(); ++i) found += line[i] == ',' ? 1U : 0U;
        detail::raise<format_error>(where, ": ", fname, ":", line_no, ": ragged row: found ", found,
                                    " fields, expected ", fields_expected, " (episode, t and ", dims,
                                    " action columns)");
      }
      const std::string_view field = detail::trim_field(line.substr(start, stop - start));
      if (field_index < 2) {
        std::int64_t& target = field_index == 0 ? episode_value : t_value;
        if (!detail::parse_index_field(field, target))
          detail::raise<format_error>(where, ": ", fname, ":", line_no, ": field ", field_index + 1, " (",
                                      field_index == 0 ? "episode" : "t", ") is not a non-negative integer: '",
                                      detail::excerpt(field), "'");
      } else {
        double v = 0.0;
        std::string_view text = field;
        // from_chars rejects a leading '+', which other writers emit; accept it (but not "+-1" or a lone "+").
        if (text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
        const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
        if (r.ec == std::errc::result_out_of_range)
          detail::raise<format_error>(where, ": ", fname, ":", line_no, ": field ", field_index + 1, " (column '",
                                      out.columns[field_index - 2], "') is out of the range of double: '",
                                      detail::excerpt(field), "'");
        if (r.ec != std::errc{} || r.ptr != text.data() + text.size() || text.empty())
          detail::raise<format_error>(where, ": ", fname, ":", line_no, ": field ", field_index + 1, " (column '",
                                      out.columns[field_index - 2], "') is not a number: '", detail::excerpt(field),
                                      "'");
        if (!std::isfinite(v))
          detail::raise<format_error>(where, ": ", fname, ":", line_no, ": field ", field_index + 1, " (column '",
                                      out.columns[field_index - 2], "') is ", std::isnan(v) ? "NaN" : "infinite", " ('",
                                      field, "'); the format allows finite values only");
        row[field_index - 2] = v;
      }
      ++field_index;
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (field_index != fields_expected)
      detail::raise<format_error>(where, ": ", fname, ":", line_no, ": ragged row: found ", field_index,
                                  " fields, expected ", fields_expected, " (episode, t and ", dims, " action columns)");

    // Episode bookkeeping: indices 0, 1, 2, ... in order; t restarts at 0 and counts up by one.
    if (episode_value == current_episode) {
      if (t_value != previous_t + 1)
        detail::raise<format_error>(where, ": ", fname, ":", line_no, ": t is ", t_value, " in episode ", episode_value,
                                    ", expected ", previous_t + 1, " (steps must be consecutive)");
    } else if (episode_value == current_episode + 1) {
      if (t_value != 0)
        detail::raise<format_error>(where, ": ", fname, ":", line_no, ": episode ", episode_value,
                                    " starts at t = ", t_value, ", expected t = 0");
      current_episode = episode_value;
      flush();
    } else if (current_episode < 0) {
      detail::raise<format_error>(where, ": ", fname, ":", line_no, ": the first episode index is ", episode_value,
                                  ", expected 0 (episodes are numbered 0, 1, 2, ...)");
    } else {
      detail::raise<format_error>(where, ": ", fname, ":", line_no, ": episode index ", episode_value, " follows ",
                                  current_episode, "; episodes must be contiguous and increasing (expected ",
                                  current_episode, " or ", current_episode + 1, ")");
    }
    previous_t = t_value;
    current.insert(current.end(), row.begin(), row.end());
    ++current_rows;
  }
  flush();
  if (out.episodes.empty()) detail::raise<format_error>(where, ": ", fname, ": the file has a header but no data rows");
  return out;
}

/// Writes `data` in the episode CSV format: header `episode,t,<columns>`, one row per step, values in Python's
/// `repr` form (shortest round-trip, so `read_csv` gets the same bits back and the shared files are reproduced
/// byte for byte), LF line ends.
/// @throws invalid_input  if an episode's column count differs from `columns.size()`, an episode is empty, a column
///                        name is empty or contains ',', '"', CR or LF, or a value is NaN/Inf (the format forbids
///                        them)
/// @throws format_error   if the stream fails
template <class = void>
inline void write_csv(std::ostream& out, const labeled_dataset& data) {
  constexpr std::string_view where = "acttok::write_csv";
  if (data.columns.empty()) detail::raise<invalid_input>(where, ": dataset '", data.name, "' has no columns");
  for (std::size_t c = 0; c < data.columns.size(); ++c) {
    const std::string& name = data.columns[c];
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
      detail::raise<invalid_input>(where, ": column ", c, " name '", name,
                                   "' is empty or contains ',', '\"', CR or LF, which the format cannot hold");
  }
  const auto dims = static_cast<index>(data.columns.size());
  for (std::size_t e = 0; e < data.episodes.size(); ++e) {
    const auto& ep = data.episodes[e];
    if (ep.cols() != dims || ep.rows() == 0)
      detail::raise<invalid_input>(where, ": episode ", e, " is ", ep.rows(), "x", ep.cols(), ", expected Nx", dims,
                                   " with N >= 1 (one column per label)");
    for (index t = 0; t < ep.rows(); ++t)
      for (index j = 0; j < dims; ++j)
        if (!std::isfinite(ep(t, j)))
          detail::raise<invalid_input>(where, ": episode ", e, " has ", ep(t, j), " at (t=", t, ", column '",
                                       data.columns[static_cast<std::size_t>(j)],
                                       "'); the format allows finite values only");
  }

  std::string buffer;
  buffer.reserve(1 << 16);
  buffer += "episode,t";
  for (const auto& name : data.columns) (buffer += ',') += name;
  buffer += '\n';
  std::array<char, 48> scratch{};
  for (std::size_t e = 0; e < data.episodes.size(); ++e) {
    const auto& ep = data.episodes[e];
    for (index t = 0; t < ep.rows(); ++t) {
      char* o = std::to_chars(scratch.data(), scratch.data() + scratch.size(), e).ptr;
      *o++ = ',';
      o = std::to_chars(o, scratch.data() + scratch.size(), t).ptr;
      buffer.append(scratch.data(), o);
      for (index j = 0; j < dims; ++j) {
        scratch[0] = ',';
        o = detail::format_python_repr(ep(t, j), scratch.data() + 1);
        buffer.append(scratch.data(), o);
      }
      buffer += '\n';
      if (buffer.size() > (1U << 16) - 1024U) {  // flush in blocks: one stream call per ~64 KiB
        out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
        buffer.clear();
      }
    }
  }
  out.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
  if (!out) detail::raise<format_error>(where, ": writing to the output stream failed");
}

/// Writes `data` to `file` (created or truncated); see the stream overload.
/// @throws format_error  if the file cannot be opened or written
template <class = void>
inline void write_csv(const std::filesystem::path& file, const labeled_dataset& data) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) detail::raise<format_error>("acttok::write_csv: ", file.string(), ": cannot be opened for writing");
  write_csv(out, data);
  out.close();
  if (!out) detail::raise<format_error>("acttok::write_csv: ", file.string(), ": writing failed");
}

}  // namespace acttok
