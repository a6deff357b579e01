// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/io/npy.hpp: .npy versions, dtypes and orders; .npz archives; every kind of bad file.
#include "acttok/io/npy.hpp"

#include <doctest/doctest.h>

#include "io_test_support.hpp"

using acttok::test::fixture;
using acttok::test::fixture_value;

namespace {

/// The N×D episode e of the fixture formula, optionally rounded through float32 like the generator's float32 files.
acttok::matrix_d expected_episode(int e, int n, int dims, bool as_float = false) {
  acttok::matrix_d m(n, dims);
  for (int t = 0; t < n; ++t)
    for (int d = 0; d < dims; ++d)
      m(t, d) = as_float ? static_cast<double>(static_cast<float>(fixture_value(e, t, d))) : fixture_value(e, t, d);
  return m;
}

void check_bad_npy(const std::string& name, const std::string& text) {
  CAPTURE(name);
  const std::string where = "acttok::read_npy: " + fixture(name).string() + ": ";
  CHECK_THROWS_WITH_AS((void)acttok::read_npy(fixture(name)), doctest::Contains((where + text).c_str()),
                       acttok::format_error);
}

void check_bad_npz(const std::string& name, const std::string& text) {
  CAPTURE(name);
  const std::string where = "acttok::read_npz: " + fixture(name).string() + ": ";
  CHECK_THROWS_WITH_AS((void)acttok::read_npz(fixture(name)), doctest::Contains((where + text).c_str()),
                       acttok::format_error);
}

}  // namespace

TEST_CASE("read_npy reads a 2-D float64 array as one episode, in every header version and layout") {
  const auto expected = expected_episode(0, 5, 3);
  for (const std::string name :
       {"io_good_f8.npy", "io_good_v2.npy", "io_good_v3.npy", "io_good_fortran.npy", "io_good_be.npy"}) {
    CAPTURE(name);
    const auto data = acttok::read_npy(fixture(name));
    CHECK(data.name == name.substr(0, name.size() - 4));
    CHECK(data.columns == std::vector<std::string>{"a0", "a1", "a2"});
    REQUIRE(data.episodes.size() == 1);
    CHECK(data.episodes[0] == expected);  // exact: float64 is copied, not converted
  }
}

TEST_CASE("read_npy reads a 3-D float32 array as E episodes, C and Fortran order") {
  for (const std::string name : {"io_good_f4_3d.npy", "io_good_f4_3d_fortran.npy"}) {
    CAPTURE(name);
    const auto data = acttok::read_npy(fixture(name));
    REQUIRE(data.episodes.size() == 3);
    CHECK(data.dims() == 2);
    for (int e = 0; e < 3; ++e) CHECK(data.episodes[static_cast<std::size_t>(e)] == expected_episode(e, 4, 2, true));
  }
}

TEST_CASE("read_npy converts integer dtypes exactly") {
  const auto i2 = acttok::read_npy(fixture("io_good_i2.npy"));  // np.arange(-6, 6).reshape(4, 3)
  REQUIRE(i2.episodes.size() == 1);
  REQUIRE(i2.episodes[0].rows() == 4);
  for (acttok::index k = 0; k < 12; ++k) CHECK(i2.episodes[0].data()[k] == static_cast<double>(k - 6));
  const auto u1 = acttok::read_npy(fixture("io_good_u1.npy"));  // np.arange(12).reshape(6, 2)
  REQUIRE(u1.episodes[0].rows() == 6);
  for (acttok::index k = 0; k < 12; ++k) CHECK(u1.episodes[0].data()[k] == static_cast<double>(k));
  const auto i8 = acttok::read_npy(fixture("io_good_i8.npy"));  // ±2^53, the largest exactly representable
  CHECK(i8.episodes[0](0, 0) == 9007199254740992.0);
  CHECK(i8.episodes[0](0, 1) == -9007199254740992.0);
}

TEST_CASE("read_npy rejects bad files, naming the file, the array shape or dtype and the problem") {
  check_bad_npy("io_bad_rank1.npy", "shape (5,) (dtype '<f8'), expected (N, D) for one episode or (E, N, D)");
  check_bad_npy("io_bad_rank4.npy", "shape (1, 2, 2, 2) (dtype '<f8'), expected (N, D)");
  check_bad_npy("io_bad_zero_rows.npy", "shape (0, 3) (dtype '<f8'), expected (N, D)");
  check_bad_npy("io_bad_complex.npy", "dtype '<c16' with shape (2, 2) is not supported");
  check_bad_npy("io_bad_bool.npy", "dtype '|b1' with shape (2, 2) is not supported");
  check_bad_npy("io_bad_f2.npy", "dtype '<f2' with shape (2, 2) is not supported");
  check_bad_npy("io_bad_structured.npy", "bad .npy header (structured (record) dtypes are not supported");
  check_bad_npy("io_bad_truncated.npy",
                "holds 112 data bytes, but shape (5, 3) of dtype '<f8' needs 15 x 8 = 120 "
                "(truncated file)");
  check_bad_npy("io_bad_trailing.npy",
                "holds 128 data bytes, but shape (5, 3) of dtype '<f8' needs 15 x 8 = 120 "
                "(trailing bytes)");
  check_bad_npy("io_bad_nan.npy", "element 7 (C order) of shape (5, 3) is NaN");
  check_bad_npy("io_bad_i8_big.npy", "integer element 0 (C order) of dtype '<i8' exceeds 2^53");
  check_bad_npy("io_bad_magic.npy", "not a .npy file");
  check_bad_npy("io_bad_version.npy", ".npy format version 9.0 is not supported");
  CHECK_THROWS_WITH_AS((void)acttok::read_npy(fixture("io_none.npy")), doctest::Contains("no such file"),
                       acttok::format_error);
}

TEST_CASE("read_npz reads each array as episodes in archive order") {
  const auto data = acttok::read_npz(fixture("io_good_episodes.npz"));
  CHECK(data.name == "io_good_episodes");
  REQUIRE(data.episodes.size() == 12);  // arr_0 .. arr_11: arr_10 must come after arr_9, not after arr_1
  for (int e = 0; e < 12; ++e) CHECK(data.episodes[static_cast<std::size_t>(e)] == expected_episode(e, e + 2, 3));
}

TEST_CASE("read_npz uses only the array named 'actions' when there is one") {
  const auto data = acttok::read_npz(fixture("io_good_actions.npz"));  // also holds 'obs' and 'rewards'
  REQUIRE(data.episodes.size() == 3);
  CHECK(data.dims() == 2);
  for (int e = 0; e < 3; ++e) CHECK(data.episodes[static_cast<std::size_t>(e)] == expected_episode(e, 4, 2));
}

TEST_CASE("read_npz rejects bad archives, naming the file, the array and the problem") {
  check_bad_npz("io_bad_deflate.npz",
                "member 'arr_0.npy' is DEFLATE-compressed; acttok reads only uncompressed "
                "(STORED) .npz members: save the file with np.savez, not np.savez_compressed");
  check_bad_npz("io_bad_dims.npz",
                "array 'arr_1': shape (3, 4) has D = 4 action dimensions, but earlier arrays "
                "have D = 3");
  check_bad_npz("io_bad_shape.npz", "array 'arr_1': shape (4,) (dtype '<f8'), expected (N, D)");
  check_bad_npz("io_bad_empty.npz", "the archive holds no arrays");
  check_bad_npz("io_bad_crc.npz", "member 'arr_0.npy' fails its CRC-32 check");
  check_bad_npz("io_bad_member.npz", "member 'notes.txt' is not a .npy array");
  check_bad_npz("io_bad_not_zip.npz", "not a zip archive");
}

TEST_CASE("truncated or corrupted .npy and .npz bytes give format_error, never a crash") {
  // A small fuzz over the good fixtures (run it under ASan/UBSan to catch out-of-bounds reads): every truncation
  // must be refused, and every single-byte corruption must either still parse or be refused as a format_error.
  const auto check_all = [](const std::string& bytes, bool npz) {
    const auto parse = [&](std::string_view b) {
      if (npz) {
        (void)acttok::detail::parse_npz(b, "fuzz", "f.npz");
      } else {
        const auto a = acttok::detail::parse_npy(b, "fuzz", "f.npy");
        acttok::dataset<double> out;
        acttok::index dims = 0;
        acttok::detail::append_npy_episodes(a, "fuzz", "f.npy", out, dims);
      }
    };
    std::size_t refused = 0;
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      CAPTURE(n);
      CHECK_THROWS_AS(parse(std::string_view(bytes).substr(0, n)), acttok::format_error);
    }
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      std::string damaged = bytes;
      damaged[i] = static_cast<char>(damaged[i] ^ 0x5A);
      try {
        parse(damaged);
      } catch (const acttok::format_error&) {
        ++refused;
      }
    }
    return refused;
  };
  const auto npy_refused = check_all(acttok::test::slurp(fixture("io_good_f8.npy")), false);
  const auto npz_refused = check_all(acttok::test::slurp(fixture("io_good_actions.npz")), true);
  MESSAGE("single-byte corruptions refused: .npy " << npy_refused << ", .npz " << npz_refused);
  CHECK(npz_refused > 0);
}
