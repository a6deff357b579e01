// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: the HDF5 reader (robomimic / LIBERO layout) on arbitrary bytes.
// Input: the file's bytes. read_hdf5 parses in a child process, so a crash inside the HDF5 C library (which is not
// instrumented and not hardened: tests/fuzz/libhdf5_crashes/) kills only the child and becomes a format_error;
// the fuzzer lives on. Reading may fail only with format_error; what reads is finite and rectangular. When the child
// survived, the same file is also read in process (the child's coverage is lost to libFuzzer; this run gives it
// back) and must give the same result.
#include "acttok/io/hdf5.hpp"
#include "fuzz_support.hpp"

#include <chrono>

// The HDF5 C library is a system library outside acttok: it leaks a few hundred bytes on some error paths of
// damaged files (HDF5 1.10), and asks malloc for absurd sizes read from damaged headers, which it handles when
// malloc returns null. Neither is acttok's to fix, so the sanitizers let the library have both; acttok's own
// allocations still fail loudly (a null from operator new is std::bad_alloc, which is a finding here).
extern "C" const char* __asan_default_options() { return "allocator_may_return_null=1"; }
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5_serial.so\n"; }

namespace {

// What one read gave: the arrays, or the error message.
struct outcome {
  bool ok = false;
  std::string error;
  acttok::labeled_dataset data;
};

template <class Read>
outcome attempt(Read read) {
  outcome o;
  try {
    o.data = read();
    o.ok = true;
  } catch (const acttok::format_error& e) {
    o.error = e.what();
  }
  return o;
}

void check_dataset(const acttok::labeled_dataset& d) {
  using acttok::fuzz::require;
  require(!d.episodes.empty(), "read_hdf5", "no episodes and no error");
  for (const auto& ep : d.episodes) {
    require(ep.rows() >= 1 && ep.cols() == static_cast<acttok::index>(d.columns.size()), "read_hdf5", "bad shape");
    require(ep.allFinite(), "read_hdf5", "non-finite value accepted");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok;
  using namespace acttok::fuzz;
  // A fresh name per input, removed afterwards: HDF5 recognises a file it still holds open by its inode, so
  // rewriting one path in place could hand the next input the previous file's cached metadata.
  static unsigned long serial = 0;
  const std::filesystem::path file = scratch_file("actions_" + std::to_string(serial++) + ".hdf5");
  write_bytes(file, std::string_view(reinterpret_cast<const char*>(data), size));
  hdf5_read_options isolated;
  isolated.timeout = std::chrono::seconds(5);  // below libFuzzer's -timeout, so a looping libhdf5 is a format_error
  const outcome child = attempt([&] { return read_hdf5(file, isolated); });
  if (child.ok) {
    check_dataset(child.data);
  } else {
    require_reason(child.error, "read_hdf5");
    // The child is instrumented too: a sanitizer report or a broken invariant there ends it with an exit status,
    // not with an answer, and is a finding in acttok's code (libhdf5's own crashes are signals).
    require(child.error.find("exited with status") == std::string::npos, "read_hdf5", child.error);
  }
  const bool library_crashed = child.error.find("library crashed") != std::string::npos ||
                               child.error.find("did not finish within") != std::string::npos;
  if (!library_crashed) {
    const outcome direct = attempt([&] { return read_hdf5_in_process(file); });
    require(direct.ok == child.ok && direct.error == child.error, "read_hdf5",
            "the isolated and the in-process read differ: '" + child.error + "' vs '" + direct.error + "'");
    if (direct.ok) {
      require(direct.data.columns == child.data.columns && direct.data.episodes.size() == child.data.episodes.size(),
              "read_hdf5", "the isolated read returned other arrays");
      for (std::size_t i = 0; i < direct.data.episodes.size(); ++i)
        require(direct.data.episodes[i] == child.data.episodes[i], "read_hdf5", "the isolated read changed a value");
    }
    // Whatever happened, the reader closed everything it opened (a file left open leaks a descriptor per call).
    const ssize_t open_objects = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
    require(open_objects == 0, "read_hdf5", "left " + std::to_string(open_objects) + " HDF5 objects open");
  }
  std::filesystem::remove(file);
  return 0;
}
