// SPDX-License-Identifier: Apache-2.0
// A consumer in the explicit-instantiation mode: every paradigm by name, from translation units that do not
// compile them.
#include <acttok/acttok.hpp>

#include <cstddef>
#include <cstdio>

std::size_t fitted_vocabulary(const char* paradigm, const acttok::dataset<double>& data);
int paradigms_fitted_directly(const acttok::dataset<double>& data);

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
  for (const auto& name : acttok::any_tokenizer::names()) {
    acttok::any_tokenizer tok = acttok::any_tokenizer::make(name);
    tok.fit(data);
    const auto chunk = tok.chunk(data[0]).front();
    const double err = (tok.decode(tok.encode(chunk)) - chunk).cwiseAbs().maxCoeff();
    std::printf("consumer: %s max error %.4f\n", name.c_str(), err);
    if (!(err < 1.0)) return 1;
  }
  const std::size_t vocabulary = fitted_vocabulary("fast", data);  // BPE stops early on so little data
  std::printf("consumer: fast fitted by the other translation unit, vocabulary %zu\n", vocabulary);
  const int fitted = paradigms_fitted_directly(data);
  const auto paradigms = static_cast<int>(acttok::any_tokenizer::names().size());
  std::printf("consumer: %d of %d paradigms fitted through their classes directly\n", fitted, paradigms);
  return vocabulary > 0 && vocabulary <= 300 && fitted == paradigms ? 0 : 1;
}
