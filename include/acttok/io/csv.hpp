// SPDX-License-Identifier: Apache-2.0
// acttok: read and write the episode CSV format of the shared datasets (`episode,t,a0,...,a{D-1}`).
#pragma once

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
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
#include "acttok/core/parallel.hpp"
#include "acttok/core/types.hpp"
#include "acttok/io/detail/csv_number.hpp"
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
  if (parse_short_index(s.data(), s.data() + s.size(), value)) return true;
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), value);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && value >= 0;
}

namespace lazy {
/// Reads a text file line by line through a reusable block buffer, so a large file is never held in memory whole
/// (on machines where page faults are expensive, touching an extra copy of an 18 MB file costs more than parsing).
/// Lines are returned without their LF and without a CR before it; a view is valid until the next call. A file
/// larger than lim.file_bytes, or a line longer than lim.line_bytes (a device such as /dev/zero has no line breaks
/// and no size), is a format_error before it is held in memory.
template <class = void>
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

  /// All the complete lines the buffer holds (reading another block first when it holds none), as next() returns
  /// them, in `out` (cleared first); false at the end of the file. The views are valid until the next call.
  bool next_lines(std::vector<std::string_view>& out) {
    out.clear();
    while (true) {
      const char* const base = buffer_.data();
      const char* last = base + end_;  // one past the last LF in [begin_, end_), or base + begin_ if none
      while (last != base + begin_ && last[-1] != '\n') --last;
      if (last == base + begin_) {
        if (!eof_) {
          refill();
          continue;
        }
        if (begin_ == end_) return false;
        last = base + end_;  // the last line, without a final newline
      }
      for (const char* p = base + begin_; p < last;) {
        const auto* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(last - p)));
        const char* const stop = nl != nullptr ? nl : last;
        std::string_view line(p, static_cast<std::size_t>(stop - p));
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        out.push_back(line);
        p = stop + 1;
      }
      begin_ = static_cast<std::size_t>(last - base);
      lines_ += out.size();
      return true;
    }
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
}  // namespace lazy
using csv_line_reader = lazy::csv_line_reader<>;

/// Parses the data rows of an episode CSV, one line each, into the episode and t indices and the D values, with the
/// messages read_csv gives (the file, the line number, the field and its column, the text, what was expected).
/// Short plain decimals take an exact fast path (parse_short_decimal); every other text goes to std::from_chars.
template <class = void>
class csv_row_parser {
 public:
  csv_row_parser(std::string_view where, std::string_view file, const std::vector<std::string>& columns)
      : where_(where), file_(file), columns_(columns), fields_expected_(columns.size() + 2) {}

  /// Parses `line` (line `line_no` of the file, not blank) into `episode`, `t` and row[0, D).
  /// @throws format_error  a ragged row, an index that is not a non-negative integer, a value that is not a number,
  ///                       out of the range of double, NaN or infinite
  void parse(std::string_view line, std::size_t line_no, std::int64_t& episode, std::int64_t& t, double* row) const {
    std::size_t field_index = 0;
    const char* p = line.data();
    const char* const end = p + line.size();
    while (true) {
      // The common case first: a short plain decimal right up to the next ',' or the end of the line.
      if (field_index >= 2 && field_index < fields_expected_) {
        const char* const q = parse_short_decimal_prefix(p, end, row[field_index - 2]);
        if (q != nullptr && (q == end || *q == ',')) {
          ++field_index;
          if (q == end) break;
          p = q + 1;
          continue;
        }
      }
      const char* stop = p;
      while (stop != end && *stop != ',') ++stop;
      if (field_index >= fields_expected_) {
        // Too many fields: count them all so the message gives the real number.
        std::size_t found = field_index + 1;
        for (const char* q = stop; q != end; ++q) found += *q == ',' ? 1U : 0U;
        raise_ragged(line_no, found);
      }
      const char* b = p;  // the field without the spaces and tabs around it
      const char* e = stop;
      while (b != e && (*b == ' ' || *b == '\t')) ++b;
      while (e != b && (e[-1] == ' ' || e[-1] == '\t')) --e;
      if (field_index < 2) {
        std::int64_t& target = field_index == 0 ? episode : t;
        const std::string_view field(b, static_cast<std::size_t>(e - b));
        if (!parse_index_field(field, target))
          raise<format_error>(where_, ": ", file_, ":", line_no, ": field ", field_index + 1, " (",
                              field_index == 0 ? "episode" : "t", ") is not a non-negative integer: '",
                              excerpt(field), "'");
      } else if (const bool trimmed = b != p || e != stop;
                 !trimmed || !parse_short_decimal(b, e, row[field_index - 2])) {
        // the fast path has already failed on an untrimmed field's very bytes; a trimmed one gets its own try
        row[field_index - 2] = parse_value(std::string_view(b, static_cast<std::size_t>(e - b)), line_no, field_index);
      }
      ++field_index;
      if (stop == end) break;
      p = stop + 1;
    }
    if (field_index != fields_expected_) raise_ragged(line_no, field_index);
  }

 private:
  // Any other value text, with std::from_chars (and the reason it is refused).
  [[nodiscard]] double parse_value(std::string_view field, std::size_t line_no, std::size_t field_index) const {
    double v = 0.0;
    std::string_view text = field;
    // from_chars rejects a leading '+', which other writers emit; accept it (but not "+-1" or a lone "+").
    if (text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
    const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
    const std::string& column = columns_[field_index - 2];
    if (r.ec == std::errc::result_out_of_range)
      raise<format_error>(where_, ": ", file_, ":", line_no, ": field ", field_index + 1, " (column '", column,
                          "') is out of the range of double: '", excerpt(field), "'");
    if (r.ec != std::errc{} || r.ptr != text.data() + text.size() || text.empty())
      raise<format_error>(where_, ": ", file_, ":", line_no, ": field ", field_index + 1, " (column '", column,
                          "') is not a number: '", excerpt(field), "'");
    if (!std::isfinite(v))
      raise<format_error>(where_, ": ", file_, ":", line_no, ": field ", field_index + 1, " (column '", column,
                          "') is ", std::isnan(v) ? "NaN" : "infinite", " ('", field,
                          "'); the format allows finite values only");
    return v;
  }

  [[noreturn]] void raise_ragged(std::size_t line_no, std::size_t found) const {
    raise<format_error>(where_, ": ", file_, ":", line_no, ": ragged row: found ", found, " fields, expected ",
                        fields_expected_, " (episode, t and ", columns_.size(), " action columns)");
  }

  std::string_view where_;
  std::string_view file_;
  const std::vector<std::string>& columns_;
  std::size_t fields_expected_;
};

}  // namespace detail

/// Reads an episode CSV file: a header `episode,t,<name>,...` (the shared data uses `a0,...,a{D-1}`), then one row
/// per control step; episodes are contiguous with indices 0, 1, 2, ... and `t` runs 0, 1, 2, ... within each
/// episode. Accepts LF or CRLF line ends, a UTF-8 byte-order mark, spaces around fields and blank lines at the very
/// end. Values are parsed exactly and locale-independently: the same doubles as std::from_chars, short plain decimals
/// through a fast path (detail::parse_short_decimal). The lines of each block the reader holds are parsed on the
/// shared thread pool (core/parallel.hpp) on `threads` workers (0: all hardware threads) and checked in file order,
/// so an error names the first bad line as a line-by-line read does.
/// @param file  the CSV file; the dataset's name is the parent folder for `.../<set>/actions.csv`, else the stem
/// @returns     one N_i×D episode per episode index; `columns` holds the header's names after `episode,t`
/// @throws format_error  one line naming the file, the line number and the problem: missing or empty file, bad
///                       header, ragged row (found n fields, expected m), non-numeric field (quoted), NaN/Inf, an
///                       episode index that is not contiguous and increasing from 0, `t` not restarting at 0 or not
///                       consecutive, a header without rows
/// @see docs/file-formats.md (the CSV layout)
template <class = void>
[[nodiscard]] inline labeled_dataset read_csv(const std::filesystem::path& file, const limits& lim = {},
                                              unsigned threads = 0) {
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

  // Rows, one block of lines at a time (the reader's buffer): the lines are parsed on the thread pool in parts of
  // consecutive lines, each part stopping at its first bad line; then, in file order, blank lines and the episode
  // bookkeeping are checked and the rows appended, and a part's parse error is rethrown when its line is reached. So
  // the problem reported is the first one in the file, with the message a line-by-line read gives.
  // The current episode's values collect in one reused buffer and become a matrix when the episode ends, so each
  // value is stored once in a fresh allocation (the copy per episode is cheap; page faults are not).
  const detail::csv_row_parser<> parser(where, fname, out.columns);
  std::vector<double> current;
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
  constexpr std::size_t part_lines = 1024;
  struct part_error {
    std::size_t at;  // index in the block of the part's first bad line
    std::exception_ptr error;
  };
  std::vector<std::string_view> block;
  std::vector<std::int64_t> episode_values, t_values;
  std::vector<double> values;
  std::vector<unsigned char> blank;
  std::vector<part_error> errors;
  while (lines.next_lines(block)) {
    const std::size_t n = block.size();
    const std::size_t first_line_no = line_no + 1;
    episode_values.resize(n);
    t_values.resize(n);
    values.resize(n * dims);
    blank.resize(n);
    errors.assign((n + part_lines - 1) / part_lines, part_error{n, nullptr});
    detail::parallel_for(errors.size(), threads, [&](std::size_t k) {
      for (std::size_t i = k * part_lines, stop = std::min(n, i + part_lines); i < stop; ++i) {
        blank[i] = detail::trim_field(block[i]).empty() ? 1 : 0;
        if (blank[i] != 0) continue;
        try {
          parser.parse(block[i], first_line_no + i, episode_values[i], t_values[i], values.data() + i * dims);
        } catch (...) {
          errors[k] = {i, std::current_exception()};
          return;
        }
      }
    });
    const auto bad = std::find_if(errors.begin(), errors.end(), [](const part_error& e) { return e.error != nullptr; });
    const std::size_t bad_at = bad == errors.end() ? n : bad->at;
    for (std::size_t i = 0; i < n; ++i) {
      ++line_no;
      if (blank[i] != 0) {
        if (blank_line == 0) blank_line = line_no;
        continue;
      }
      if (blank_line != 0)
        detail::raise<format_error>(where, ": ", fname, ":", blank_line, ": empty line, expected ", fields_expected,
                                    " fields");
      if (i == bad_at) std::rethrow_exception(bad->error);
      const std::int64_t episode_value = episode_values[i];
      const std::int64_t t_value = t_values[i];

      // Episode bookkeeping: indices 0, 1, 2, ... in order; t restarts at 0 and counts up by one.
      if (episode_value == current_episode) {
        if (t_value != previous_t + 1)
          detail::raise<format_error>(where, ": ", fname, ":", line_no, ": t is ", t_value, " in episode ",
                                      episode_value, ", expected ", previous_t + 1, " (steps must be consecutive)");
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
      const double* row = values.data() + i * dims;
      current.insert(current.end(), row, row + dims);
      ++current_rows;
    }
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
