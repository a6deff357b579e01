// SPDX-License-Identifier: Apache-2.0
// Tests of read_csv's fast paths: the short-decimal parser gives from_chars' bits, the parallel read its errors.
#include "acttok/io/csv.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "io_test_support.hpp"

namespace {

/// What read_csv accepted before the fast path, for one field: std::from_chars over the whole text, after a leading
/// '+' (not "+-" or "++") is dropped. False if that refuses the text.
bool reference_value(const std::string& text, double& value) {
  std::string_view t = text;
  if (t.size() > 1 && t.front() == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);
  const auto r = std::from_chars(t.data(), t.data() + t.size(), value);
  return r.ec == std::errc{} && r.ptr == t.data() + t.size() && !t.empty();
}

/// Checks the fast path on `text`: when it accepts, the reference accepts too and gives the same bits. Returns
/// whether the fast path accepted.
bool check_fast_decimal(const std::string& text) {
  CAPTURE(text);
  double fast = 12345.0;
  const bool accepted = acttok::detail::parse_short_decimal(text.data(), text.data() + text.size(), fast);
  // Inside a CSV line, with more bytes after the field (the eight-byte digit step reads past the digits): the field
  // ends at the comma exactly when the whole text is accepted, with the same bits.
  const std::string in_line = text + ",123456789.5";
  double prefixed = 0.0;
  const char* stop = acttok::detail::parse_short_decimal_prefix(in_line.data(), in_line.data() + in_line.size(),
                                                                prefixed);
  if (!accepted) {
    CHECK(fast == 12345.0);  // untouched
    if (text.find(',') == std::string::npos) CHECK((stop == nullptr || stop != in_line.data() + text.size()));
    return false;
  }
  double reference = 0.0;
  REQUIRE(reference_value(text, reference));
  CHECK(std::bit_cast<std::uint64_t>(fast) == std::bit_cast<std::uint64_t>(reference));
  CHECK(stop == in_line.data() + text.size());
  CHECK(std::bit_cast<std::uint64_t>(prefixed) == std::bit_cast<std::uint64_t>(reference));
  return true;
}

struct split_mix {
  std::uint64_t state;
  std::uint64_t operator()() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
};

/// A CSV of `episodes` episodes of `steps` rows and 3 columns, values "%.6f" of a deterministic pattern; row r of
/// the file (0-based, after the header) is line r + 2.
std::string big_csv_text(int episodes, int steps) {
  std::string text = "episode,t,a0,a1,a2\n";
  char buf[128];
  for (int e = 0; e < episodes; ++e)
    for (int t = 0; t < steps; ++t) {
      const double v = (e * 7 + t % 13) * 0.001 - 0.5;
      std::snprintf(buf, sizeof buf, "%d,%d,%.6f,%.6f,%.6f\n", e, t, v, -v, v * 0.5);
      text += buf;
    }
  return text;
}

/// Replaces line `line_no` (1-based) of `text` by `replacement`.
std::string with_line(std::string text, std::size_t line_no, const std::string& replacement) {
  std::size_t begin = 0;
  for (std::size_t l = 1; l < line_no; ++l) begin = text.find('\n', begin) + 1;
  const std::size_t end = text.find('\n', begin);
  return text.replace(begin, end - begin, replacement);
}

/// read_csv of `text` (written to a scratch file) throws a format_error containing "<file>:<expected>".
void check_big_csv_error(const std::string& text, const std::string& expected) {
  CAPTURE(expected);
  acttok::test::scratch_dir dir("csvfast");
  const auto file = dir / "big.csv";
  acttok::test::spit(file, text);
  for (const unsigned threads : {0U, 1U})
    CHECK_THROWS_WITH_AS((void)acttok::read_csv(file, {}, threads),
                         doctest::Contains((file.string() + expected).c_str()), acttok::format_error);
}

}  // namespace

TEST_CASE("parse_short_decimal gives from_chars' bits on edge values and refuses what it does not handle") {
  // Accepted forms: sign, digits, point, digits; up to 19 digits whose integer is at most 2^53.
  for (const std::string text :
       {"0", "-0", "+0", "0.0", "-0.0", "-0.000000", "00", "007.50", "1", "+1.5", "-1.5", "0.1", "0.3", "2.675",
        "123.456789", "9007199254740992", "900719925474099.2", "0.9007199254740992", "4503599627370497",
        "-0.000000000000000001", "0.000000000000000005"})
    CHECK(check_fast_decimal(text));
  double zero = 1.0;
  REQUIRE(acttok::detail::parse_short_decimal("-0.0", std::string_view("-0.0").end(), zero));
  CHECK((zero == 0.0 && std::signbit(zero)));
  // Past 2^53 or 19 digits, exponents, other spellings: left to from_chars (which the CSV reader then uses).
  for (const std::string text :
       {"9007199254740993", "90071992547409930", "0.9007199254740993", "123456789012345678", "1.000000000000000000",
        "12345678901234567890", "1.2345678901234567890", "0.100000000000000005551", "1e5", "1.5e-3", "1.5E3", "-2e+2",
        "1.", ".5", "-.5", "+", "-", "", "+-1", "-+1", "++1", "1..2", "1.2.3", "inf", "-inf", "nan", "0x1p3", " 1",
        "1 ", "1,5", "1a", "\xd9\xa1"})
    CHECK_FALSE(check_fast_decimal(text));
  // The prefix form stops at the end of the number and says where, for the CSV field loop.
  const std::string field = "-0.250000,1";
  double v = 0.0;
  CHECK(acttok::detail::parse_short_decimal_prefix(field.data(), field.data() + field.size(), v) == field.data() + 9);
  CHECK(v == -0.25);
  const std::string exponent = "2.5e3,1";  // stops at the 'e': not a delimiter, so the CSV reader uses from_chars
  CHECK(acttok::detail::parse_short_decimal_prefix(exponent.data(), exponent.data() + exponent.size(), v) ==
        exponent.data() + 3);
  const std::string letters = "-x";
  CHECK(acttok::detail::parse_short_decimal_prefix(letters.data(), letters.data() + letters.size(), v) == nullptr);
}

TEST_CASE("parse_short_decimal matches from_chars on random values in many decimal layouts") {
  split_mix next{42};
  char buf[512];
  std::size_t accepted = 0;
  std::size_t tried = 0;
  for (int i = 0; i < 60000; ++i) {
    // A random magnitude from 1e-12 to 1e18, printed with 0 to 20 decimals or as %.17g / %.6e; sometimes '+'.
    const double mantissa = static_cast<double>(next() >> 11) * 0x1.0p-53;
    const int exponent = static_cast<int>(next() % 31) - 12;
    double value = mantissa * std::pow(10.0, exponent);
    if (next() % 2 == 0) value = -value;
    const int layout = static_cast<int>(next() % 24);
    if (layout <= 20)
      std::snprintf(buf, sizeof buf, "%.*f", layout, value);
    else if (layout == 21)
      std::snprintf(buf, sizeof buf, "%.17g", value);
    else if (layout == 22)
      std::snprintf(buf, sizeof buf, "%.6e", value);
    else
      std::snprintf(buf, sizeof buf, "%.0f", std::floor(std::abs(value)));
    std::string text = buf;
    if (next() % 8 == 0 && text.front() != '-') text.insert(text.begin(), '+');
    ++tried;
    accepted += check_fast_decimal(text) ? 1U : 0U;
  }
  // Random decimal strings too: random digit counts on both sides of the point, leading zeros included.
  for (int i = 0; i < 60000; ++i) {
    std::string text = next() % 2 == 0 ? "-" : "";
    const int int_digits = 1 + static_cast<int>(next() % 19);
    const int frac_digits = static_cast<int>(next() % 20);
    for (int d = 0; d < int_digits; ++d) text += static_cast<char>('0' + next() % 10);
    if (frac_digits > 0) text += '.';
    for (int d = 0; d < frac_digits; ++d) text += static_cast<char>('0' + next() % 10);
    ++tried;
    accepted += check_fast_decimal(text) ? 1U : 0U;
  }
  // The fast path is taken for most of these (and the rest are checked to be refused, not mis-parsed).
  CHECK(accepted > tried / 3);
  CHECK(accepted < tried);
  // The layout the shared data and numpy's savetxt use ("%.6f" of values in about [-1, 1]) always takes it.
  for (int i = 0; i < 20000; ++i) {
    std::snprintf(buf, sizeof buf, "%.6f", static_cast<double>(next() >> 11) * 0x1.0p-52 - 1.0);
    CHECK(check_fast_decimal(buf));
  }
}

TEST_CASE("parse_short_index matches from_chars where it accepts") {
  for (const std::string text : {"0", "7", "00", "123456789012345678"}) {
    std::int64_t fast = -1, reference = -1;
    REQUIRE(acttok::detail::parse_short_index(text.data(), text.data() + text.size(), fast));
    std::from_chars(text.data(), text.data() + text.size(), reference);
    CHECK(fast == reference);
  }
  for (const std::string text : {"", "-1", "+1", "-0", "1234567890123456789", "1.0", "1e3", " 1", "x"}) {
    std::int64_t v = -1;
    CHECK_FALSE(acttok::detail::parse_short_index(text.data(), text.data() + text.size(), v));
    CHECK(v == -1);
  }
}

TEST_CASE("read_csv of a file of many blocks gives from_chars' values for every field") {
  // 100 episodes of 1,000 rows (about 3.3 MB): several reader blocks, each parsed in parts on the thread pool.
  const std::string text = big_csv_text(100, 1000);
  acttok::test::scratch_dir dir("csvfastgood");
  acttok::test::spit(dir / "big.csv", text);
  const auto data = acttok::read_csv(dir / "big.csv");
  REQUIRE(data.episodes.size() == 100);
  std::size_t pos = text.find('\n') + 1;
  std::size_t mismatches = 0;
  for (int e = 0; e < 100; ++e) {
    REQUIRE(data.episodes[static_cast<std::size_t>(e)].rows() == 1000);
    for (int t = 0; t < 1000; ++t) {
      const std::size_t end = text.find('\n', pos);
      const std::string line = text.substr(pos, end - pos);
      pos = end + 1;
      std::size_t field_start = line.find(',', line.find(',') + 1) + 1;
      for (int c = 0; c < 3; ++c) {
        const std::size_t comma = std::min(line.find(',', field_start), line.size());
        double reference = 0.0;
        std::from_chars(line.data() + field_start, line.data() + comma, reference);
        const double got = data.episodes[static_cast<std::size_t>(e)](t, c);
        mismatches += std::bit_cast<std::uint64_t>(got) == std::bit_cast<std::uint64_t>(reference) ? 0U : 1U;
        field_start = comma + 1;
      }
    }
  }
  CHECK(mismatches == 0);
  // one worker reads the same values
  const auto serial = acttok::read_csv(dir / "big.csv", {}, 1);
  REQUIRE(serial.episodes.size() == data.episodes.size());
  for (std::size_t e = 0; e < serial.episodes.size(); ++e) CHECK(serial.episodes[e] == data.episodes[e]);
}

TEST_CASE("read_csv of a large file reports the first problem in the file, at its true line") {
  const std::string text = big_csv_text(100, 1000);  // lines 2 ... 100,001; episode e starts at line 1000 e + 2
  // A bad value, a bad index and a ragged row in a late block.
  check_big_csv_error(with_line(text, 90'017, "90,15,0.1,abc,0.2"),
                      ":90017: field 4 (column 'a1') is not a number: 'abc'");
  check_big_csv_error(with_line(text, 77'777, "77,x,0.1,0.1,0.2"),
                      ":77777: field 2 (t) is not a non-negative integer: 'x'");
  check_big_csv_error(with_line(text, 99'999, "99,997,0.1,0.2"), ":99999: ragged row: found 4 fields, expected 5");
  check_big_csv_error(with_line(text, 65'000, "64,998,1e999,0,0"),
                      ":65000: field 3 (column 'a0') is out of the range of double: '1e999'");
  check_big_csv_error(with_line(text, 100'001, "99,999,0.1,0.2,nan"), ":100001: field 5 (column 'a2') is NaN ('nan')");
  // Two bad values: the earlier one is reported, whichever part of a block each falls in.
  check_big_csv_error(with_line(with_line(text, 50'500, "50,498,0.1,x1,0.2"), 50'100, "50,98,y2,0.1,0.2"),
                      ":50100: field 3 (column 'a0') is not a number: 'y2'");
  check_big_csv_error(with_line(with_line(text, 3'000, "2,998,z3,0.1,0.2"), 98'000, "97,998,w4,0.1,0.2"),
                      ":3000: field 3 (column 'a0') is not a number: 'z3'");
  // A bookkeeping error before a bad value, and a bad value before a bookkeeping error.
  check_big_csv_error(with_line(with_line(text, 60'000, "59,998,bad,0,0"), 40'000, "39,5,0.1,0.1,0.1"),
                      ":40000: t is 5 in episode 39, expected 998 (steps must be consecutive)");
  check_big_csv_error(with_line(with_line(text, 60'000, "59,0,0.1,0.1,0.1"), 40'000, "39,998,bad,0,0"),
                      ":40000: field 3 (column 'a0') is not a number: 'bad'");
  check_big_csv_error(with_line(text, 88'002, "88,1,0.1,0.1,0.1"),
                      ":88002: episode 88 starts at t = 1, expected t = 0");
  // A blank line in the middle, with a bad value after it: the blank line is the first problem.
  check_big_csv_error(with_line(with_line(text, 70'000, "   "), 80'000, "79,998,bad,0,0"),
                      ":70000: empty line, expected 5 fields");
}
