// SPDX-License-Identifier: Apache-2.0
// acttok tool: registration of the subcommands other than compare (fit, encode, decode, stats, Hugging Face files).
#pragma once

#include <CLI/CLI.hpp>

namespace acttok::tool {

/// `acttok fit --paradigm P --data FILE --out PATH`: fit one paradigm and save it.
void add_fit_command(CLI::App& app);

/// `acttok encode --tokenizer PATH --data FILE --horizon H --stride S`: one JSON array per chunk per line.
void add_encode_command(CLI::App& app);

/// `acttok decode --tokenizer PATH [--horizon H]`: JSON arrays on stdin, CSV on stdout.
void add_decode_command(CLI::App& app);

/// `acttok stats [--data FILE]`: episodes, steps, dims, per-dimension ranges, A-VI / A-AI.
void add_stats_command(CLI::App& app);

/// `acttok export-hf --tokenizer PATH --out DIR` and `acttok import-hf DIR --out PATH`.
void add_hf_commands(CLI::App& app);

}  // namespace acttok::tool
