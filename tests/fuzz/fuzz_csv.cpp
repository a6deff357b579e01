// SPDX-License-Identifier: Apache-2.0
// acttok fuzz target: the episode CSV reader (read_csv, and read_dataset by extension) on arbitrary bytes.
// Input: the file's bytes. Reading may fail only with format_error. What reads must be finite, rectangular, and
// survive write_csv → read_csv bit for bit.
#include <sstream>

#include "acttok/io/csv.hpp"
#include "acttok/io/reader.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace acttok;
  using namespace acttok::fuzz;
  const std::filesystem::path file = scratch_file("actions.csv");
  write_bytes(file, std::string_view(reinterpret_cast<const char*>(data), size));
  labeled_dataset d;
  try {
    d = read_dataset(file);
  } catch (const format_error& e) {
    require_reason(e.what(), "read_csv");
    return 0;
  }
  require(!d.episodes.empty(), "read_csv", "no episodes and no error");
  for (const auto& ep : d.episodes) {
    require(ep.rows() >= 1 && ep.cols() == static_cast<acttok::index>(d.columns.size()), "read_csv", "ragged result");
    require(ep.allFinite(), "read_csv", "non-finite value accepted");
  }
  std::ostringstream text;
  write_csv(text, d);
  const std::filesystem::path again = scratch_file("again.csv");
  write_bytes(again, text.str());
  const labeled_dataset e = read_csv(again);
  require(e.columns == d.columns && e.episodes.size() == d.episodes.size(), "write_csv", "round trip changed shape");
  for (std::size_t i = 0; i < d.episodes.size(); ++i)
    require(same_bits(d.episodes[i], e.episodes[i]), "write_csv", "round trip changed values");
  return 0;
}
