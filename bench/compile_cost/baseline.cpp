// SPDX-License-Identifier: Apache-2.0
// Compile-cost baseline: the two libraries acttok is built on, included and unused.
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

int main() { return 0; }
