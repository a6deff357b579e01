// SPDX-License-Identifier: Apache-2.0
// Compile cost of the same FAST program as fast_round_trip.cpp, including only the headers it uses.
#include <acttok/data/synthetic.hpp>
#include <acttok/paradigms.hpp>

int main() {
  const acttok::dataset<double> demos = acttok::generate_synthetic().episodes;
  acttok::fast tok = acttok::make_fast({.horizon = 10, .vocab_size = 256});
  tok.fit(demos);
  const acttok::matrix_d chunk = demos[0].topRows(10);
  const acttok::matrix_d back = tok.decode(tok.encode(chunk));
  return back.rows() == 10 ? 0 : 1;
}
