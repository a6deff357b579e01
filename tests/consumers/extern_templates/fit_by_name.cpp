// SPDX-License-Identifier: Apache-2.0
// A second translation unit using the run-time registry without compiling it.
#include <acttok/any_tokenizer.hpp>  // not the umbrella: this header alone declares the registry extern

#include <cstddef>

std::size_t fitted_vocabulary(const char* paradigm, const acttok::dataset<double>& data) {
  acttok::any_tokenizer tok = acttok::any_tokenizer::make(paradigm, {{"vocab_size", 300}});
  tok.fit(data);
  return static_cast<std::size_t>(tok.vocab_size());
}
