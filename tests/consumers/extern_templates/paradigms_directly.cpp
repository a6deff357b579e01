// SPDX-License-Identifier: Apache-2.0
// A translation unit using the built-in paradigms' tokenizer classes directly (acttok::fast and the others, not by
// name): in the explicit-instantiation mode their members are compiled by the instantiating parts, not here. It
// includes the registry's list only (not any_tokenizer.hpp): the aliases' own headers declare the classes extern.
#include <acttok/registry/paradigm_list.hpp>

#include <algorithm>

namespace {

template <class P>
double round_trip_error(const acttok::dataset<double>& data) {
  typename P::tokenizer_type tok = P::make(typename P::options_type{});
  tok.fit(data);
  const acttok::matrix_d chunk = tok.chunk(data[0]).front();
  return (tok.decode(tok.encode(chunk)) - chunk).cwiseAbs().maxCoeff();
}

template <class... P>
double worst_error(acttok::paradigm_list<P...>, const acttok::dataset<double>& data) {
  return std::max({round_trip_error<P>(data)...});
}

}  // namespace

double worst_direct_round_trip_error(const acttok::dataset<double>& data) {
  return worst_error(acttok::builtin_paradigms{}, data);
}
