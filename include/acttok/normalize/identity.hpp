// SPDX-License-Identifier: Apache-2.0
// acttok: the identity normalizer (data already normalized, e.g. an imported Hugging Face FAST tokenizer).
#pragma once

#include "acttok/normalize/concepts.hpp"
#include "acttok/normalize/detail/affine.hpp"

namespace acttok {

namespace policy {
/// Leaves actions as they are. Fitting only records D (0 accepts any D until fitted).
template <class = void>
class identity_normalizer {
 public:
  static constexpr std::string_view kind = "identity";

  void fit(const dataset<double>& data) { dims_ = detail::check_dataset(data, "identity_normalizer::fit"); }
  [[nodiscard]] matrix_f normalize(const Eigen::Ref<const matrix_f>& x) const { return x; }
  [[nodiscard]] matrix_d normalize(const Eigen::Ref<const matrix_d>& x) const { return x; }
  [[nodiscard]] matrix_d denormalize(const Eigen::Ref<const matrix_d>& y) const { return y; }
  [[nodiscard]] index dims() const noexcept { return dims_; }

  [[nodiscard]] json to_json() const { return {{"kind", kind}, {"dims", dims_}}; }
  [[nodiscard]] static identity_normalizer from_json(const json& j) {
    identity_normalizer n;
    n.dims_ = detail::get_field<index>(j, "identity_normalizer::from_json", "dims");
    if (n.dims_ < 0) detail::raise<format_error>("identity_normalizer::from_json: field 'dims' is ", n.dims_, " < 0");
    return n;
  }

 private:
  index dims_ = 0;
};
}  // namespace policy
using identity_normalizer = policy::identity_normalizer<>;

static_assert(Normalizer<identity_normalizer>);

}  // namespace acttok
