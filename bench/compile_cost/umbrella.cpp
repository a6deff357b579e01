// SPDX-License-Identifier: Apache-2.0
// Compile cost of including the umbrella header and using nothing.
#include <acttok/acttok.hpp>

int main() { return 0; }
