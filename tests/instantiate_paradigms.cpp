// SPDX-License-Identifier: Apache-2.0
// The test and fuzz programs use acttok's explicit-instantiation mode (ACTTOK_EXTERN_TEMPLATES): the paradigms
// behind any_tokenizer and the built-in tokenizer classes (acttok::fast, …) are compiled here once, instead of by
// every test area or fuzz target that makes, loads or uses one. Compiled once per part (tests/CMakeLists.txt,
// acttok_registry_instance), each part a static library member, so a program links only the parts it uses.
#include "acttok/extern_templates.hpp"

ACTTOK_INSTANTIATE_PARADIGMS_PART(ACTTOK_REGISTRY_PART, ACTTOK_REGISTRY_PARTS);
