// SPDX-License-Identifier: Apache-2.0
// acttok: aligned plain-text tables and compact number formatting for reports printed to a terminal.
#pragma once

#include "acttok/core/error.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok::report {

/// Displayed width of UTF-8 text in terminal columns: one per code point ("±" and "×" are one column, not two
/// bytes). East Asian wide characters are not expected in report cells.
[[nodiscard]] inline std::size_t display_width(std::string_view text) noexcept {
  std::size_t n = 0;
  for (const char c : text)
    if ((static_cast<unsigned char>(c) & 0xC0U) != 0x80U) ++n;
  return n;
}

/// `v` with `decimals` digits after the point ("-" for NaN, "inf"/"-inf" for infinities: a report shows what it got).
[[nodiscard]] inline std::string format_fixed(double v, int decimals) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::fixed, std::clamp(decimals, 0, 17));
  if (r.ec != std::errc{}) return std::to_string(v);  // |v| too large for fixed notation in 64 chars
  std::string s(buf.data(), r.ptr);
  if (s.find_first_not_of("-0.") == std::string::npos && s.front() == '-') s.erase(0, 1);  // "-0.00" → "0.00"
  return s;
}

/// `v` with about `significant` significant digits in fixed notation, switching to scientific below 1e-4 or at
/// 1e7 and above (errors span 1e-6 to 1, throughputs 1e2 to 1e7).
[[nodiscard]] inline std::string format_sig(double v, int significant = 3) {
  if (!std::isfinite(v) || v == 0.0) return format_fixed(v, significant > 1 ? 1 : 0);
  const double a = std::abs(v);
  if (a < 1e-4 || a >= 1e7) {
    std::array<char, 64> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::scientific,
                                 std::max(0, significant - 1));
    return {buf.data(), r.ptr};
  }
  const int magnitude = static_cast<int>(std::floor(std::log10(a)));
  return format_fixed(v, std::max(0, significant - 1 - magnitude));
}

/// "mean ± std" with the same decimals on both.
[[nodiscard]] inline std::string format_mean_std(double mean, double sd, int decimals = 1) {
  return format_fixed(mean, decimals) + " ± " + format_fixed(sd, decimals);
}

/// A rate with a k/M suffix and three significant digits: 1234567 → "1.23M", 45210 → "45.2k", 812 → "812".
[[nodiscard]] inline std::string format_rate(double per_second) {
  if (!std::isfinite(per_second)) return format_fixed(per_second, 0);
  const double a = std::abs(per_second);
  if (a >= 1e9) return format_sig(per_second / 1e9, 3) + "G";
  if (a >= 1e6) return format_sig(per_second / 1e6, 3) + "M";
  if (a >= 1e4) return format_sig(per_second / 1e3, 3) + "k";
  return format_sig(per_second, 3);
}

/// Column alignment. Numbers read best right-aligned, names left-aligned.
enum class align { left, right };

/// A plain-text table: a header row, a rule of '-' under it, then the rows; columns separated by two spaces and
/// padded to their widest cell (in display columns, so "±" counts once).
class text_table {
 public:
  /// @throws invalid_input if `header` is empty or `alignment` is non-empty with another length than `header`
  explicit text_table(std::vector<std::string> header, std::vector<align> alignment = {})
      : header_(std::move(header)), align_(std::move(alignment)) {
    if (header_.empty()) acttok::detail::raise<invalid_input>("report::text_table: the header has no columns");
    if (align_.empty()) {
      align_.assign(header_.size(), align::right);
      align_[0] = align::left;  // the first column names the row
    }
    if (align_.size() != header_.size())
      acttok::detail::raise<invalid_input>("report::text_table: ", align_.size(), " alignments for ", header_.size(),
                                   " columns, expected one per column");
  }

  /// Appends a row. @throws invalid_input if it does not have one cell per column
  void add_row(std::vector<std::string> cells) {
    if (cells.size() != header_.size())
      acttok::detail::raise<invalid_input>("report::text_table::add_row: row ", rows_.size(), " has ", cells.size(),
                                   " cells, expected ", header_.size());
    rows_.push_back(std::move(cells));
  }

  [[nodiscard]] std::size_t rows() const noexcept { return rows_.size(); }
  [[nodiscard]] std::size_t columns() const noexcept { return header_.size(); }

  /// The table as text, every line ending in '\n' and without trailing spaces.
  [[nodiscard]] std::string render() const {
    std::vector<std::size_t> width(header_.size());
    for (std::size_t c = 0; c < header_.size(); ++c) width[c] = display_width(header_[c]);
    for (const auto& row : rows_)
      for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], display_width(row[c]));
    std::string out;
    const auto emit = [&](const std::vector<std::string>& row) {
      std::string line;
      for (std::size_t c = 0; c < row.size(); ++c) {
        const std::string pad(width[c] - display_width(row[c]), ' ');
        if (c != 0) line += "  ";
        line += align_[c] == align::right ? pad + row[c] : row[c] + pad;
      }
      while (!line.empty() && line.back() == ' ') line.pop_back();
      out += line + '\n';
    };
    emit(header_);
    std::size_t total = 0;
    for (const std::size_t w : width) total += w;
    out += std::string(total + 2 * (width.size() - 1), '-') + '\n';
    for (const auto& row : rows_) emit(row);
    return out;
  }

 private:
  std::vector<std::string> header_;
  std::vector<align> align_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace acttok::report
