// SPDX-License-Identifier: Apache-2.0
// acttok: the identity transform (time-domain codes: binning, VQ).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/transform/concepts.hpp"

namespace acttok {

namespace policy {
/// Leaves a chunk in the time domain: coefficients are the actions themselves.
/// `inverse(x, n)` requires n == rows (there is no continuous curve to resample).
template <class = void>
class identity_transform {
 public:
  static constexpr std::string_view kind = "identity";

  [[nodiscard]] matrix_f forward(const Eigen::Ref<const matrix_f>& chunk) const { return chunk; }
  [[nodiscard]] matrix_d forward(const Eigen::Ref<const matrix_d>& chunk) const { return chunk; }
  /// @throws invalid_input if n differs from the number of rows
  [[nodiscard]] matrix_f inverse(const Eigen::Ref<const matrix_f>& x, index n) const { return check(x, n); }
  [[nodiscard]] matrix_d inverse(const Eigen::Ref<const matrix_d>& x, index n) const { return check(x, n); }
  [[nodiscard]] index rows_for(index n) const noexcept { return n; }
  [[nodiscard]] index natural_length(index rows) const noexcept { return rows; }

  [[nodiscard]] json to_json() const { return {{"kind", kind}}; }
  [[nodiscard]] static identity_transform from_json(const json&) { return {}; }

 private:
  template <class M>
  static M check(const M& x, index n) {
    if (n != x.rows())
      detail::raise<invalid_input>("identity_transform::inverse: output length ", n, " differs from the ", x.rows(),
                                   " rows of the code (the identity transform cannot resample)");
    return x;
  }
};
}  // namespace policy
using identity_transform = policy::identity_transform<>;

static_assert(Transform<identity_transform>);

}  // namespace acttok
