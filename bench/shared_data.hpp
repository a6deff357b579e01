// SPDX-License-Identifier: Apache-2.0
// acttok benchmarks: where the shared real datasets are (ACTTOK_DATA_DIR, else the build's default beside the tree).
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace acttok::bench {

/// The shared datasets' names, in the order the real-data benchmarks report them.
inline const char* const shared_datasets[] = {"bridge_octo_debug", "pusht", "robosuite_panda_osc",
                                              "unitree_g1_inspire_pick_bottle"};

/// `<dir>/<name>/actions.csv`, dir being ACTTOK_DATA_DIR when set (as for the tests), else ACTTOK_SHARED_DATA_DIR.
[[nodiscard]] inline std::filesystem::path shared_dataset_file(const std::string& name) {
  const char* dir = std::getenv("ACTTOK_DATA_DIR");
  return std::filesystem::path(dir != nullptr && *dir != '\0' ? dir : ACTTOK_SHARED_DATA_DIR) / name / "actions.csv";
}

}  // namespace acttok::bench
