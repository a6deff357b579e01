// SPDX-License-Identifier: Apache-2.0
// The extension module uses acttok's explicit-instantiation mode (ACTTOK_EXTERN_TEMPLATES, set in
// python/CMakeLists.txt): the paradigms behind any_tokenizer and the built-in tokenizer classes are compiled here
// once, not by each source that makes, loads or unpickles a tokenizer by name.
#include <acttok/extern_templates.hpp>

ACTTOK_INSTANTIATE_PARADIGMS();
