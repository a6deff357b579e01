// SPDX-License-Identifier: Apache-2.0
#include <doctest/doctest.h>

#include "acttok/chunk/fixed.hpp"

using acttok::fixed_chunker;
using acttok::window;

TEST_CASE("fixed chunker covers every row and pads at most one window") {
  CHECK(fixed_chunker(10, 10).windows(25) == std::vector<window>{{0, 10}, {10, 10}, {20, 10}});
  CHECK(fixed_chunker(10, 1).windows(12) == std::vector<window>{{0, 10}, {1, 10}, {2, 10}});
  CHECK(fixed_chunker(10, 4).windows(5) == std::vector<window>{{0, 10}});
  CHECK(fixed_chunker(3, 5).windows(11) == std::vector<window>{{0, 3}, {5, 3}, {10, 3}});
  CHECK(fixed_chunker(1, 1).windows(1) == std::vector<window>{{0, 1}});
}

TEST_CASE("extract_window repeats the last action past the end") {
  acttok::matrix_d ep(3, 2);
  ep << 1, 2, 3, 4, 5, 6;
  const acttok::matrix_d w = acttok::extract_window<double>(ep, {1, 4});
  acttok::matrix_d want(4, 2);
  want << 3, 4, 5, 6, 5, 6, 5, 6;
  CHECK(w == want);
  CHECK_THROWS_WITH_AS((void)acttok::extract_window<double>(ep, {3, 2}),
                       "extract_window: window [3, +2) does not start inside an episode of 3 steps",
                       acttok::invalid_input);
}

TEST_CASE("fixed chunker errors and files") {
  CHECK_THROWS_WITH_AS(fixed_chunker(0, 1), "fixed_chunker: horizon is 0, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS(fixed_chunker(5, 0), "fixed_chunker: stride is 0, expected at least 1", acttok::invalid_input);
  CHECK_THROWS_WITH_AS((void)fixed_chunker(5, 1).windows(0),
                       "fixed_chunker::windows: episode has 0 steps, expected at least 1", acttok::invalid_input);
  const auto back = fixed_chunker::from_json(fixed_chunker(7, 3).to_json());
  CHECK(back.horizon() == 7);
  CHECK(back.stride() == 3);
}
