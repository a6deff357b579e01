// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok compare` — every paradigm fitted on the same data, measured on the same held-out chunks.
#pragma once

#include <acttok/compare/report.hpp>

#include <CLI/CLI.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace acttok::tool {

/// Registers `acttok compare` on `app`.
void add_compare_command(CLI::App& app);

/// Writes token_lengths.svg, complexity.svg and trajectories.svg into `dir` (created if missing); returns the
/// paths written. @throws acttok::error naming a file that cannot be written
std::vector<std::string> write_compare_plots(const std::string& dir, const dataset_report& data,
                                             const std::vector<paradigm_report>& results);

}  // namespace acttok::tool
