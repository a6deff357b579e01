// SPDX-License-Identifier: Apache-2.0
// acttok: residual vector quantization codec (L layers × K codes over a flattened chunk; k-means++ and Lloyd fit).
#pragma once

#include "acttok/codec/concepts.hpp"
#include "acttok/codec/detail/id_mapping.hpp"
#include "acttok/codec/detail/vq_kmeans.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace detail {

namespace lazy {
/// xoshiro256** seeded through splitmix64. Our own generator because the std distributions differ between
/// standard libraries, and fit must give the same codebooks everywhere for the same seed.
template <class = void>
class vq_rng {
 public:
  explicit vq_rng(std::uint64_t seed) noexcept {
    for (auto& s : state_) {
      seed += 0x9E3779B97F4A7C15ULL;  // splitmix64
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      s = z ^ (z >> 31);
    }
  }
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n) (n > 0); the modulo bias is below 2^-40 for any n a codebook fit sees.
  index below(index n) noexcept { return static_cast<index>(next() % static_cast<std::uint64_t>(n)); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4]{};
};
}  // namespace lazy
using vq_rng = lazy::vq_rng<>;

/// For each row of `x` (N×dim), the index of the nearest row of `codebook` (K×dim) in Euclidean distance, ties to
/// the lowest index: ‖c‖² − 2x·c (‖x‖² is the same for every code), one matrix-vector product per row, so a row's
/// result does not depend on the other rows (a split fit over parts finds the same codes). `norms` holds ‖c_k‖². If
/// `dist` is given it receives the squared distance ‖x − c‖² (clamped at 0).
template <class Tag = void>
inline void nearest_codes(const Eigen::Ref<const lazy_t<Tag, matrix_d>>& x, const lazy_t<Tag, matrix_d>& codebook,
                          const Eigen::VectorXd& norms, std::vector<index>& out, std::vector<double>* dist = nullptr) {
  const index n = x.rows();
  out.resize(static_cast<std::size_t>(n));
  if (dist != nullptr) dist->resize(static_cast<std::size_t>(n));
  vq_searcher nearest(codebook, norms);
  for (index r = 0; r < n; ++r) {
    const vq_nearest at = nearest(x.row(r));
    out[static_cast<std::size_t>(r)] = at.code;
    if (dist != nullptr) (*dist)[static_cast<std::size_t>(r)] = at.dist;
  }
}

}  // namespace detail

namespace policy {
/// Residual vector quantization over a chunk's flattened symbols (R·D reals, row-major over [R, D]).
///
/// Layer l holds K codes; encoding picks, layer by layer, the code nearest to what the previous layers left
/// (the residual) and emits one id per layer, L ids in all. Decoding sums the chosen codes. This is the
/// quantizer of VQ-BeT / MiniVLA (`ResidualVQ`), applied here directly to the normalized chunk (no learned
/// encoder): a codebook-only baseline of that paradigm.
///
/// Fit: per layer, k-means++ initialisation then Lloyd iterations on the residuals, with a fixed seed and acttok's
/// own generator, so the same data and options give bit-identical codebooks (and JSON) on one build. k-means++
/// reads at most 64·K training vectors (all of them when there are fewer; else a sample chosen by each vector's
/// index and the seed). The Lloyd means and the recorded errors are exact sums rounded once, and the nearest code
/// of a vector depends on that vector alone, so the fit does not depend on how the vectors are ordered into parts:
/// acttok/fit/split_vq.hpp fits the same codebooks over parts of the data. An empty
/// cluster is re-seeded deterministically with the training residual farthest from its assigned code (the
/// lowest index on ties; each re-seed uses a different residual); if every residual already coincides with a
/// code the empty code keeps its position (it is then a duplicate that encoding never selects, ties going to the
/// lower index). Fewer training vectors than K likewise leaves duplicate codes.
///
/// Ids: `id_convention::shared` emits the code index c ∈ [0, K) at every position (position l is layer l, as in
/// MiniVLA); `id_convention::per_layer` emits l·K + c, so each layer has its own K ids (VQ-VLA). The raw id r is
/// then mapped with `mapping::offset` (offset + r) or `mapping::from_end` (V − 1 − r: MiniVLA's
/// `tokenizer_len − 1 − code`, VQ-VLA's `vocab − 1 − (code + 256·q)`).
/// @see MiniVLA's VQ action chunking, VQ-VLA; docs/paradigms/vq.md (the search as one matrix product)
template <class = void>
class residual_vq {
 public:
  using symbol_type = double;
  using code_type = token_id;
  static constexpr std::string_view kind = "residual_vq";

  /// Whether layers share the id space; see the class comment.
  enum class id_convention { shared, per_layer };
  /// How raw ids become token ids; see the class comment.
  using mapping = id_mapping;

  /// Construction and fit parameters.
  struct options {
    index layers = 4;                              ///< L residual layers (= code length)
    index codes = 256;                             ///< K codes per layer
    index iterations = 50;                         ///< Lloyd iterations at most per layer (stops when stable)
    std::uint64_t seed = 0x5EED5EEDULL;            ///< k-means++ seed
    id_convention ids = id_convention::per_layer;
    mapping map = mapping::offset;
    token_id offset = 0;                           ///< offset mapping: id of raw id 0
    std::int64_t vocab_size = 0;                   ///< from_end mapping: the model's vocabulary size V
  };

  /// Default options, unfitted.
  residual_vq() = default;

  /// Unfitted with `opt`.
  /// @throws invalid_input  if layers, codes or iterations are out of range, or ids would leave [0, 2^31 − 1]
  explicit residual_vq(const options& opt) : opt_(opt) { validate<invalid_input>("residual_vq::residual_vq"); }

  /// Fits the L codebooks on flattened chunks that all have one length R·D (which becomes `dim()`).
  /// `ctx` is not needed (the code length is taken from the data).
  /// @throws invalid_input  if there is no sequence, lengths differ or are 0, or a value is not finite
  void fit(const std::vector<std::vector<double>>& sequences, const codec_fit_context& ctx = {}) {
    constexpr std::string_view where = "residual_vq::fit";
    (void)ctx;
    if (sequences.empty()) detail::raise<invalid_input>(where, ": no sequences to fit on");
    const auto dim = static_cast<index>(sequences[0].size());
    if (dim == 0) detail::raise<invalid_input>(where, ": sequence 0 is empty");
    const auto n = static_cast<index>(sequences.size());
    matrix_d residual(n, dim);
    for (index i = 0; i < n; ++i) {
      const auto& s = sequences[static_cast<std::size_t>(i)];
      if (static_cast<index>(s.size()) != dim)
        detail::raise<invalid_input>(where, ": sequence ", i, " has ", s.size(), " values but sequence 0 has ", dim,
                                     "; the code length R·D is fixed");
      for (index j = 0; j < dim; ++j) {
        const double v = s[static_cast<std::size_t>(j)];
        if (!std::isfinite(v))
          detail::raise<invalid_input>(where, ": value ", v, " at sequence ", i, ", position ", j, " is not finite");
        residual(i, j) = v;
      }
    }
    fit_matrix(residual);
  }

  /// Fits on N×dim training vectors (one flattened chunk per row) directly.
  /// @throws invalid_input  if `x` is empty or has a non-finite value
  void fit(const Eigen::Ref<const matrix_d>& x) {
    constexpr std::string_view where = "residual_vq::fit";
    if (x.rows() == 0 || x.cols() == 0) detail::raise<invalid_input>(where, ": no training vectors (", x.rows(), "x",
                                                                     x.cols(), ")");
    for (index i = 0; i < x.rows(); ++i)
      for (index j = 0; j < x.cols(); ++j)
        if (!std::isfinite(x(i, j)))
          detail::raise<invalid_input>(where, ": value ", x(i, j), " at sequence ", i, ", position ", j,
                                       " is not finite");
    matrix_d residual = x;
    fit_matrix(residual);
  }

  /// L token ids for one flattened chunk (dim() values).
  /// @throws invalid_input  if unfitted, the length is not dim(), or a value is not finite
  [[nodiscard]] std::vector<token_id> encode(std::span<const double> symbols) const {
    constexpr std::string_view where = "residual_vq::encode";
    require_fitted(where);
    if (static_cast<index>(symbols.size()) != dim_)
      detail::raise<invalid_input>(where, ": got ", symbols.size(), " values but the codebooks were fitted on ", dim_,
                                   " (R·D of the training chunks)");
    const Eigen::Map<const matrix_d> row(symbols.data(), 1, dim_);
    const matrix_i ids = encode_batch(row);
    return {ids.data(), ids.data() + ids.size()};
  }

  /// Token ids for many flattened chunks at once (one per row of `x`, N×dim()): N×L, row i = encode(row i).
  /// Each layer is one matrix product over all rows.
  /// @throws invalid_input  if unfitted, `x` has not dim() columns, or a value is not finite
  [[nodiscard]] matrix_i encode_batch(const Eigen::Ref<const matrix_d>& x) const {
    constexpr std::string_view where = "residual_vq::encode";
    require_fitted(where);
    if (x.cols() != dim_)
      detail::raise<invalid_input>(where, ": rows have ", x.cols(), " values but the codebooks were fitted on ", dim_,
                                   " (R·D of the training chunks)");
    for (index i = 0; i < x.rows(); ++i)
      for (index j = 0; j < x.cols(); ++j)
        if (!std::isfinite(x(i, j)))
          detail::raise<invalid_input>(where, ": value ", x(i, j), " at row ", i, ", position ", j, " is not finite");
    matrix_d residual = x;
    matrix_i ids(x.rows(), opt_.layers);
    std::vector<index> nearest;
    for (index l = 0; l < opt_.layers; ++l) {
      const matrix_d& cb = codebooks_[static_cast<std::size_t>(l)];
      detail::nearest_codes(residual, cb, norms_[static_cast<std::size_t>(l)], nearest);
      for (index i = 0; i < x.rows(); ++i) {
        const index c = nearest[static_cast<std::size_t>(i)];
        residual.row(i) -= cb.row(c);
        ids(i, l) = id_of(l, c);
      }
    }
    return ids;
  }

  /// The sum of the L codes named by `code`; never throws. Failure: unfitted, a length other than L, or an id
  /// outside its position's range (naming id, position and range).
  [[nodiscard]] result<std::vector<double>> try_decode(std::span<const token_id> code) const {
    return decode_impl(code, false);
  }

  /// The reference's lenient decode (MiniVLA clips codes to [0, K − 1]): an id outside its position's range is
  /// clamped to the nearest code of that layer instead of failing. A length other than L still fails. The
  /// tokenizer uses it for `decode_mode::reference`.
  [[nodiscard]] result<std::vector<double>> decode_reference(std::span<const token_id> code) const {
    return decode_impl(code, true);
  }

  /// `try_decode(code).value()`.
  /// @throws decode_error  with the failure's reason
  [[nodiscard]] std::vector<double> decode(std::span<const token_id> code) const { return try_decode(code).value(); }

 private:
  [[nodiscard]] result<std::vector<double>> decode_impl(std::span<const token_id> code, bool clip) const {
    if (!fitted())
      return fail_as(decode_reason::unusable, "residual_vq::decode: not fitted (call fit or from_json first)");
    if (static_cast<index>(code.size()) != opt_.layers)
      return fail_as(decode_reason::wrong_length, "residual_vq::decode: got ", code.size(),
                     " tokens but the code has one per layer, ", opt_.layers);
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(dim_);
    for (index l = 0; l < opt_.layers; ++l) {
      const std::int64_t id = code[static_cast<std::size_t>(l)];
      const std::int64_t raw = id_rule().raw(id);
      const std::int64_t raw_lo = opt_.ids == id_convention::per_layer ? std::int64_t{l} * opt_.codes : 0;
      const std::int64_t raw_hi = raw_lo + opt_.codes - 1;
      if (!clip && (raw < raw_lo || raw > raw_hi)) {
        const std::int64_t first = std::min(id_rule().id(raw_lo), id_rule().id(raw_hi));
        return fail_as(decode_reason::invalid_token, "residual_vq::decode: token ", id, " at position ", l,
                       " is outside layer ", l, "'s range [", first, ", ", first + opt_.codes - 1, "]");
      }
      const std::int64_t c = std::clamp<std::int64_t>(raw - raw_lo, 0, opt_.codes - 1);  // no-op when in range
      sum += codebooks_[static_cast<std::size_t>(l)].row(static_cast<index>(c));
    }
    return std::vector<double>(sum.data(), sum.data() + sum.size());
  }

 public:

  /// For each row of `x` (N×dim()), the nearest code of layer `layer` (ties to the lowest index).
  /// @throws invalid_input  if unfitted, `layer` is outside [0, L), or `x` has not dim() columns
  [[nodiscard]] std::vector<index> nearest(index layer, const Eigen::Ref<const matrix_d>& x) const {
    constexpr std::string_view where = "residual_vq::nearest";
    require_fitted(where);
    if (layer < 0 || layer >= opt_.layers)
      detail::raise<invalid_input>(where, ": layer ", layer, " is outside [0, ", opt_.layers, ")");
    if (x.cols() != dim_)
      detail::raise<invalid_input>(where, ": rows have ", x.cols(), " values, expected ", dim_);
    std::vector<index> out;
    detail::nearest_codes(x, codebooks_[static_cast<std::size_t>(layer)], norms_[static_cast<std::size_t>(layer)],
                          out);
    return out;
  }

  /// Ids are in [0, vocab_size()): V for from_end, else offset + K (shared) or offset + L·K (per_layer).
  [[nodiscard]] std::int64_t vocab_size() const noexcept {
    if (opt_.map == mapping::from_end) return opt_.vocab_size;
    return std::int64_t{opt_.offset} + raw_ids();
  }

  [[nodiscard]] bool fitted() const noexcept { return dim_ > 0; }
  /// R·D, the fixed length of a flattened chunk (0 when unfitted).
  [[nodiscard]] index dim() const noexcept { return dim_; }
  [[nodiscard]] index layers() const noexcept { return opt_.layers; }
  [[nodiscard]] index codes() const noexcept { return opt_.codes; }
  [[nodiscard]] const options& settings() const noexcept { return opt_; }
  /// Codebook of layer l: K×dim(), row c is code c.
  [[nodiscard]] const matrix_d& codebook(index l) const { return codebooks_.at(static_cast<std::size_t>(l)); }
  /// Mean squared reconstruction error on the training data after layers 0..l (entry l), per value.
  /// Non-increasing in l up to rounding: each layer only removes what it can of the residual.
  [[nodiscard]] const std::vector<double>& layer_mse() const noexcept { return layer_mse_; }

  /// All options, "dim", "codebooks" (L arrays of K·dim values, row-major) and "layer_mse".
  /// Doubles are written in shortest round-trip form, so from_json restores the codebooks bit-exactly.
  [[nodiscard]] json to_json() const {
    json books = json::array();
    for (const matrix_d& cb : codebooks_) books.push_back(std::vector<double>(cb.data(), cb.data() + cb.size()));
    json j{{"kind", kind},
                {"layers", opt_.layers},
                {"codes", opt_.codes},
                {"iterations", opt_.iterations},
                {"seed", opt_.seed},
                {"ids", opt_.ids == id_convention::shared ? "shared" : "per_layer"},
                {"dim", dim_},
                {"codebooks", books},
                {"layer_mse", layer_mse_}};
    detail::write_id_mapping(j, opt_.map, opt_.offset, opt_.vocab_size);
    return j;
  }

  /// @throws format_error  on a missing or mistyped field, another kind, bad options, or codebooks whose sizes or
  ///                       values do not match (L books of K·dim finite values)
  [[nodiscard]] static residual_vq from_json(const json& j) {
    constexpr std::string_view where = "residual_vq::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    residual_vq out;
    options& opt = out.opt_;
    opt.layers = detail::get_field<index>(j, where, "layers");
    opt.codes = detail::get_field<index>(j, where, "codes");
    opt.iterations = detail::get_field<index>(j, where, "iterations");
    opt.seed = detail::get_field<std::uint64_t>(j, where, "seed");
    const auto ids = detail::get_field<std::string>(j, where, "ids");
    if (ids == "shared") {
      opt.ids = id_convention::shared;
    } else if (ids == "per_layer") {
      opt.ids = id_convention::per_layer;
    } else {
      detail::raise<format_error>(where, ": field 'ids' is '", ids, "', expected 'shared' or 'per_layer'");
    }
    detail::read_id_mapping(j, where, opt.map, opt.offset, opt.vocab_size);
    out.validate<format_error>(where);
    const auto dim = detail::get_field<index>(j, where, "dim");
    const auto books = detail::get_field<std::vector<std::vector<double>>>(j, where, "codebooks");
    auto mse = detail::get_field<std::vector<double>>(j, where, "layer_mse");
    if (dim == 0 && books.empty()) return out;  // saved unfitted
    if (dim < 0 || static_cast<index>(books.size()) != opt.layers)
      detail::raise<format_error>(where, ": field 'codebooks' has ", books.size(), " layers for dim ", dim,
                                  ", expected ", opt.layers, " layers with dim > 0");
    for (index l = 0; l < opt.layers; ++l) {
      const auto& b = books[static_cast<std::size_t>(l)];
      // Compared by division: codes·dim of a hostile file can overflow.
      if (b.size() % static_cast<std::size_t>(opt.codes) != 0 || static_cast<index>(b.size()) / opt.codes != dim)
        detail::raise<format_error>(where, ": codebook ", l, " has ", b.size(), " values, expected codes·dim = ",
                                    opt.codes, "·", dim);
      for (std::size_t i = 0; i < b.size(); ++i)
        if (!std::isfinite(b[i]))
          detail::raise<format_error>(where, ": codebook ", l, " value ", b[i], " at index ", i, " is not finite");
      out.codebooks_.emplace_back(Eigen::Map<const matrix_d>(b.data(), opt.codes, dim));
    }
    if (static_cast<index>(mse.size()) != opt.layers)
      detail::raise<format_error>(where, ": field 'layer_mse' has ", mse.size(), " values, expected ", opt.layers);
    out.dim_ = dim;
    out.layer_mse_ = std::move(mse);
    out.refresh_norms();
    return out;
  }

 private:
  [[nodiscard]] std::int64_t raw_ids() const noexcept {
    return opt_.ids == id_convention::per_layer ? std::int64_t{opt_.layers} * opt_.codes : std::int64_t{opt_.codes};
  }

  [[nodiscard]] detail::id_map id_rule() const noexcept { return {opt_.map, opt_.offset, opt_.vocab_size}; }

  [[nodiscard]] token_id id_of(index layer, index c) const noexcept {
    const std::int64_t raw = (opt_.ids == id_convention::per_layer ? std::int64_t{layer} * opt_.codes : 0) + c;
    return static_cast<token_id>(id_rule().id(raw));
  }

  template <class E>
  void validate(std::string_view where) const {
    constexpr std::int64_t max_id = std::numeric_limits<token_id>::max();
    if (opt_.layers < 1 || opt_.layers > 4096)
      detail::raise<E>(where, ": layers ", opt_.layers, " is outside [1, 4096]");
    if (1 > opt_.codes || opt_.codes > (index{1} << 24))
      detail::raise<E>(where, ": codes ", opt_.codes, " is outside [1, ", index{1} << 24, "]");
    if (opt_.iterations < 0) detail::raise<E>(where, ": iterations ", opt_.iterations, " is negative");
    if (opt_.map == mapping::offset && (opt_.offset < 0 || opt_.offset + raw_ids() - 1 > max_id))
      detail::raise<E>(where, ": offset ", opt_.offset, " with ", raw_ids(), " ids leaves [0, ", max_id, "]");
    if (opt_.map == mapping::from_end && (opt_.vocab_size < raw_ids() || opt_.vocab_size - 1 > max_id))
      detail::raise<E>(where, ": vocab_size ", opt_.vocab_size, " is outside [", raw_ids(), ", ", max_id + 1,
                       "] (the code needs ", raw_ids(), " ids)");
  }

  void require_fitted(std::string_view where) const {
    if (!fitted()) detail::raise<invalid_input>(where, ": not fitted (call fit or from_json first)");
  }

  void refresh_norms() {
    norms_.clear();
    for (const matrix_d& cb : codebooks_) norms_.emplace_back(cb.rowwise().squaredNorm());
  }

  void fit_matrix(matrix_d& residual) {
    const index n = residual.rows();
    const index dim = residual.cols();
    const index k = opt_.codes;
    detail::vq_rng rng(opt_.seed);
    std::vector<index> sample;  // the k-means++ sample: the same vectors in every layer
    for (index i = 0; i < n; ++i)
      if (detail::in_vq_init_sample(opt_.seed, static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(n),
                                    static_cast<std::uint64_t>(k)))
        sample.push_back(i);
    std::vector<matrix_d> books;
    std::vector<Eigen::VectorXd> norms;
    std::vector<double> mse;
    std::vector<index> assign, next;
    for (index l = 0; l < opt_.layers; ++l) {
      matrix_d rows(static_cast<index>(sample.size()), dim);
      for (index i = 0; i < rows.rows(); ++i) rows.row(i) = residual.row(sample[static_cast<std::size_t>(i)]);
      matrix_d cb = detail::vq_kmeans_pp(rows, k, rng);
      detail::lloyd_stats stats = lloyd_statistics(residual, cb, assign);
      for (index it = 0; it < opt_.iterations; ++it) {
        cb = detail::lloyd_update(cb, stats);
        stats = lloyd_statistics(residual, cb, next);
        const bool stable = next == assign;
        assign.swap(next);
        if (stable) break;  // Lloyd has converged: further updates change nothing
      }
      // `assign` is the nearest-code assignment under the final codebook, i.e. exactly what encode picks.
      detail::exact_sum squares;
      for (index i = 0; i < n; ++i) {
        residual.row(i) -= cb.row(assign[static_cast<std::size_t>(i)]);
        for (index j = 0; j < dim; ++j) squares.add(residual(i, j) * residual(i, j));
      }
      mse.push_back(squares.value() / static_cast<double>(n * dim));
      norms.emplace_back(cb.rowwise().squaredNorm());
      books.push_back(std::move(cb));
    }
    codebooks_ = std::move(books);
    norms_ = std::move(norms);
    layer_mse_ = std::move(mse);
    dim_ = dim;
  }

  // One Lloyd step's statistics of every residual under `cb`, and each residual's code in `assign`.
  static detail::lloyd_stats lloyd_statistics(const matrix_d& residual, const matrix_d& cb, std::vector<index>& assign) {
    const Eigen::VectorXd norms = cb.rowwise().squaredNorm();
    detail::vq_searcher nearest(cb, norms);
    detail::lloyd_stats stats(cb.rows(), cb.cols());
    assign.resize(static_cast<std::size_t>(residual.rows()));
    for (index i = 0; i < residual.rows(); ++i) {
      const detail::vq_nearest at = nearest(residual.row(i));
      assign[static_cast<std::size_t>(i)] = at.code;
      stats.add(at, residual.row(i), static_cast<std::uint64_t>(i));
    }
    return stats;
  }

  options opt_;
  index dim_ = 0;
  std::vector<matrix_d> codebooks_;
  std::vector<Eigen::VectorXd> norms_;  // ‖c‖² per layer, for the nearest-code search
  std::vector<double> layer_mse_;
};
}  // namespace policy
using residual_vq = policy::residual_vq<>;

static_assert(DiscreteCodec<residual_vq>);

}  // namespace acttok
