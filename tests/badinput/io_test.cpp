// SPDX-License-Identifier: Apache-2.0
// Bad-input table, dataset files: ragged, non-numeric and NaN CSV, missing files, wrong shapes in .npy / .npz /
// HDF5 all get format_error naming the file, the place (line, array, dataset) and the problem.
#include <doctest/doctest.h>

#include <cstdint>
#include <string>

#include "acttok/io/reader.hpp"
#include "badinput_support.hpp"

using namespace acttok;
using acttok::test::fixture;
using acttok::test::scratch_dir;
using acttok::test::spit;

namespace {

/// A .npy file (format 1.0) with the given header dict and payload.
std::string npy(const std::string& dict, const std::string& payload) {
  std::string header = dict;
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xFF);
  out += static_cast<char>(header.size() >> 8);
  return out + header + payload;
}

std::string doubles(std::initializer_list<double> v) {
  std::string s(v.size() * sizeof(double), '\0');
  std::memcpy(s.data(), std::data(v), s.size());
  return s;
}

void check_csv(const scratch_dir& dir, const std::string& text, const std::string& message) {
  const auto file = dir / "actions.csv";
  spit(file, text);
  CHECK_THROWS_WITH_AS((void)read_csv(file), doctest::Contains((file.string() + message).c_str()), format_error);
  CHECK_THROWS_WITH_AS((void)read_dataset(file), doctest::Contains("acttok::read_csv: "), format_error);
}

}  // namespace

TEST_CASE("bad input: ragged CSV row") {
  const scratch_dir dir("csv_ragged");
  check_csv(dir, "episode,t,a0,a1\n0,0,1.0,2.0\n0,1,1.5\n",
            ":3: ragged row: found 3 fields, expected 4 (episode, t and 2 action columns)");
  check_csv(dir, "episode,t,a0,a1\n0,0,1.0,2.0,3.0\n", ":2: ragged row: found 5 fields, expected 4");
}

TEST_CASE("bad input: non-numeric CSV field") {
  const scratch_dir dir("csv_text");
  check_csv(dir, "episode,t,a0,a1\n0,0,1.0,abc\n", ":2: field 4 (column 'a1') is not a number: 'abc'");
  check_csv(dir, "episode,t,a0\n0,x,1.0\n", ":2: field 2 (t) is not a non-negative integer: 'x'");
  check_csv(dir, "episode,t,a0\n0,0,1e999\n", ":2: field 3 (column 'a0') is out of the range of double: '1e999'");
}

TEST_CASE("bad input: NaN or infinite CSV value") {
  const scratch_dir dir("csv_nan");
  check_csv(dir, "episode,t,a0,a1\n0,0,1.0,2.0\n0,1,nan,2.0\n",
            ":3: field 3 (column 'a0') is NaN ('nan'); the format allows finite values only");
  check_csv(dir, "episode,t,a0\n0,0,-inf\n", ":2: field 3 (column 'a0') is infinite ('-inf')");
}

TEST_CASE("bad input: CSV structure (header, episodes, steps, empty)") {
  const scratch_dir dir("csv_structure");
  check_csv(dir, "", ": the file is empty, expected a header line");
  check_csv(dir, "ep,t,a0\n0,0,1.0\n", ":1: bad header 'ep,t,a0'");
  check_csv(dir, "episode,t,a0,a0\n0,0,1,2\n", ":1: bad header: column name 'a0' appears twice");
  check_csv(dir, "episode,t,a0\n0,0,1\n0,2,1\n", ":3: t is 2 in episode 0, expected 1 (steps must be consecutive)");
  check_csv(dir, "episode,t,a0\n0,0,1\n1,1,1\n", ":3: episode 1 starts at t = 1, expected t = 0");
}

TEST_CASE("bad input: missing dataset file or directory") {
  const scratch_dir dir("missing_data");
  for (const char* name : {"none.csv", "none.npy", "none.npz"}) {
    CAPTURE(name);
    CHECK_THROWS_WITH_AS((void)read_dataset(dir / name),
                         doctest::Contains(((dir / name).string() + ": no such file").c_str()), format_error);
  }
  CHECK_THROWS_WITH_AS((void)read_csv(dir.path), doctest::Contains(": is a directory, expected a file"), format_error);
  CHECK_THROWS_WITH_AS((void)read_dataset(dir / "actions.parquet"),
                       doctest::Contains("unknown extension '.parquet', expected .csv, .npy, .npz, .h5 or .hdf5"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_hdf5(dir / "none.hdf5"), doctest::Contains("none.hdf5: no such file"), format_error);
}

TEST_CASE("bad input: wrong shape in a .npy file") {
  const scratch_dir dir("npy_shape");
  const auto file = dir / "a.npy";
  spit(file, npy("{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }", doubles({1, 2, 3})));
  CHECK_THROWS_WITH_AS((void)read_npy(file),
                       doctest::Contains("shape (3,) (dtype '<f8'), expected (N, D) for one episode or (E, N, D)"),
                       format_error);
  spit(file, npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 0), }", ""));
  CHECK_THROWS_WITH_AS((void)read_npy(file), doctest::Contains("shape (2, 0)"), format_error);
  spit(file, npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }", doubles({1, 2, 3})));
  CHECK_THROWS_WITH_AS((void)read_npy(file), doctest::Contains("holds 24 data bytes, but shape (2, 2)"), format_error);
  spit(file, npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }",
                 doubles({1, std::numeric_limits<double>::quiet_NaN()})));
  CHECK_THROWS_WITH_AS((void)read_npy(file), doctest::Contains("element 1 (C order) of shape (1, 2) is NaN"),
                       format_error);
  spit(file, npy("{'descr': '<c16', 'fortran_order': False, 'shape': (1, 1), }", std::string(16, '\0')));
  CHECK_THROWS_WITH_AS((void)read_npy(file), doctest::Contains("dtype '<c16' with shape (1, 1) is not supported"),
                       format_error);
  spit(file, "PK\x03\x04 not numpy");
  CHECK_THROWS_WITH_AS((void)read_npy(file), doctest::Contains("not a .npy file (missing the \\x93NUMPY magic)"),
                       format_error);
}

TEST_CASE("bad input: wrong shape in a .npz archive") {
  // The committed io fixtures (tests/fixtures/generate_io_fixtures.py) are real np.savez archives.
  CHECK_THROWS_WITH_AS((void)read_npz(fixture("io_bad_dims.npz")),
                       doctest::Contains("action dimensions, but earlier arrays have D = "), format_error);
  CHECK_THROWS_WITH_AS((void)read_npz(fixture("io_bad_shape.npz")), doctest::Contains("expected (N, D)"), format_error);
  CHECK_THROWS_WITH_AS((void)read_npz(fixture("io_bad_deflate.npz")), doctest::Contains("is DEFLATE-compressed"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_npz(fixture("io_bad_crc.npz")), doctest::Contains("fails its CRC-32 check"),
                       format_error);
  const scratch_dir dir("npz");
  spit(dir / "x.npz", "not a zip at all, but long enough to look for a directory");
  CHECK_THROWS_WITH_AS((void)read_npz(dir / "x.npz"), doctest::Contains("not a zip archive"), format_error);
}

TEST_CASE("bad input: wrong shape or content in an HDF5 file") {
  CHECK_THROWS_WITH_AS((void)read_hdf5(fixture("io_bad_rank.hdf5")),
                       doctest::Contains("expected (N, D) with N, D >= 1"), format_error);
  CHECK_THROWS_WITH_AS((void)read_hdf5(fixture("io_bad_int.hdf5")), doctest::Contains("expected float32 or float64"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_hdf5(fixture("io_bad_nan.hdf5")), doctest::Contains("actions must be finite"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_hdf5(fixture("io_bad_no_data.hdf5")), doctest::Contains("group '/data' is missing"),
                       format_error);
  CHECK_THROWS_WITH_AS((void)read_hdf5(fixture("io_bad_not_hdf5.h5")),
                       doctest::Contains("not an HDF5 file (no HDF5 signature)"), format_error);
  // Truncating a good file: the reader refuses it instead of reading garbage.
  const scratch_dir dir("hdf5_cut");
  const std::string good = test::slurp(fixture("io_good.hdf5"));
  spit(dir / "cut.hdf5", good.substr(0, good.size() / 2));
  CHECK_THROWS_AS((void)read_hdf5(dir / "cut.hdf5"), format_error);
}
