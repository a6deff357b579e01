// SPDX-License-Identifier: Apache-2.0
// acttok: the opt-in explicit-instantiation mode, for programs where many translation units include acttok.
#pragma once

#include "acttok/any_tokenizer.hpp"  // declares the registry extern under ACTTOK_EXTERN_TEMPLATES

/// Header-only by default: each translation unit compiles what it uses. A program with many translation units that
/// pick paradigms at run time can compile the built-in paradigms once instead:
///   1. define ACTTOK_EXTERN_TEMPLATES for every translation unit of the program (CMake:
///      `target_compile_definitions(app PRIVATE ACTTOK_EXTERN_TEMPLATES)`); they then declare the run-time registry
///      `extern template` and leave every paradigm behind any_tokenizer (make, load, names) uncompiled;
///   2. write `ACTTOK_INSTANTIATE_PARADIGMS()` at global scope in one .cpp file of the program, which compiles them
///      there.
/// Forgetting step 2 is a link error naming acttok::any_tokenizer::paradigms, not a silent fallback.
#define ACTTOK_INSTANTIATE_PARADIGMS()                                    \
  template std::vector<acttok::any_tokenizer::paradigm_entry>             \
  acttok::any_tokenizer::paradigms<acttok::builtin_paradigms>();          \
  static_assert(true, "ACTTOK_INSTANTIATE_PARADIGMS() takes a semicolon")
