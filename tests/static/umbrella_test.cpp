// SPDX-License-Identifier: Apache-2.0
// The umbrella header lists every public header (so `#include <acttok/acttok.hpp>` is the whole library).
#include <doctest/doctest.h>

#include "acttok/acttok.hpp"

#include <filesystem>
#include <fstream>
#include <string>

TEST_CASE("acttok.hpp includes every public header except the optional HDF5 reader and the tool's rendering") {
  const std::filesystem::path include_dir = std::filesystem::path(ACTTOK_FIXTURE_DIR) / ".." / ".." / "include";
  std::ifstream in(include_dir / "acttok" / "acttok.hpp");
  REQUIRE(in.good());
  const std::string umbrella((std::istreambuf_iterator<char>(in)), {});
  int headers = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(include_dir / "acttok")) {
    const auto rel = std::filesystem::relative(e.path(), include_dir).generic_string();
    if (e.path().extension() != ".hpp" || rel.find("/detail/") != std::string::npos) continue;
    if (rel.starts_with("acttok/report/")) continue;  // tables, SVG and progress bars of the acttok tool
    if (rel == "acttok/acttok.hpp" || rel == "acttok/io/hdf5.hpp" || rel == "acttok/codec/hf/unicode_tables.hpp")
      continue;
    CAPTURE(rel);
    CHECK(umbrella.find("#include \"" + rel + "\"") != std::string::npos);
    ++headers;
  }
  CHECK(headers > 30);
}
