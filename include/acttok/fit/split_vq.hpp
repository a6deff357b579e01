// SPDX-License-Identifier: Apache-2.0
// acttok: the residual VQ fit (vq) split into passes over parts of the data and an update on the driver, for any
// engine: the finished tokenizer is byte-identical to vq::fit on all the data.
#pragma once

#include "acttok/codec/detail/vq_kmeans.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/fit/split.hpp"
#include "acttok/paradigms.hpp"

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

namespace acttok::split_fit {

/// After passes 1 and 2 of split.hpp (the normalizer), the k-means of each layer runs as a loop of VQ passes, each
/// a map over every part (vq_pass says what to compute, run_vq_pass computes it on a part, merge adds parts up) and
/// an update on the driver (vq_fitter::absorb):
/// - sample: the residuals of the k-means++ sample (the vectors in_vq_init_sample picks by their index among all
///   vectors), and the exact sum of squares of the residuals left by the finished layers (their layer_mse);
/// - lloyd: under the current codebook, per code the exact sum and count of its residuals, the farthest residuals
///   (for empty codes), and how many residuals changed code since the previous codebook (0: converged).
/// Each part's vectors need their index among all vectors: `first_vector`, the sum of vq_chunk_counts of the
/// episodes before the part.
struct vq_pass {
  enum class stage { sample, lloyd };
  stage what = stage::sample;
  std::vector<matrix_d> layers;      ///< the finished codebooks, applied before this layer's residuals
  matrix_d codebook;                 ///< lloyd: the current codebook
  std::optional<matrix_d> previous;  ///< lloyd: the codebook before the last update
};

/// A VQ pass's statistics over a part (or merged parts).
struct vq_part_stats {
  std::uint64_t vectors = 0;
  index dim = 0;
  detail::exact_sum squares;  ///< of the residuals after the finished layers
  std::vector<std::pair<std::uint64_t, std::vector<double>>> sample;  ///< (index, residual), sample pass
  detail::lloyd_stats lloyd;                                          ///< lloyd pass
};

/// Per episode of a part, its number of chunks (training vectors).
/// @throws invalid_input on an empty episode
template <class = void>
inline std::vector<std::uint64_t> vq_chunk_counts(const vq& blueprint, const dataset<double>& part) {
  std::vector<std::uint64_t> out;
  for (const auto& ep : part) out.push_back(blueprint.chunker().windows(ep.rows()).size());
  return out;
}

/// The part's training vectors, one flattened chunk per row, in episode then window order (what vq::fit gives
/// residual_vq::fit).
template <class Tag = void>
inline lazy_t<Tag, matrix_d> vq_vectors(const vq& blueprint, const quantile_normalizer& n,
                                        const dataset<double>& part) {
  std::vector<std::vector<double>> rows;
  for (const auto& ep : part) {
    const matrix_d normalized = n.normalize(ep);
    for (const window w : blueprint.chunker().windows(normalized.rows())) {
      const auto s = blueprint.quantizer().quantize(blueprint.transform().forward(extract_window<double>(normalized, w)));
      rows.emplace_back(s.data(), s.data() + s.size());
    }
  }
  matrix_d out(static_cast<index>(rows.size()), rows.empty() ? 0 : static_cast<index>(rows.front().size()));
  for (index i = 0; i < out.rows(); ++i)
    out.row(i) = Eigen::Map<const Eigen::RowVectorXd>(rows[static_cast<std::size_t>(i)].data(), out.cols());
  return out;
}

/// One VQ pass over a part whose vectors start at index `first_vector` of `total_vectors`.
template <class = void>
inline vq_part_stats run_vq_pass(const vq& blueprint, const quantile_normalizer& n, const vq_pass& pass,
                                 const dataset<double>& part, std::uint64_t first_vector, std::uint64_t total_vectors) {
  matrix_d residual = vq_vectors(blueprint, n, part);
  const auto& opt = blueprint.codec().settings();
  vq_part_stats out;
  out.vectors = static_cast<std::uint64_t>(residual.rows());
  out.dim = residual.cols();
  for (const matrix_d& cb : pass.layers) {
    const Eigen::VectorXd norms = cb.rowwise().squaredNorm();
    detail::vq_searcher nearest(cb, norms);
    for (index i = 0; i < residual.rows(); ++i) residual.row(i) -= cb.row(nearest(residual.row(i)).code);
  }
  if (pass.what == vq_pass::stage::sample) {
    for (index i = 0; i < residual.rows(); ++i)
      for (index j = 0; j < residual.cols(); ++j) out.squares.add(residual(i, j) * residual(i, j));
    if (static_cast<index>(pass.layers.size()) < opt.layers)
      for (index i = 0; i < residual.rows(); ++i) {
        const std::uint64_t at = first_vector + static_cast<std::uint64_t>(i);
        if (detail::in_vq_init_sample(opt.seed, at, total_vectors, static_cast<std::uint64_t>(opt.codes)))
          out.sample.emplace_back(at, std::vector<double>(residual.row(i).data(), residual.row(i).data() + out.dim));
      }
    return out;
  }
  const Eigen::VectorXd norms = pass.codebook.rowwise().squaredNorm();
  detail::vq_searcher nearest(pass.codebook, norms);
  out.lloyd = detail::lloyd_stats(pass.codebook.rows(), pass.codebook.cols());
  const matrix_d& previous = pass.previous ? *pass.previous : pass.codebook;
  const Eigen::VectorXd previous_norms = previous.rowwise().squaredNorm();
  detail::vq_searcher before(previous, previous_norms);
  for (index i = 0; i < residual.rows(); ++i) {
    const detail::vq_nearest at = nearest(residual.row(i));
    out.lloyd.add(at, residual.row(i), first_vector + static_cast<std::uint64_t>(i));
    if (pass.previous && before(residual.row(i)).code != at.code) ++out.lloyd.changed;
  }
  return out;
}

template <class = void>
inline vq_part_stats merge(vq_part_stats a, const vq_part_stats& b) {
  if (a.vectors == 0) return b;
  if (b.vectors == 0) return a;
  if (a.dim != b.dim)
    detail::raise<invalid_input>("split_fit::merge: a part's VQ vectors have ", b.dim, " values, expected ", a.dim);
  a.vectors += b.vectors;
  a.squares.merge(b.squares);
  a.sample.insert(a.sample.end(), b.sample.begin(), b.sample.end());
  if (a.lloyd.codes == 0) a.lloyd = b.lloyd;
  else if (b.lloyd.codes != 0) a.lloyd.merge(b.lloyd);
  return a;
}

/// The k-means of every layer on the driver: next() is the pass to map over all parts, absorb() takes its merged
/// statistics, until done(); finish() gives the fitted tokenizer.
namespace lazy {
template <class Tag = void>
class vq_fitter {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using json = lazy_t<Tag, acttok::json>;
  using row_vector_x = lazy_t<Tag, Eigen::RowVectorXd>;

 public:
  vq_fitter(const vq& blueprint, std::uint64_t total_vectors)
      : opt_(blueprint.codec().settings()), rng_(opt_.seed), total_(total_vectors) {
    if (total_ == 0) detail::raise<invalid_input>("split_fit::vq_fitter: no training vectors");
  }
  [[nodiscard]] bool done() const noexcept { return done_; }
  [[nodiscard]] const vq_pass& next() const noexcept { return pass_; }

  /// @throws invalid_input if the statistics do not cover every vector
  void absorb(const vq_part_stats& s) {
    if (s.vectors != total_)
      detail::raise<invalid_input>("split_fit::vq_fitter: the statistics cover ", s.vectors, " vectors, expected ",
                                   total_, " (merge every part's first)");
    dim_ = s.dim;
    if (pass_.what == vq_pass::stage::sample) {
      if (!pass_.layers.empty())
        mse_.push_back(s.squares.value() / static_cast<double>(static_cast<index>(total_) * dim_));
      if (static_cast<index>(pass_.layers.size()) == opt_.layers) {
        done_ = true;
        return;
      }
      auto rows = s.sample;
      std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      matrix_d sample(static_cast<index>(rows.size()), dim_);
      for (index i = 0; i < sample.rows(); ++i)
        sample.row(i) = Eigen::Map<const row_vector_x>(rows[static_cast<std::size_t>(i)].second.data(), dim_);
      updates_ = 0;
      start_lloyd(detail::vq_kmeans_pp(sample, opt_.codes, rng_), std::nullopt);
      return;
    }
    if (pass_.previous && s.lloyd.changed == 0) return finish_layer();  // converged
    matrix_d updated = detail::lloyd_update(pass_.codebook, s.lloyd);
    ++updates_;
    start_lloyd(std::move(updated), std::move(pass_.codebook));
  }

  /// The tokenizer vq::fit gives on all the data. @throws invalid_input unless done()
  [[nodiscard]] vq finish(const vq& blueprint, const quantile_normalizer& n) const {
    if (!done_) detail::raise<invalid_input>("split_fit::vq_fitter::finish: the k-means is not done (absorb more passes)");
    json codec = blueprint.codec().to_json();
    json books = json::array();
    for (const matrix_d& cb : pass_.layers) books.push_back(std::vector<double>(cb.data(), cb.data() + cb.size()));
    codec["dim"] = dim_;
    codec["codebooks"] = std::move(books);
    codec["layer_mse"] = mse_;
    vq out(n, blueprint.chunker(), blueprint.transform(), blueprint.quantizer(), residual_vq::from_json(codec));
    out.assume_fitted(n.dims());
    return out;
  }

 private:
  void start_lloyd(matrix_d codebook, std::optional<matrix_d> previous) {
    if (updates_ == opt_.iterations) {
      pass_.codebook = std::move(codebook);
      return finish_layer();
    }
    pass_.what = vq_pass::stage::lloyd;
    pass_.codebook = std::move(codebook);
    pass_.previous = std::move(previous);
  }
  void finish_layer() {
    pass_.layers.push_back(std::move(pass_.codebook));
    pass_.what = vq_pass::stage::sample;
    pass_.codebook = {};
    pass_.previous.reset();
  }

  residual_vq::options opt_;
  detail::vq_rng rng_;
  std::uint64_t total_ = 0;
  index dim_ = 0;
  vq_pass pass_;
  index updates_ = 0;
  std::vector<double> mse_;
  bool done_ = false;
};
}  // namespace lazy
using vq_fitter = lazy::vq_fitter<>;

// ---- JSON forms, for shipping passes and statistics between processes (doubles round-trip exactly) -------------

namespace parts {
template <class Tag = void>
inline lazy_t<Tag, json> matrix_json(const lazy_t<Tag, matrix_d>& m) {
  return {{"rows", m.rows()}, {"cols", m.cols()}, {"values", std::vector<double>(m.data(), m.data() + m.size())}};
}
template <class Tag = void>
inline lazy_t<Tag, matrix_d> matrix_from_json(const lazy_t<Tag, json>& j) {
  constexpr std::string_view where = "split_fit::vq_pass";
  const auto rows = detail::get_field<index>(j, where, "rows"), cols = detail::get_field<index>(j, where, "cols");
  const auto values = detail::get_field<std::vector<double>>(j, where, "values");
  if (rows < 0 || cols < 0 || static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) != values.size())
    detail::raise<format_error>(where, ": a matrix of ", rows, "x", cols, " has ", values.size(), " values");
  return Eigen::Map<const matrix_d>(values.data(), rows, cols);
}
}  // namespace parts

template <class Tag = void>
inline lazy_t<Tag, json> to_json(const vq_pass& p) {
  json layers = json::array();
  for (const auto& cb : p.layers) layers.push_back(parts::matrix_json(cb));
  json out{{"stage", p.what == vq_pass::stage::sample ? "sample" : "lloyd"}, {"layers", std::move(layers)}};
  if (p.what == vq_pass::stage::lloyd) out["codebook"] = parts::matrix_json(p.codebook);
  if (p.previous) out["previous"] = parts::matrix_json(*p.previous);
  return out;
}
template <class Tag = void>
inline vq_pass vq_pass_from_json(const lazy_t<Tag, json>& j) {
  constexpr std::string_view where = "split_fit::vq_pass";
  vq_pass p;
  p.what = detail::get_field<std::string>(j, where, "stage") == "lloyd" ? vq_pass::stage::lloyd : vq_pass::stage::sample;
  for (const auto& cb : detail::get_field<json>(j, where, "layers")) p.layers.push_back(parts::matrix_from_json(cb));
  if (j.contains("codebook")) p.codebook = parts::matrix_from_json(j["codebook"]);
  if (j.contains("previous")) p.previous = parts::matrix_from_json(j["previous"]);
  return p;
}
template <class Tag = void>
inline lazy_t<Tag, json> to_json(const vq_part_stats& s) {
  json sums = json::array(), far = json::array();
  for (const auto& e : s.lloyd.sums) sums.push_back(e.partials());
  for (const auto& f : s.lloyd.farthest) far.push_back(json::array({f.dist, f.index, f.row}));
  json sample = json::array();
  for (const auto& [at, row] : s.sample) sample.push_back(json::array({at, row}));
  return {{"vectors", s.vectors}, {"dim", s.dim}, {"squares", s.squares.partials()}, {"sample", std::move(sample)},
          {"codes", s.lloyd.codes}, {"sums", std::move(sums)}, {"counts", s.lloyd.counts},
          {"farthest", std::move(far)}, {"changed", s.lloyd.changed}};
}
template <class Tag = void>
inline vq_part_stats vq_part_stats_from_json(const lazy_t<Tag, json>& j) {
  constexpr std::string_view where = "split_fit::vq_part_stats";
  vq_part_stats s;
  s.vectors = detail::get_field<std::uint64_t>(j, where, "vectors");
  s.dim = detail::get_field<index>(j, where, "dim");
  s.squares = detail::exact_sum::of_partials(detail::get_field<std::vector<double>>(j, where, "squares"));
  for (const auto& e : detail::get_field<json>(j, where, "sample"))
    s.sample.emplace_back(e.at(0).template get<std::uint64_t>(), e.at(1).template get<std::vector<double>>());
  const auto codes = detail::get_field<index>(j, where, "codes");
  if (codes > 0) {
    s.lloyd = detail::lloyd_stats(codes, s.dim);
    const auto sums = detail::get_field<std::vector<std::vector<double>>>(j, where, "sums");
    if (sums.size() != s.lloyd.sums.size())
      detail::raise<format_error>(where, ": field 'sums' has ", sums.size(), " entries, expected ", s.lloyd.sums.size());
    for (std::size_t c = 0; c < sums.size(); ++c) s.lloyd.sums[c] = detail::exact_sum::of_partials(sums[c]);
    s.lloyd.counts = detail::get_field<std::vector<std::uint64_t>>(j, where, "counts");
    for (const auto& f : detail::get_field<json>(j, where, "farthest"))
      s.lloyd.farthest.push_back({f.at(0).template get<double>(), f.at(1).template get<std::uint64_t>(),
                                  f.at(2).template get<std::vector<double>>()});
    std::make_heap(s.lloyd.farthest.begin(), s.lloyd.farthest.end(), [](const auto& a, const auto& b) {
      return a.dist > b.dist || (a.dist == b.dist && a.index < b.index);
    });
    s.lloyd.changed = detail::get_field<std::uint64_t>(j, where, "changed");
  }
  return s;
}

}  // namespace acttok::split_fit
