// SPDX-License-Identifier: Apache-2.0
// Compile cost of a program that fits, encodes and decodes with one paradigm (FAST), through the umbrella header.
#include <acttok/acttok.hpp>

int main() {
  const acttok::dataset<double> demos = acttok::generate_synthetic().episodes;
  acttok::fast tok = acttok::make_fast({.horizon = 10, .vocab_size = 256});
  tok.fit(demos);
  const acttok::matrix_d chunk = demos[0].topRows(10);
  const acttok::matrix_d back = tok.decode(tok.encode(chunk));
  return back.rows() == 10 ? 0 : 1;
}
