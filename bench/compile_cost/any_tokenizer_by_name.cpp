// SPDX-License-Identifier: Apache-2.0
// Compile cost of a program that picks the paradigm at run time (any_tokenizer: every paradigm is compiled in).
#include <acttok/acttok.hpp>

int main(int argc, char** argv) {
  const acttok::dataset<double> demos = acttok::generate_synthetic().episodes;
  acttok::any_tokenizer tok = acttok::any_tokenizer::make(argc > 1 ? argv[1] : "fast");
  tok.fit(demos);
  const acttok::matrix_d chunk = demos[0].topRows(10);
  return tok.decode(tok.encode(chunk)).rows() == 10 ? 0 : 1;
}
