// SPDX-License-Identifier: Apache-2.0
// A translation unit using the built-in paradigms' tokenizer classes directly (acttok::fast and the others, not by
// name): in the explicit-instantiation mode their members are compiled by the instantiating parts, not here. It
// includes the registry's list only (not any_tokenizer.hpp): the aliases' own headers declare the classes extern.
// It fits each one (fit is what the check in build_consumer.cmake looks for; main.cpp round-trips them by name).
#include <acttok/registry/paradigm_list.hpp>

namespace {

template <class P>
bool fits(const acttok::dataset<double>& data) {
  typename P::tokenizer_type tok = P::make(typename P::options_type{});
  tok.fit(data);
  return tok.fitted();
}

template <class... P>
int fitted_directly(acttok::paradigm_list<P...>, const acttok::dataset<double>& data) {
  return (0 + ... + (fits<P>(data) ? 1 : 0));
}

}  // namespace

int paradigms_fitted_directly(const acttok::dataset<double>& data) {
  return fitted_directly(acttok::builtin_paradigms{}, data);
}
