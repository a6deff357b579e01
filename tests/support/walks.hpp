// SPDX-License-Identifier: Apache-2.0
// Test support: deterministic random-walk demonstrations, the smooth-with-noise shape of robot actions.
#pragma once

#include "acttok/core/types.hpp"

#include <random>

namespace acttok::test {

/// `episodes` random walks of `steps` × `dims`: Gaussian increments of σ = `step`, starting points of σ = 10·step.
inline dataset<double> walks(int episodes, int steps, int dims, unsigned seed, double step = 0.05) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, step);
  dataset<double> data;
  for (int e = 0; e < episodes; ++e) {
    matrix_d ep(steps, dims);
    for (int d = 0; d < dims; ++d) ep(0, d) = n(rng) * 10;
    for (int t = 1; t < steps; ++t)
      for (int d = 0; d < dims; ++d) ep(t, d) = ep(t - 1, d) + n(rng);
    data.push_back(ep);
  }
  return data;
}

}  // namespace acttok::test
