// SPDX-License-Identifier: Apache-2.0
// A consumer of the installed or add_subdirectory'd acttok: fits FAST on a tiny dataset and round-trips a chunk.
#include <acttok/acttok.hpp>

#include <cstdio>

int main() {
  acttok::dataset<double> data;
  for (int e = 0; e < 4; ++e) {
    acttok::matrix_d ep(40, 2);
    for (int t = 0; t < 40; ++t) {
      ep(t, 0) = 0.1 * t + e;
      ep(t, 1) = (t / 10) % 2;
    }
    data.push_back(ep);
  }
  acttok::fast tok = acttok::make_fast({.horizon = 10, .vocab_size = 300});
  tok.fit(data);
  const auto chunk = tok.chunk(data[0]).front();
  const auto tokens = tok.encode(chunk);
  const acttok::matrix_d back = tok.decode(tokens);
  const double err = (back - chunk).cwiseAbs().maxCoeff();
  std::printf("consumer: %zu tokens, max error %.4f\n", tokens.size(), err);
  return err < 0.5 ? 0 : 1;
}
