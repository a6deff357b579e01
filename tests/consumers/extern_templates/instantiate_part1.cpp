// SPDX-License-Identifier: Apache-2.0
// The second part of the built-in paradigms (instantiate.cpp has the first).
#include <acttok/extern_templates.hpp>

ACTTOK_INSTANTIATE_PARADIGMS_PART(1, 2);
