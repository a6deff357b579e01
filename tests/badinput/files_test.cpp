// SPDX-License-Identifier: Apache-2.0
// Bad-input table, acttok files: damaged, truncated, bit-flipped, wrong-version, wrong-paradigm and missing files
// get format_error; save/load round trips are bit-exact; a failed save leaves the good file in place.
#include <doctest/doctest.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include <bit>
#include <cerrno>
#include <csignal>
#include <cstring>

#include "badinput_support.hpp"

using namespace acttok;
using acttok::test::scratch_dir;
using acttok::test::slurp;
using acttok::test::spit;

namespace {

/// Every number in `a` equals the one in `b` to the bit (so -0.0 and 0.0 differ, as do NaN payloads), and the
/// trees have the same shape, keys, strings and types.
bool same_tree(const json& a, const json& b) {
  if (a.is_number_float() || b.is_number_float())
    return a.is_number_float() && b.is_number_float() &&
           std::bit_cast<std::uint64_t>(a.get<double>()) == std::bit_cast<std::uint64_t>(b.get<double>());
  if (a.is_number_integer() && b.is_number_integer()) return a == b;  // parsing gives unsigned for positive ints
  if (a.type() != b.type()) return false;
  if (a.is_object()) {
    if (a.size() != b.size()) return false;
    for (const auto& [k, v] : a.items())
      if (!b.contains(k) || !same_tree(v, b[k])) return false;
    return true;
  }
  if (a.is_array()) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (!same_tree(a[i], b[i])) return false;
    return true;
  }
  return a == b;
}

template <class Tok>
void check_round_trip(const Tok& t, const std::filesystem::path& file) {
  t.save(file);
  const Tok u = Tok::load(file);
  CHECK(u.to_json().dump() == t.to_json().dump());
  CHECK(same_tree(u.to_json(), t.to_json()));
  CHECK(same_tree(json::parse(slurp(file)), t.to_json()));  // the file itself holds every double exactly
  // Saving what was loaded writes the same bytes; the loaded tokenizer behaves bit for bit the same.
  const auto again = file.string() + ".again";
  u.save(again);
  CHECK(slurp(again) == slurp(file));
  for (const auto& c : t.chunk(test::training()[1])) {
    const auto code = t.encode(c);
    CHECK(u.encode(c) == code);
    const matrix_d a = t.decode(code), b = u.decode(code);
    REQUIRE(a.size() == b.size());
    CHECK(std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0);
  }
  CHECK_FALSE(std::filesystem::exists(file.string() + ".partial"));
}

}  // namespace

TEST_CASE("save and load round trips are bit-exact for every paradigm") {
  const scratch_dir dir("roundtrip");
  check_round_trip(test::fitted_fast(), dir / "fast.json");
  check_round_trip(test::fitted_fast_hf(), dir / "fast_hf.json");
  check_round_trip(test::fitted_vq(), dir / "vq.json");
  check_round_trip(test::fitted_binning(), dir / "binning.json");
  check_round_trip(test::fitted_bspline(), dir / "bspline.json");
  check_round_trip(test::fitted_fourier_flow(), dir / "fourier_flow.json");
  // Doubles that shortest-form printing must not lose: -0.0, subnormals, extremes, values one ulp apart.
  const double awkward[] = {-0.0,
                            5e-324,
                            2.2250738585072014e-308,
                            1.7976931348623157e308,
                            0.1,
                            0.30000000000000004,
                            std::nextafter(1.0, 2.0)};
  for (const double v : awkward) {
    CAPTURE(v);
    const json j = {{"x", v}};
    CHECK(std::bit_cast<std::uint64_t>(json::parse(j.dump())["x"].get<double>()) == std::bit_cast<std::uint64_t>(v));
  }
}

TEST_CASE("bad input: truncated tokenizer file") {
  const scratch_dir dir("truncated");
  test::fitted_fast().save(dir / "good.json");
  const std::string text = slurp(dir / "good.json");
  for (const std::size_t keep : {std::size_t{0}, std::size_t{1}, text.size() / 3, text.size() / 2, text.size() - 3}) {
    CAPTURE(keep);
    spit(dir / "cut.json", text.substr(0, keep));
    CHECK_THROWS_WITH_AS((void)fast::load(dir / "cut.json"), doctest::Contains("' is not valid JSON ("), format_error);
    CHECK_THROWS_WITH_AS((void)any_tokenizer::load(dir / "cut.json"), doctest::Contains("is not valid JSON"),
                         format_error);
  }
}

TEST_CASE("bad input: bit-flipped tokenizer file") {
  // Every single-bit flip of a saved file is refused, or (a flip that keeps the same content, like 1e-05 → 1E-05)
  // loads the very same tokenizer: never a silently different one.
  const scratch_dir dir("flipped");
  test::fitted_binning().save(dir / "good.json");
  const std::string text = slurp(dir / "good.json");
  const std::string original = test::fitted_binning().to_json().dump();
  int refused = 0, harmless = 0, wrong = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    std::string flipped = text;
    flipped[i] = static_cast<char>(flipped[i] ^ (1 << (i % 8)));
    spit(dir / "flip.json", flipped);
    try {
      const binning b = binning::load(dir / "flip.json");
      (b.to_json().dump() == original ? harmless : wrong) += 1;
    } catch (const format_error&) {
      ++refused;
    }
  }
  CHECK(wrong == 0);
  CHECK(refused > 0);
  MESSAGE(refused, " of ", text.size(), " flips refused, ", harmless, " harmless");
  // One flip inside a number: valid JSON, changed content, caught by the checksum.
  const auto pos = text.find("\"stride\": 1");
  REQUIRE(pos != std::string::npos);
  std::string digit = text;
  digit[pos + 10] = '3';
  spit(dir / "digit.json", digit);
  CHECK_THROWS_WITH_AS((void)binning::load(dir / "digit.json"), doctest::Contains("checksum mismatch ("), format_error);
  CHECK_THROWS_WITH_AS((void)binning::load(dir / "digit.json"), doctest::Contains("computed): the file is damaged"),
                       format_error);
}

TEST_CASE("bad input: wrong format or version of a tokenizer file") {
  auto j = test::fitted_fast().to_json();
  j["version"] = 2;
  CHECK_THROWS_WITH_AS((void)fast::from_json(j),
                       "tokenizer::load: version 2 is not supported (this build reads version 1)", format_error);
  j["version"] = "1";
  CHECK_THROWS_WITH_AS((void)fast::from_json(j), doctest::Contains("field 'version' has the wrong type (string)"),
                       format_error);
  j = test::fitted_fast().to_json();
  j["format"] = "safetensors";
  CHECK_THROWS_WITH_AS((void)fast::from_json(j), "tokenizer::load: format is 'safetensors', expected 'acttok'",
                       format_error);
  CHECK_THROWS_WITH_AS((void)fast::from_json(json::array()), doctest::Contains("expected a JSON object, found array"),
                       format_error);
  j = test::fitted_fast().to_json();
  j.erase("tokenizer");
  CHECK_THROWS_WITH_AS((void)fast::from_json(j), "tokenizer::load: field 'tokenizer' is missing", format_error);
}

TEST_CASE("bad input: tokenizer file of another paradigm") {
  const scratch_dir dir("paradigm");
  test::fitted_vq().save(dir / "vq.json");
  // Which section is named first depends on the compiler (the sections are read as constructor arguments).
  CHECK_THROWS_WITH_AS((void)fast::load(dir / "vq.json"), doctest::Contains("but this tokenizer type expects '"),
                       format_error);
  auto j = test::fitted_vq().to_json();
  j["tokenizer"]["transform"]["kind"] = "dct2";
  j["checksum"] = detail::checksum_text(j["tokenizer"].dump());
  CHECK_THROWS_WITH_AS(
      (void)vq::from_json(j),
      doctest::Contains("tokenizer::load: transform is 'dct2' but this tokenizer type expects 'identity'"),
      format_error);
  CHECK_THROWS_WITH_AS((void)binning::load(dir / "vq.json"), doctest::Contains("but this tokenizer type expects"),
                       format_error);
  // any_tokenizer picks the paradigm from the kinds; a combination no paradigm has is refused.
  CHECK(any_tokenizer::load(dir / "vq.json").name() == "vq");
  j = test::fitted_vq().to_json();
  j["tokenizer"]["normalizer"]["kind"] = "mean_std";  // VQ over mean/std: no such paradigm
  j["checksum"] = detail::checksum_text(j["tokenizer"].dump());
  test::spit(dir / "odd.json", j.dump());
  CHECK_THROWS_WITH_AS(
      (void)any_tokenizer::load(dir / "odd.json"),
      doctest::Contains("is not an acttok tokenizer of a known paradigm (its policy kinds match none)"), format_error);
}

TEST_CASE("bad input: malformed field in a tokenizer file (checksum valid)") {
  // A file written on purpose (valid checksum) with a bad field: the policy's from_json names the field.
  auto with_checksum = [](json j) {
    j["checksum"] = detail::checksum_text(j["tokenizer"].dump());
    return j;
  };
  auto j = test::fitted_fast().to_json();
  j["tokenizer"]["chunker"]["horizon"] = 0;
  CHECK_THROWS_WITH_AS((void)fast::from_json(with_checksum(j)),
                       doctest::Contains("fixed_chunker::from_json: horizon 0 and stride 2 must be at least 1"),
                       format_error);
  j = test::fitted_fast().to_json();
  j["tokenizer"]["quantizer"]["scale"] = -3.0;
  CHECK_THROWS_WITH_AS((void)fast::from_json(with_checksum(j)),
                       doctest::Contains("scale_round::from_json: field 'scale'"), format_error);
  j = test::fitted_vq().to_json();
  j["tokenizer"]["codec"]["codebooks"][1].erase(0);
  CHECK_THROWS_WITH_AS((void)vq::from_json(with_checksum(j)),
                       doctest::Contains("residual_vq::from_json: codebook 1 has"), format_error);
  j = test::fitted_binning().to_json();
  j["tokenizer"]["normalizer"].erase("upper");
  CHECK_THROWS_WITH_AS((void)binning::from_json(with_checksum(j)),
                       doctest::Contains("quantile_normalizer::from_json: field 'upper' is missing"), format_error);
  j = test::fitted_fast().to_json();
  j["tokenizer"]["dims"] = -1;
  CHECK_THROWS_WITH_AS((void)fast::from_json(with_checksum(j)), "tokenizer::load: field 'dims' is -1, expected >= 0",
                       format_error);
  // Integer fields take JSON integers in range only: no truncation of 2.5, no undefined conversion of 1e300.
  j = test::fitted_fast().to_json();
  j["tokenizer"]["chunker"]["horizon"] = 2.5;
  CHECK_THROWS_WITH_AS((void)fast::from_json(with_checksum(j)),
                       doctest::Contains("fixed_chunker::from_json: field 'horizon' is 2.5, expected an integer in ["),
                       format_error);
  j["tokenizer"]["chunker"]["horizon"] = 1e300;
  CHECK_THROWS_WITH_AS((void)fast::from_json(with_checksum(j)),
                       doctest::Contains("field 'horizon' is 1e+300, expected an integer in ["), format_error);
  j = test::fitted_fast().to_json();
  j["version"] = 4294967297LL;  // 2^32 + 1 would wrap to 1 in an int
  CHECK_THROWS_WITH_AS((void)fast::from_json(j),
                       "tokenizer::load: field 'version' is 4294967297, expected an integer in [-2147483648, "
                       "2147483647]",
                       format_error);
  j = test::fitted_vq().to_json();
  j["tokenizer"]["codec"]["dim"] = std::int64_t{1} << 62;  // codes·dim overflows 64 bits
  CHECK_THROWS_WITH_AS((void)vq::from_json(with_checksum(j)),
                       doctest::Contains("residual_vq::from_json: codebook 0 has"), format_error);
}

TEST_CASE("bad input: a tokenizer file with a number beyond double's range") {
  // nlohmann reports 1e5000 as out_of_range, not parse_error: still a format_error naming the file.
  const scratch_dir dir("huge_number");
  test::fitted_fast().save(dir / "good.json");
  std::string text = slurp(dir / "good.json");
  const auto pos = text.find("\"dims\": ");
  REQUIRE(pos != std::string::npos);
  text.insert(pos + 8, "1e5000, \"x\": ");
  spit(dir / "huge.json", text);
  CHECK_THROWS_WITH_AS((void)fast::load(dir / "huge.json"), doctest::Contains("huge.json' is not valid JSON ("),
                       format_error);
  CHECK_THROWS_WITH_AS((void)any_tokenizer::load(dir / "huge.json"),
                       doctest::Contains("any_tokenizer::load: '"), format_error);
}

TEST_CASE("bad input: missing tokenizer file") {
  const scratch_dir dir("missing");
  CHECK_THROWS_WITH_AS((void)fast::load(dir / "nope.json"), doctest::Contains("tokenizer::load: cannot open '"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)fast::load(dir / "nope.json"), doctest::Contains("No such file or directory"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)any_tokenizer::load(dir / "nope.json"),
                       doctest::Contains("any_tokenizer::load: cannot open"), format_error);
  CHECK_THROWS_WITH_AS((void)fast::load(dir.path), doctest::Contains("tokenizer::load:"), format_error);
}

TEST_CASE("a save that cannot create its temporary file leaves the good file intact") {
  const scratch_dir dir("durable_create");
  const auto file = dir / "tok.json";
  test::fitted_fast().save(file);
  const std::string good = slurp(file);
  // The temporary sibling is a directory, so it cannot be opened as a file.
  std::filesystem::create_directory(file.string() + ".partial");
  CHECK_THROWS_WITH_AS(test::fitted_vq().save(file),
                       doctest::Contains(("tokenizer::save: cannot create '" + file.string() + ".partial'").c_str()),
                       error);
  CHECK(slurp(file) == good);
  CHECK(fast::load(file).to_json().dump() == test::fitted_fast().to_json().dump());
  // A file in a directory that does not exist: nothing is created.
  CHECK_THROWS_AS(test::fitted_fast().save(dir / "no_such_dir" / "tok.json"), error);
  CHECK_FALSE(std::filesystem::exists(dir / "no_such_dir"));
}

TEST_CASE("a save whose write fails half-way leaves the good file intact") {
  const scratch_dir dir("durable_write");
  const auto file = dir / "tok.json";
  test::fitted_binning().save(file);
  const std::string good = slurp(file);
  const std::string bigger = test::fitted_fast().to_json().dump(1);
  REQUIRE(bigger.size() > 4096);
  // RLIMIT_FSIZE makes the write fail after 2 KiB (EFBIG, with SIGXFSZ ignored), like a full disk would; it
  // applies to root too, unlike a read-only directory.
  rlimit old{};
  REQUIRE(getrlimit(RLIMIT_FSIZE, &old) == 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 2048;
  REQUIRE(setrlimit(RLIMIT_FSIZE, &small) == 0);
  std::string message;
  try {
    test::fitted_fast().save(file);
  } catch (const error& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  CHECK(message == "tokenizer::save: error writing '" + file.string() + ".partial': " + std::strerror(EFBIG));
  CHECK(slurp(file) == good);
  CHECK_FALSE(std::filesystem::exists(file.string() + ".partial"));
  CHECK(binning::load(file).to_json().dump() == test::fitted_binning().to_json().dump());
}

TEST_CASE("a save into a read-only directory leaves the good file intact") {
  if (::geteuid() == 0) {
    MESSAGE("skipped: running as root, which ignores directory permissions (the two tests above cover the failure)");
    return;
  }
  const scratch_dir dir("durable_readonly");
  const auto file = dir / "tok.json";
  test::fitted_binning().save(file);
  const std::string good = slurp(file);
  std::filesystem::permissions(dir.path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  CHECK_THROWS_WITH_AS(test::fitted_fast().save(file), doctest::Contains("cannot create"), error);
  std::filesystem::permissions(dir.path, std::filesystem::perms::owner_all);
  CHECK(slurp(file) == good);
}
