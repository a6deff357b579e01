// SPDX-License-Identifier: Apache-2.0
// acttok: what the window counter needs of one DCT-II length (Laplacian eigenvalues, folded basis, energy floors).
#pragma once

#include "acttok/core/types.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/detail/basis_cache.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace acttok::detail {

/// Eigenvalues μ_k = 4 sin²(πk / 2h), k in [0, h), of the path-graph Laplacian (the second-difference operator with
/// reflecting ends), which the orthonormal DCT-II diagonalises: for a chunk column x with coefficients X,
///   Σ_k μ_k X_k² = Σ_n (x_{n+1} − x_n)²   and   Σ_k μ_k² X_k² = ‖L x‖²,
/// with (Lx)_0 = x_0 − x_1, (Lx)_n = 2x_n − x_{n−1} − x_{n+1}, (Lx)_{h−1} = x_{h−1} − x_{h−2}. Cached per h.
template <class = void>
[[nodiscard]] inline const std::vector<double>& laplacian_eigenvalues(index h) {
  struct build {
    std::vector<double> operator()(index n) const {
      std::vector<double> mu(static_cast<std::size_t>(n));
      for (index k = 0; k < n; ++k) {
        const double s = std::sin(std::numbers::pi * static_cast<double>(k) / (2.0 * static_cast<double>(n)));
        mu[static_cast<std::size_t>(k)] = 4.0 * s * s;
      }
      return mu;
    }
  };
  static basis_cache<std::vector<double>, build> cache;
  return cache.get(h);
}

namespace lazy {
/// What the counters need of one window length, whatever the episode: dct2's cached basis, the Laplacian's
/// eigenvalues and the basis folded for count_batch. Cached per h like the basis (thread-safe, built once).
template <class = void>
struct dct_length_geometry {
  const double* basis = nullptr;  // dct2's cached h×h basis, row-major, row k = frequency k
  const double* mu = nullptr;     // μ_k (laplacian_eigenvalues)
  // Even rows 2j on the ⌈h/2⌉ sums x_n + x_{h−1−n} (the middle sample alone when h is odd), odd rows 2j + 1 on the
  // ⌊h/2⌋ differences x_n − x_{h−1−n}; row-major, the same values as the basis.
  std::vector<double> even, odd;
  // Lower bounds on Σ_{i=1}^{j} μ_i and Σ_{i=1}^{j} μ_i², j in [0, h): the least energy j non-zero rows above the
  // mean need (in units of τ²), rounded down by (h + 8)·8u so that they never exceed the exact sums.
  std::vector<double> cum1, cum2;
  // The rounding bounds of length_info per unit of max|x| (err) and of max|x|² (term).
  double err_unit = 0, term_unit = 0;

  template <class = void>  // built on first use: a translation unit that never counts windows compiles none of it
  [[nodiscard]] static const dct_length_geometry& of(index h) {
    struct build {
      dct_length_geometry operator()(index n) const {
        dct_length_geometry g;
        g.basis = dct2::basis<double>(n).data();
        g.mu = laplacian_eigenvalues(n).data();
        const index n_even = (n + 1) / 2, n_odd = n / 2;
        g.even.resize(static_cast<std::size_t>(n_even * n_even));
        g.odd.resize(static_cast<std::size_t>(n_odd * n_odd));
        for (index j = 0; j < n_even; ++j)
          for (index i = 0; i < n_even; ++i) g.even[static_cast<std::size_t>(j * n_even + i)] = g.basis[2 * j * n + i];
        for (index j = 0; j < n_odd; ++j)
          for (index i = 0; i < n_odd; ++i) g.odd[static_cast<std::size_t>(j * n_odd + i)] = g.basis[(2 * j + 1) * n + i];
        const double u = std::numeric_limits<double>::epsilon() / 2, hd = static_cast<double>(n);
        g.err_unit = 2.0 * (hd + 8.0) * u * std::sqrt(2.0 * hd);
        g.term_unit = 64.0 * (hd + 4.0) * u;
        g.cum1.assign(static_cast<std::size_t>(n), 0.0);
        g.cum2.assign(static_cast<std::size_t>(n), 0.0);
        const double down = 1.0 - 8.0 * static_cast<double>(n + 8) * std::numeric_limits<double>::epsilon();
        double s1 = 0, s2 = 0;
        for (index j = 1; j < n; ++j) {
          const double m = g.mu[j];
          s1 += m;
          s2 += m * m;
          g.cum1[static_cast<std::size_t>(j)] = s1 * down;
          g.cum2[static_cast<std::size_t>(j)] = s2 * down;
        }
        return g;
      }
    };
    static basis_cache<dct_length_geometry, build> cache;
    return cache.get(h);
  }
};
}  // namespace lazy
using dct_length_geometry = lazy::dct_length_geometry<>;

}  // namespace acttok::detail
