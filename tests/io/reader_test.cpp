// SPDX-License-Identifier: Apache-2.0
// Tests of acttok/io/reader.hpp: dispatch by extension.
#include "acttok/io/reader.hpp"

#include <doctest/doctest.h>

#include "io_test_support.hpp"

using acttok::test::fixture;

TEST_CASE("read_dataset picks the reader by extension, case-insensitively") {
  static_assert(acttok::reader_has_hdf5, "the io tests are built with ACTTOK_WITH_HDF5 (tests/io/CMakeLists.txt)");
  CHECK(acttok::read_dataset(fixture("io_good.csv")).episodes == acttok::read_csv(fixture("io_good.csv")).episodes);
  CHECK(acttok::read_dataset(fixture("io_good_f8.npy")).episodes ==
        acttok::read_npy(fixture("io_good_f8.npy")).episodes);
  CHECK(acttok::read_dataset(fixture("io_good_episodes.npz")).episodes.size() == 12);
  CHECK(acttok::read_dataset(fixture("io_good.hdf5")).episodes.size() == 4);

  acttok::test::scratch_dir dir("reader");
  std::filesystem::copy_file(fixture("io_good.hdf5"), dir.path / "demo.H5");
  std::filesystem::copy_file(fixture("io_good.csv"), dir.path / "ACTIONS.CSV");
  CHECK(acttok::read_dataset(dir.path / "demo.H5").episodes.size() == 4);
  CHECK(acttok::read_dataset(dir.path / "ACTIONS.CSV").episodes.size() == 3);
}

TEST_CASE("read_dataset refuses unknown extensions, listing the known ones") {
  CHECK_THROWS_WITH_AS((void)acttok::read_dataset(fixture("generate_io_fixtures.py")),
                       doctest::Contains("unknown extension '.py', expected .csv, .npy, .npz, .h5 or .hdf5"),
                       acttok::format_error);
  CHECK_THROWS_WITH_AS((void)acttok::read_dataset(fixture("io_no_extension")),
                       doctest::Contains("unknown extension ''"), acttok::format_error);
  // The chosen reader's own errors come through unchanged.
  CHECK_THROWS_WITH_AS((void)acttok::read_dataset(fixture("io_bad_deflate.npz")),
                       doctest::Contains("np.savez_compressed"), acttok::format_error);
}
