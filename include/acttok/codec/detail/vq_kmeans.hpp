// SPDX-License-Identifier: Apache-2.0
// acttok: residual_vq's k-means pieces, each independent of how the training vectors are split into parts: an exact
// mergeable sum, a per-row nearest-code search, the k-means++ initialisation sample, and one Lloyd step's statistics.
#pragma once

#include "acttok/core/types.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace acttok::detail {

namespace lazy {
/// The exact sum of doubles as a short list of non-overlapping partials (Shewchuk's expansion, the algorithm of
/// Python's math.fsum), rounded once by value(). Adding and merging in any order give the same value(), so sums
/// over parts of the data merge to the sum over all of it.
template <class = void>
class exact_sum {
 public:
  void add(double x) {
    std::size_t kept = 0;
    for (double y : partials_) {
      if (std::abs(x) < std::abs(y)) std::swap(x, y);
      const double hi = x + y;
      const double lo = y - (hi - x);
      if (lo != 0.0) partials_[kept++] = lo;
      x = hi;
    }
    partials_.resize(kept);
    partials_.push_back(x);
  }
  void merge(const exact_sum& other) {
    for (const double p : other.partials_) add(p);
  }
  /// The exact sum rounded to the nearest double (ties to even).
  [[nodiscard]] double value() const {
    std::size_t k = partials_.size();
    if (k == 0) return 0.0;
    double hi = partials_[--k], lo = 0.0;
    while (k > 0) {
      const double x = hi, y = partials_[--k];
      hi = x + y;
      lo = y - (hi - x);
      if (lo != 0.0) break;
    }
    // Half-way case: the partials below decide whether the rounding of hi + lo goes up.
    if (k > 0 && ((lo < 0.0 && partials_[k - 1] < 0.0) || (lo > 0.0 && partials_[k - 1] > 0.0))) {
      const double y = lo * 2.0, x = hi + y;
      if (y == x - hi) hi = x;
    }
    return hi;
  }
  [[nodiscard]] const std::vector<double>& partials() const noexcept { return partials_; }
  static exact_sum of_partials(std::vector<double> p) {
    exact_sum s;
    for (const double v : p) s.add(v);
    return s;
  }

 private:
  std::vector<double> partials_;
};
}  // namespace lazy
using exact_sum = lazy::exact_sum<>;

/// The nearest code to one vector and its squared distance (clamped at 0), ties to the lowest index. Computed from
/// an aligned copy of the row, so the result depends on the row's values only, not on where it sits in a matrix.
struct vq_nearest {
  index code = 0;
  double dist = 0.0;
};
namespace lazy {
template <class = void>
class vq_searcher {
 public:
  vq_searcher(const matrix_d& codebook, const Eigen::VectorXd& norms) : codebook_(codebook), norms_(norms) {}
  template <class Row>
  vq_nearest operator()(const Row& row) {
    v_ = row.transpose();
    scores_.noalias() = codebook_ * v_;
    vq_nearest out;
    double best = std::numeric_limits<double>::infinity();
    for (index k = 0; k < codebook_.rows(); ++k) {
      const double s = norms_[k] - 2.0 * scores_[k];
      if (s < best) {  // strict: ties keep the lowest index
        best = s;
        out.code = k;
      }
    }
    out.dist = std::max(0.0, best + v_.squaredNorm());
    return out;
  }

 private:
  const matrix_d& codebook_;
  const Eigen::VectorXd& norms_;
  Eigen::VectorXd v_, scores_;
};
}  // namespace lazy
using vq_searcher = lazy::vq_searcher<>;

/// The k-means++ initialisation reads at most this many training vectors per code: all of them when there are
/// fewer, else a sample drawn by each vector's index (in_vq_init_sample), the same whatever the split.
inline constexpr std::uint64_t vq_init_sample_per_code = 64;

template <class = void>
inline bool in_vq_init_sample(std::uint64_t seed, std::uint64_t i, std::uint64_t n, std::uint64_t codes) {
  const std::uint64_t cap = vq_init_sample_per_code * codes;
  if (n <= cap) return true;
  std::uint64_t z = seed ^ (i * 0x9E3779B97F4A7C15ULL + 0xD1B54A32D192ED03ULL);  // splitmix64 of (seed, i)
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53 * static_cast<double>(n) < static_cast<double>(cap);
}

namespace lazy {
/// One Lloyd step's statistics over (a part of) the residuals, given the current codebook: per code the exact sum
/// of its residuals and their count, the `codes` residuals farthest from their codes (for re-seeding empty codes),
/// and how many residuals changed code since the previous codebook. Merging parts gives the whole's statistics.
template <class = void>
struct lloyd_stats {
  struct far_residual {
    double dist = 0.0;
    std::uint64_t index = 0;  ///< the residual's index among all training vectors
    std::vector<double> row;
  };
  index codes = 0, dim = 0;
  std::vector<detail::exact_sum> sums;  ///< codes × dim, row-major
  std::vector<std::uint64_t> counts;
  std::vector<far_residual> farthest;  ///< a heap while adding; sorted_farthest() orders it
  std::uint64_t changed = 0;

  lloyd_stats() = default;
  lloyd_stats(index k, index d)
      : codes(k), dim(d), sums(static_cast<std::size_t>(k * d)), counts(static_cast<std::size_t>(k), 0) {}

  template <class Row>
  void add(const vq_nearest& at, const Row& row, std::uint64_t i) {
    for (index j = 0; j < dim; ++j) sums[static_cast<std::size_t>(at.code * dim + j)].add(row[j]);
    ++counts[static_cast<std::size_t>(at.code)];
    offer({at.dist, i, {}}, [&] { return std::vector<double>(row.data(), row.data() + dim); });
  }
  void merge(const lloyd_stats& o) {
    for (std::size_t c = 0; c < sums.size(); ++c) sums[c].merge(o.sums[c]);
    for (std::size_t c = 0; c < counts.size(); ++c) counts[c] += o.counts[c];
    for (const auto& f : o.farthest) offer({f.dist, f.index, {}}, [&] { return f.row; });
    changed += o.changed;
  }
  /// Farthest first, the lowest index first among equal distances.
  [[nodiscard]] std::vector<far_residual> sorted_farthest() const {
    auto out = farthest;
    std::sort(out.begin(), out.end(), farther);
    return out;
  }

 private:
  static bool farther(const far_residual& a, const far_residual& b) {
    return a.dist > b.dist || (a.dist == b.dist && a.index < b.index);
  }
  template <class MakeRow>
  void offer(far_residual f, MakeRow&& make_row) {
    const auto keep = static_cast<std::size_t>(codes);
    if (farthest.size() == keep && !farther(f, farthest.front())) return;
    f.row = make_row();
    if (farthest.size() == keep) {
      std::pop_heap(farthest.begin(), farthest.end(), farther);
      farthest.back() = std::move(f);
    } else {
      farthest.push_back(std::move(f));
    }
    std::push_heap(farthest.begin(), farthest.end(), farther);  // front: the least far kept
  }
};
}  // namespace lazy
using lloyd_stats = lazy::lloyd_stats<>;

/// The Lloyd update: each code becomes the mean of its residuals (the exact sum rounded once, divided by the
/// count); an empty code takes the farthest residual not yet taken, unless that one already sits on its code.
template <class Tag = void>
inline lazy_t<Tag, matrix_d> lloyd_update(const lazy_t<Tag, matrix_d>& codebook, const lloyd_stats& s) {
  matrix_d out = codebook;
  const auto far = s.sorted_farthest();
  std::size_t next = 0;
  for (index c = 0; c < s.codes; ++c) {
    const std::uint64_t m = s.counts[static_cast<std::size_t>(c)];
    if (m > 0) {
      for (index j = 0; j < s.dim; ++j)
        out(c, j) = s.sums[static_cast<std::size_t>(c * s.dim + j)].value() / static_cast<double>(m);
      continue;
    }
    if (next == far.size() || far[next].dist <= 0.0) continue;  // all residuals sit on codes: keep it
    for (index j = 0; j < s.dim; ++j) out(c, j) = far[next].row[static_cast<std::size_t>(j)];
    ++next;
  }
  return out;
}

/// k-means++: first code uniform, each next one drawn with probability ∝ squared distance to the nearest chosen.
template <class Rng>
matrix_d vq_kmeans_pp(const matrix_d& x, index k, Rng& rng) {
  const index n = x.rows();
  matrix_d centers(k, x.cols());
  centers.row(0) = x.row(rng.below(n));
  Eigen::VectorXd d2 = (x.rowwise() - centers.row(0)).rowwise().squaredNorm();
  for (index c = 1; c < k; ++c) {
    const double total = d2.sum();
    index pick = 0;
    if (total > 0.0) {
      const double target = rng.uniform() * total;
      double acc = 0.0;
      pick = -1;
      for (index i = 0; i < n; ++i) {
        if (d2[i] <= 0.0) continue;  // a point that already is a code cannot be drawn
        acc += d2[i];
        pick = i;  // the last positive-weight point, should rounding leave acc <= target at the end
        if (acc > target) break;
      }
    } else {
      pick = rng.below(n);  // every point coincides with a chosen code: duplicates are unavoidable
    }
    centers.row(c) = x.row(pick);
    d2 = d2.cwiseMin((x.rowwise() - centers.row(c)).rowwise().squaredNorm());
  }
  return centers;
}

}  // namespace acttok::detail
