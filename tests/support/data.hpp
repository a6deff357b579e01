// SPDX-License-Identifier: Apache-2.0
// Test support: where the shared real datasets and the committed fixtures are.
#pragma once

#include "skip.hpp"

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace acttok::test {

/// Decorates a test case that reads the shared datasets: `TEST_CASE("..." * acttok::test::needs_shared_data)`.
/// ctest runs these cases as their own entry (`<area>.shared_data`), reported as skipped when a dataset is absent
/// (the case calls skip_missing_dataset; tests/CMakeLists.txt).
inline const doctest::test_suite needs_shared_data("shared_data");

/// The shared dataset directory (env ACTTOK_DATA_DIR overrides the configured ../shared/data), if it exists.
inline std::optional<std::filesystem::path> shared_data_dir() {
  const char* env = std::getenv("ACTTOK_DATA_DIR");
  std::filesystem::path dir = env != nullptr ? env : ACTTOK_SHARED_DATA_DIR;
  if (std::filesystem::is_directory(dir)) return dir;
  return std::nullopt;
}

/// `<shared>/<name>/actions.csv`, if present.
inline std::optional<std::filesystem::path> shared_dataset(const std::string& name) {
  auto dir = shared_data_dir();
  if (!dir) return std::nullopt;
  auto file = *dir / name / "actions.csv";
  if (std::filesystem::is_regular_file(file)) return file;
  return std::nullopt;
}

/// Reports a shared dataset as absent (skip: the run then exits as skipped unless a check failed).
inline void skip_missing_dataset(const std::string& name) {
  skip("shared dataset " + name + " is absent (set ACTTOK_DATA_DIR to the directory of the shared datasets)");
}

/// The four shared datasets, by folder name.
inline constexpr const char* shared_dataset_names[] = {"bridge_octo_debug", "pusht", "robosuite_panda_osc",
                                                       "unitree_g1_inspire_pick_bottle"};

/// A committed fixture file under tests/fixtures.
inline std::filesystem::path fixture(const std::string& name) { return std::filesystem::path(ACTTOK_FIXTURE_DIR) / name; }

}  // namespace acttok::test
