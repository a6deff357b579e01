// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: the NumPy readers (.npy and .npz through read_dataset) on arbitrary bytes: headers, dtypes,
// shapes, truncation, zip directories, CRCs.
// Input: one byte (bit 0: .npz instead of .npy), then the file's bytes. Reading may fail only with format_error;
// what reads is finite and rectangular with one D.
#include "acttok/io/reader.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok;
  using namespace acttok::fuzz;
  byte_reader in(data, size);
  const bool npz = (in.u8() & 1U) != 0;
  const std::filesystem::path file = scratch_file(npz ? "actions.npz" : "actions.npy");
  write_bytes(file, in.rest());
  try {
    const labeled_dataset d = read_dataset(file);
    require(!d.episodes.empty(), "read_npy", "no episodes and no error");
    for (const auto& ep : d.episodes) {
      require(ep.rows() >= 1 && ep.cols() >= 1 && ep.cols() == static_cast<acttok::index>(d.columns.size()), "read_npy",
              "bad shape accepted");
      require(ep.allFinite(), "read_npy", "non-finite value accepted");
    }
  } catch (const format_error& e) {
    require_reason(e.what(), npz ? "read_npz" : "read_npy");
  }
  return 0;
}
