// SPDX-License-Identifier: Apache-2.0
// The project's programs (test areas, fuzz targets, the tool and studies, the Python module) use acttok's
// explicit-instantiation mode (ACTTOK_EXTERN_TEMPLATES): the paradigms behind any_tokenizer and the built-in
// tokenizer classes (acttok::fast, …) are compiled here once, instead of by every program or source that makes,
// loads or uses one. Compiled once per part (acttok_registry_instance in CMakeLists.txt at the top), each part a
// static library member, so a program links only the parts it uses.
#include "acttok/extern_templates.hpp"

ACTTOK_INSTANTIATE_PARADIGMS_PART(ACTTOK_REGISTRY_PART, ACTTOK_REGISTRY_PARTS);
