// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: the HDF5 reader (robomimic / LIBERO layout) on arbitrary bytes.
// Input: the file's bytes. Reading may fail only with format_error; what reads is finite and rectangular.
// Note: the HDF5 C library itself is not instrumented; a crash inside it is still a finding (for the library, or
// for acttok if it must refuse such files before handing them over).
#include "acttok/io/hdf5.hpp"
#include "fuzz_support.hpp"

// The HDF5 C library is a system library outside acttok: it leaks a few hundred bytes on some error paths of
// damaged files (HDF5 1.10), and asks malloc for absurd sizes read from damaged headers, which it handles when
// malloc returns null. Neither is acttok's to fix, so the sanitizers let the library have both; acttok's own
// allocations still fail loudly (a null from operator new is std::bad_alloc, which is a finding here).
extern "C" const char* __asan_default_options() { return "allocator_may_return_null=1"; }
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5_serial.so\n"; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok;
  using namespace acttok::fuzz;
  // A fresh name per input, removed afterwards: HDF5 recognises a file it still holds open by its inode, so
  // rewriting one path in place could hand the next input the previous file's cached metadata.
  static unsigned long serial = 0;
  const std::filesystem::path file = scratch_file("actions_" + std::to_string(serial++) + ".hdf5");
  write_bytes(file, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const labeled_dataset d = read_hdf5(file);
    require(!d.episodes.empty(), "read_hdf5", "no episodes and no error");
    for (const auto& ep : d.episodes) {
      require(ep.rows() >= 1 && ep.cols() == static_cast<acttok::index>(d.columns.size()), "read_hdf5", "bad shape");
      require(ep.allFinite(), "read_hdf5", "non-finite value accepted");
    }
  } catch (const format_error& e) {
    require_reason(e.what(), "read_hdf5");
  }
  // Whatever happened, the reader closed everything it opened (a file left open leaks a descriptor per call).
  const ssize_t open_objects = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  require(open_objects == 0, "read_hdf5", "left " + std::to_string(open_objects) + " HDF5 objects open");
  std::filesystem::remove(file);
  return 0;
}
