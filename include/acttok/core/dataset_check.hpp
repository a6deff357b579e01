// SPDX-License-Identifier: Apache-2.0
// acttok: the check of a raw dataset before anything is fitted on it (non-empty, one D, finite).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <cstddef>
#include <string_view>

namespace acttok::detail {

/// Checks a dataset before fitting: non-empty, every episode non-empty with the same D, all values finite.
/// @returns D
template <class = void>
inline index check_dataset(const dataset<double>& data, std::string_view where) {
  if (data.empty()) raise<invalid_input>(where, ": the dataset has no episodes, expected at least 1");
  const index d = data.front().cols();
  for (std::size_t e = 0; e < data.size(); ++e) {
    const auto& ep = data[e];
    if (ep.rows() == 0) raise<invalid_input>(where, ": episode ", e, " has 0 steps, expected at least 1");
    if (ep.cols() != d || d == 0)
      raise<invalid_input>(where, ": episode ", e, " has ", ep.cols(), " dimensions, expected ", d,
                           " (the first episode's, at least 1)");
    if (const auto at = first_non_finite(ep))
      raise<invalid_input>(where, ": episode ", e, " step ", at->first, " dim ", at->second, " is ",
                           ep(at->first, at->second), ", expected a finite value");
  }
  return d;
}

}  // namespace acttok::detail
