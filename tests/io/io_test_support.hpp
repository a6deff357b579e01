// SPDX-License-Identifier: Apache-2.0
// Test support for the io tests: the formula the fixture generator used (file helpers: support/files.hpp).
#pragma once

#include "../support/data.hpp"
#include "../support/files.hpp"

namespace acttok::test {

/// value(e, t, d) of tests/fixtures/generate_io_fixtures.py, evaluated in the same order (so in the same bits).
inline double fixture_value(int e, int t, int d) { return (e + 1) * 0.5 + t * 0.25 - d * 0.125 + (t * t) * 1e-3; }

}  // namespace acttok::test
