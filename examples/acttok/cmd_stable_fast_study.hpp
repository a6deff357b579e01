// SPDX-License-Identifier: Apache-2.0
// acttok tool: `acttok stable-fast-study` — the Stable-FAST paper's tokenizer-level study on real datasets.
#pragma once

#include <CLI/CLI.hpp>

/// Registers `acttok stable-fast-study [--data FILE]... [--json FILE] [--stride S] [--vocab V]`: per dataset, FAST
/// (H = 10), Stable-FAST at the four complexity levels, and the FAST-C / FAST-L baselines of Appendix D, with
/// token-length and chunk-length mean and standard deviation, and the correlation between the non-zero coefficient
/// count and the BPE token count (the paper's Fig. 4). Prints a Markdown table; `--json` also writes the numbers.
void add_stable_fast_study_command(CLI::App& app);
