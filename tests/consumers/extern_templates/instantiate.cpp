// SPDX-License-Identifier: Apache-2.0
// The translation units of the program that compile the built-in paradigms, in two parts (this file and
// instantiate_part1.cpp), as a program spreads them over two cores.
#include <acttok/extern_templates.hpp>

ACTTOK_INSTANTIATE_PARADIGMS_PART(0, 2);
