// SPDX-License-Identifier: Apache-2.0
// The one translation unit of the program that compiles the built-in paradigms.
#include <acttok/extern_templates.hpp>

ACTTOK_INSTANTIATE_PARADIGMS();
