// SPDX-License-Identifier: Apache-2.0
// acttok: the paradigm registry — the one list of the built-in paradigms that every front end iterates.
#pragma once

#include "acttok/hf.hpp"
#include "acttok/paradigms.hpp"

namespace acttok {

/// A compile-time list of paradigm descriptors. A descriptor P has `name` and `summary` (string_view constants),
/// `tokenizer_type` (the alias), `options_type` (its *_options struct), `static tokenizer_type make(const
/// options_type&)` and `template <class F> static void fields(options_type&, F&&)` calling F(name, member, doc) for
/// each option; optionally `static tokenizer_type load_directory(const std::filesystem::path&)`.
template <class... P>
struct paradigm_list {};

/// Every built-in paradigm, in the comparison tool's order, as an X-macro: `X(descriptor, args...)` for each one
/// (the descriptors of namespace acttok, unqualified). `builtin_paradigms` below is this list as a type, and the
/// explicit-instantiation mode (extern_templates.hpp) expands it to declare and instantiate each paradigm. Adding a
/// paradigm: its policy, its alias and descriptor (paradigms.hpp), and one entry here; any_tokenizer, the tool, the
/// Python package, the tests that mean "every paradigm", the fuzz targets and the benchmarks iterate this list.
#define ACTTOK_BUILTIN_PARADIGMS(X, ...)                                                                               \
  X(fast_paradigm, __VA_ARGS__) X(stable_fast_paradigm, __VA_ARGS__) X(token_targeted_paradigm, __VA_ARGS__)           \
  X(vq_paradigm, __VA_ARGS__) X(binning_paradigm, __VA_ARGS__) X(fourier_flow_paradigm, __VA_ARGS__)                   \
  X(bspline_paradigm, __VA_ARGS__) X(fast_hf_paradigm, __VA_ARGS__)

namespace detail {
template <class Void, class... P>
struct list_after_first {
  using type = paradigm_list<P...>;
};
}  // namespace detail

#define ACTTOK_DETAIL_LIST_ITEM(P, ...) , P
/// Every built-in paradigm (ACTTOK_BUILTIN_PARADIGMS) as a paradigm_list.
using builtin_paradigms = detail::list_after_first<void ACTTOK_BUILTIN_PARADIGMS(ACTTOK_DETAIL_LIST_ITEM, )>::type;
#undef ACTTOK_DETAIL_LIST_ITEM

}  // namespace acttok
