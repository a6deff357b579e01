// SPDX-License-Identifier: Apache-2.0
// acttok tool: the command line (CLI11) and its one error policy: one line on stderr, exit 1 for bad input, 2 for
// usage errors, never a stack trace or abort.
#include "commands.hpp"
#include "compare.hpp"
#include "usage.hpp"

#if __has_include("cmd_stable_fast_study.hpp")
#include "cmd_stable_fast_study.hpp"
#define ACTTOK_TOOL_HAS_STUDY 1
#endif

#include <acttok/core/error.hpp>

#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>
#include <new>
#include <string>

namespace {

/// Messages are one line so scripts can grep them and terminals show them whole.
std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"acttok: robot action tokenizers. Compare paradigms on a dataset, fit, encode, decode.\n"
               "Start with `acttok compare` (built-in synthetic demonstrations) or `acttok compare --data FILE`."};
  app.require_subcommand(1);
  app.fallthrough(false);
  acttok::tool::add_compare_command(app);
  acttok::tool::add_fit_command(app);
  acttok::tool::add_encode_command(app);
  acttok::tool::add_decode_command(app);
  acttok::tool::add_stats_command(app);
  acttok::tool::add_hf_commands(app);
#ifdef ACTTOK_TOOL_HAS_STUDY
  add_stable_fast_study_command(app);
#endif
  try {
    app.parse(argc, argv);  // subcommands run in their callbacks, inside parse
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "acttok: " << one_line(e.what()) << " (see acttok --help)\n";
    return 2;
  } catch (const acttok::tool::usage_error& e) {
    std::cerr << "acttok: " << one_line(e.what()) << " (see acttok --help)\n";
    return 2;
  } catch (const acttok::error& e) {
    std::cerr << "acttok: error: " << one_line(e.what()) << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    // The library names what it was building where it can; name the command's inputs for the rest.
    std::string command;
    for (int i = 1; i < argc; ++i) command += std::string(i > 1 ? " " : "") + argv[i];
    std::cerr << "acttok: error: out of memory running `acttok " << one_line(command) << "`\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "acttok: error: " << one_line(e.what()) << "\n";
    return 1;
  }
  return 0;
}
