// SPDX-License-Identifier: Apache-2.0
// Test support for the bad-input table: small fitted tokenizers of every paradigm (scratch files: support/files.hpp).
#pragma once

#include <string>

#include "../support/data.hpp"
#include "../support/files.hpp"
#include "../support/walks.hpp"
#include "acttok/any_tokenizer.hpp"
#include "acttok/codec/hf_bpe.hpp"
#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"

namespace acttok::test {

/// D = 3 training data shared by the tests.
inline const dataset<double>& training() {
  static const auto data = walks(6, 50, 3, 21);
  return data;
}

template <class Tok>
Tok fit_on_training(Tok t) {
  t.fit(training(), {.threads = 1});
  return t;
}

inline const fast& fitted_fast() {
  static const fast t = fit_on_training(make_fast({.horizon = 8, .stride = 2, .vocab_size = 200}));
  return t;
}
inline const fast_hf& fitted_fast_hf() {
  static const fast_hf t = fit_on_training(make_fast_hf({.horizon = 8, .stride = 2, .vocab_size = 200}));
  return t;
}
inline const vq& fitted_vq() {
  static const vq t = fit_on_training(make_vq({.horizon = 4, .stride = 2, .layers = 3, .codes = 16}));
  return t;
}
inline const binning& fitted_binning() {
  static const binning t = fit_on_training(make_binning({.horizon = 2}));
  return t;
}
inline const bspline_tokenizer& fitted_bspline() {
  static const bspline_tokenizer t = fit_on_training(make_bspline({.horizon = 10, .bins = 64}));
  return t;
}
inline const fourier_flow& fitted_fourier_flow() {
  static const fourier_flow t = fit_on_training(make_fourier_flow({.horizon = 8}));
  return t;
}

/// The first training chunk of a tokenizer's own horizon.
template <class Tok>
matrix_d first_chunk(const Tok& t) {
  return t.chunk(training()[0]).front();
}

}  // namespace acttok::test
