// SPDX-License-Identifier: Apache-2.0
// Tests of read_hdf5's child process: files that crash libhdf5 become format_errors, and the isolated read gives
// exactly what the in-process read gives.
#include "acttok/io/hdf5.hpp"

#include <doctest/doctest.h>

#include "io_test_support.hpp"

#include <chrono>
#include <csignal>
#include <filesystem>
#include <thread>

using acttok::test::fixture;

namespace {

std::filesystem::path crash_dir() {
  return std::filesystem::path(ACTTOK_FIXTURE_DIR) / ".." / "fuzz" / "libhdf5_crashes";
}

}  // namespace

TEST_CASE("read_hdf5 turns every file that crashes libhdf5 (tests/fuzz/libhdf5_crashes) into a format_error") {
  // The files were found crashing Debian's libhdf5 1.10.8; another version may refuse them without crashing.
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  const bool crashing_version = major == 1 && minor == 10 && release <= 8;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(crash_dir())) {
    const std::string name = entry.path().string();
    CAPTURE(name);
    ++files;
    // In process each crashes libhdf5 1.10.8; isolated, the crash is the child's, named with its signal.
    const std::string expected = "acttok::read_hdf5: " + name + ": " +
                                 (crashing_version ? "the HDF5 library crashed reading the file (signal " : "");
    CHECK_THROWS_WITH_AS((void)acttok::read_hdf5(entry.path()), doctest::Contains(expected.c_str()),
                         acttok::format_error);
  }
  CHECK(files >= 1);
}

TEST_CASE("read_hdf5 in the child and in process read the same arrays and give the same errors") {
  using opts = acttok::hdf5_read_options;
  const auto isolated = acttok::read_hdf5(fixture("io_good.hdf5"));
  const auto direct = acttok::read_hdf5(fixture("io_good.hdf5"), {.mode = opts::isolation::in_process});
  CHECK(isolated.name == direct.name);
  CHECK(isolated.columns == direct.columns);
  REQUIRE(isolated.episodes.size() == direct.episodes.size());
  for (std::size_t i = 0; i < direct.episodes.size(); ++i) CHECK(isolated.episodes[i] == direct.episodes[i]);
  const auto bad = fixture("io_bad_dims.hdf5");
  std::string in_child, in_process;
  try {
    (void)acttok::read_hdf5(bad);
  } catch (const acttok::format_error& e) {
    in_child = e.what();
  }
  try {
    (void)acttok::read_hdf5_in_process(bad);
  } catch (const acttok::format_error& e) {
    in_process = e.what();
  }
  CHECK_FALSE(in_child.empty());
  CHECK(in_child == in_process);
}

#ifdef ACTTOK_HAS_FORK
TEST_CASE("read_in_child names the signal that killed the child, stops a child past its time, passes errors on") {
  using acttok::detail::read_in_child;
  using namespace std::chrono_literals;
  CHECK_THROWS_WITH_AS((void)read_in_child("where", "f.hdf5", "HDF5", 10s,
                                           []() -> acttok::labeled_dataset {
                                             std::raise(SIGSEGV);
                                             return {};
                                           }),
                       doctest::Contains("where: f.hdf5: the HDF5 library crashed reading the file (signal 11, "),
                       acttok::format_error);
  CHECK_THROWS_WITH_AS((void)read_in_child("where", "f.hdf5", "HDF5", 10s,
                                           []() -> acttok::labeled_dataset {
                                             std::abort();
                                           }),
                       doctest::Contains("(signal 6, "), acttok::format_error);
  CHECK_THROWS_WITH_AS((void)read_in_child("where", "f.hdf5", "HDF5", 200ms,
                                           [] {
                                             std::this_thread::sleep_for(30s);
                                             return acttok::labeled_dataset{};
                                           }),
                       doctest::Contains("where: f.hdf5: reading did not finish within 200 ms and was stopped"),
                       acttok::format_error);
  CHECK_THROWS_WITH_AS((void)read_in_child("where", "f.hdf5", "HDF5", 10s,
                                           []() -> acttok::labeled_dataset {
                                             acttok::detail::raise<acttok::format_error>("inner: bad layout");
                                           }),
                       doctest::Contains("inner: bad layout"), acttok::format_error);
  // A large answer crosses the pipe intact (the parent drains it while the child writes).
  const auto big = read_in_child("where", "f.hdf5", "HDF5", 10s, [] {
    acttok::labeled_dataset d;
    d.name = "big";
    d.columns = {"a0", "a1"};
    d.episodes.push_back(acttok::matrix_d::Constant(200000, 2, 0.25));
    return d;
  });
  CHECK(big.name == "big");
  REQUIRE(big.episodes.size() == 1);
  CHECK(big.episodes[0] == acttok::matrix_d::Constant(200000, 2, 0.25));
}
#endif
