// SPDX-License-Identifier: Apache-2.0
// acttok: per-dimension mean/std normalizer (lerobot's MEAN_STD).
#pragma once

#include "acttok/normalize/concepts.hpp"
#include "acttok/normalize/detail/affine.hpp"

#include <cmath>
#include <vector>

namespace acttok {

namespace policy {
/// x' = (x − μ) / σ per dimension, μ and σ (population) over every step of the dataset. A constant dimension
/// (σ == 0) uses σ = 1, so it maps to 0 and stays invertible.
template <class = void>
class mean_std_normalizer {
 public:
  static constexpr std::string_view kind = "mean_std";

  /// @throws invalid_input on an empty dataset, empty episodes, mismatched D or non-finite values
  void fit(const dataset<double>& data) {
    const index d = detail::check_dataset(data, "mean_std_normalizer::fit");
    const auto du = static_cast<std::size_t>(d);
    mean_.assign(du, 0.0);
    std_.assign(du, 0.0);
    double n = 0;
    for (const auto& ep : data) n += static_cast<double>(ep.rows());
    for (std::size_t c = 0; c < du; ++c) {
      double sum = 0;
      for (const auto& ep : data) sum += ep.col(static_cast<index>(c)).sum();
      const double mu = sum / n;
      double ss = 0;  // two-pass variance: accurate for offsets far from zero
      for (const auto& ep : data) ss += (ep.col(static_cast<index>(c)).array() - mu).square().sum();
      mean_[c] = mu;
      std_[c] = std::sqrt(ss / n);
    }
    derive();
  }

  [[nodiscard]] matrix_f normalize(const Eigen::Ref<const matrix_f>& x) const { return normalize_impl<float>(x); }
  [[nodiscard]] matrix_d normalize(const Eigen::Ref<const matrix_d>& x) const { return normalize_impl<double>(x); }
  [[nodiscard]] matrix_d denormalize(const Eigen::Ref<const matrix_d>& y) const {
    detail::check_dims(y, dims(), "mean_std_normalizer::denormalize");
    return detail::affine_inverse(y, mean_, scale_);
  }

  [[nodiscard]] index dims() const noexcept { return static_cast<index>(mean_.size()); }
  [[nodiscard]] const std::vector<double>& mean() const noexcept { return mean_; }
  [[nodiscard]] const std::vector<double>& stddev() const noexcept { return std_; }

  [[nodiscard]] json to_json() const { return {{"kind", kind}, {"mean", mean_}, {"std", std_}}; }
  [[nodiscard]] static mean_std_normalizer from_json(const json& j) {
    constexpr const char* where = "mean_std_normalizer::from_json";
    mean_std_normalizer n;
    n.mean_ = detail::get_vector(j, where, "mean", -1);
    n.std_ = detail::get_vector(j, where, "std", static_cast<index>(n.mean_.size()));
    for (std::size_t c = 0; c < n.std_.size(); ++c)
      if (n.std_[c] < 0) detail::raise<format_error>(where, ": dimension ", c, " has std ", n.std_[c], " < 0");
    n.derive();
    return n;
  }

 private:
  void derive() {
    scale_.resize(std_.size());
    inv_scale_.resize(std_.size());
    for (std::size_t c = 0; c < std_.size(); ++c) {
      scale_[c] = std_[c] > 0 ? std_[c] : 1.0;
      inv_scale_[c] = 1.0 / scale_[c];
    }
  }
  template <Real S>
  [[nodiscard]] matrix<S> normalize_impl(const Eigen::Ref<const matrix<S>>& x) const {
    detail::check_dims(x, dims(), "mean_std_normalizer::normalize");
    return detail::affine_forward<S>(x, mean_, scale_, inv_scale_);
  }

  std::vector<double> mean_, std_;     // fitted
  std::vector<double> scale_, inv_scale_;  // derived: σ, or 1 for constant dimensions
};
}  // namespace policy
using mean_std_normalizer = policy::mean_std_normalizer<>;

static_assert(Normalizer<mean_std_normalizer>);

}  // namespace acttok
