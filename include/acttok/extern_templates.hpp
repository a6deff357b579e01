// SPDX-License-Identifier: Apache-2.0
// acttok: the opt-in explicit-instantiation mode, for programs where many translation units include acttok.
#pragma once

#include "acttok/any_tokenizer.hpp"  // declares the registry extern under ACTTOK_EXTERN_TEMPLATES

/// Header-only by default: each translation unit compiles what it uses. A program with many translation units that
/// pick paradigms at run time, or use the same built-in paradigms, can compile the built-in paradigms once instead:
///   1. define ACTTOK_EXTERN_TEMPLATES for every translation unit of the program (CMake:
///      `target_compile_definitions(app PRIVATE ACTTOK_EXTERN_TEMPLATES)`); they then declare the run-time registry,
///      each built-in paradigm behind it and each built-in paradigm's tokenizer class (acttok::fast, …)
///      `extern template` and leave them uncompiled (the members the compiler inlines excepted);
///   2. write `ACTTOK_INSTANTIATE_PARADIGMS()` at global scope in one .cpp file of the program, which compiles them
///      there; or, to spread that compile over several cores, `ACTTOK_INSTANTIATE_PARADIGMS_PART(k, n)` in n .cpp
///      files, k = 0, 1, …, n − 1 (part k compiles the paradigms at positions k, k + n, … of builtin_paradigms, and
///      part 0 the registry too).
/// Forgetting step 2 (or a part) is a link error naming acttok::any_tokenizer::paradigms,
/// acttok::detail::entry_of<the paradigm> or a member of its tokenizer, not a silent fallback.
#define ACTTOK_INSTANTIATE_PARADIGMS() ACTTOK_INSTANTIATE_PARADIGMS_PART(0, 1)

#define ACTTOK_INSTANTIATE_PARADIGMS_PART(part, parts)                                                                 \
  static_assert(0 <= (part) && (part) < (parts), "ACTTOK_INSTANTIATE_PARADIGMS_PART(k, n) needs 0 <= k < n");          \
  template std::vector<acttok::any_tokenizer::paradigm_entry>                                                          \
  acttok::any_tokenizer::paradigms<acttok::detail::registry_in_part<(part)>>();                                        \
  ACTTOK_BUILTIN_PARADIGMS(ACTTOK_DETAIL_INSTANTIATE_ENTRY, (part), (parts))                                           \
  static_assert(true, "ACTTOK_INSTANTIATE_PARADIGMS_PART() takes a semicolon")

#define ACTTOK_DETAIL_INSTANTIATE_ENTRY(P, part, parts)                                                                \
  template acttok::any_tokenizer::paradigm_entry                                                                       \
  acttok::detail::entry_of<acttok::detail::in_part<acttok::P, part, parts>>();                                         \
  template class ACTTOK_DETAIL_TOKENIZER_CLASS(acttok::P::tokenizer_type,                                             \
                                               acttok::detail::tokenizer_tag_in_part<acttok::P, part, parts>);
