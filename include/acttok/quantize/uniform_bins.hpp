// SPDX-License-Identifier: Apache-2.0
// acttok: uniform binning quantizer (OpenVLA / RT-2 style discretization of values in [lo, hi]).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace policy {
/// Uniform bins over [lo, hi], in one of two conventions.
///
/// - `convention::openvla` (the default) reproduces OpenVLA's `ActionTokenizer` (prismatic/vla/action_tokenizer.py):
///   `edges = np.linspace(lo, hi, n)` (n EDGES, n − 1 intervals), `symbol = np.digitize(x, edges)` ∈ 1..n
///   (x == hi → n), and `dequantize(d) = bin_centers[clip(d − 1, 0, n − 2)]` with
///   `bin_centers = (edges[:-1] + edges[1:]) / 2`. So there are n symbols but only n − 1 reconstruction values:
///   symbols n − 1 and n both decode to the last center. OpenVLA's token-id mapping (`vocab_size − d`) and its
///   decode-side clip belong to the `direct` codec, not here.
/// - `convention::plain` is the textbook quantizer: n intervals (`edges = linspace(lo, hi, n + 1)`), symbol ∈
///   0..n−1 (x == hi → n − 1), `dequantize(s) = center of interval s`. BEAST uses this over [w_min, w_max].
///
/// Edges are computed exactly as `np.linspace` does (`lo + i·step`, last edge set to `hi`) and binning compares
/// against those doubles (float input is widened exactly, as numpy does), so symbols equal the reference's even for
/// values that lie exactly on an edge.
///
/// Out-of-range input: OpenVLA clips actions to [lo, hi] before `np.digitize`. acttok's rule is loud errors, so by
/// default a value outside [lo, hi] is an invalid_input; `options::clip_out_of_range = true` restores OpenVLA's clip
/// explicitly. Non-finite values (NaN, ±inf) are an invalid_input in both modes (numpy would bin NaN as n).
///
/// Fitting: with `options::fit_range = true`, `fit` sets [lo, hi] to the min and max of the coefficients it sees
/// (BEAST's per-tokenizer [w_min, w_max] for control points); otherwise `fit` only checks its input.
template <class = void>
class uniform_bins {
 public:
  using symbol_type = symbol;
  static constexpr std::string_view kind = "uniform_bins";

  /// Which binning semantics to use; see the class comment.
  enum class convention { openvla, plain };

  /// Construction parameters.
  struct options {
    double lo = -1.0;                     ///< lower end of the range (first edge)
    double hi = 1.0;                      ///< upper end of the range (last edge)
    symbol bins = 256;                    ///< openvla: number of edges (= symbols); plain: number of intervals
    convention conv = convention::openvla;
    bool clip_out_of_range = false;       ///< clip to [lo, hi] like OpenVLA instead of raising invalid_input
    bool fit_range = false;               ///< `fit` learns [lo, hi] from the data's min and max
  };

  /// OpenVLA's default: 256 edges over [-1, 1], out-of-range input raises.
  uniform_bins() : uniform_bins(options{}) {}

  /// @throws invalid_input  if lo/hi are not finite, lo >= hi, or `bins` is below 2 (openvla) or 1 (plain)
  explicit uniform_bins(const options& opt) : opt_(opt) { rebuild("uniform_bins::uniform_bins"); }

  /// The merge of a split fit (acttok/fit/split.hpp) after each part was fitted on its own. Without fit_range the
  /// fit learns nothing, so the merge keeps the configured range.
  /// @throws invalid_input with fit_range (a part may be constant where the whole is not; fit on all the data)
  void merge_fit(const uniform_bins&) const {
    if (opt_.fit_range)
      detail::raise<invalid_input>("uniform_bins::merge_fit: fit_range is set; the split fit supports uniform_bins "
                                   "with a configured range only");
  }

  /// Learns [lo, hi] when `fit_range` is set. Coefficient matrices may have any shapes.
  /// @throws invalid_input  if there is no value, a value is not finite, or (fit_range) all values are equal
  void fit(std::span<const matrix_d> coefficients) {
    constexpr std::string_view where = "uniform_bins::fit";
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    index count = 0;
    for (std::size_t m = 0; m < coefficients.size(); ++m) {
      const matrix_d& c = coefficients[m];
      for (index i = 0; i < c.size(); ++i) {
        const double v = c.data()[i];
        if (!std::isfinite(v))
          detail::raise<invalid_input>(where, ": value ", v, " at matrix ", m, ", row ", i / c.cols(), ", column ",
                                       i % c.cols(), " is not finite");
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      count += c.size();
    }
    if (!opt_.fit_range) return;
    if (count == 0) detail::raise<invalid_input>(where, ": no coefficients to fit the range on");
    if (!(lo < hi))
      detail::raise<invalid_input>(where, ": all ", count, " coefficients equal ", lo,
                                   "; a bin range needs lo < hi");
    opt_.lo = lo;
    opt_.hi = hi;
    rebuild(where);
  }

  /// Bin symbols of `x` (any shape), same shape.
  /// @throws invalid_input  if a value is not finite, or outside [lo, hi] and `clip_out_of_range` is off
  [[nodiscard]] matrix_i quantize(const Eigen::Ref<const matrix_f>& x) const { return quantize_impl<float>(x); }
  [[nodiscard]] matrix_i quantize(const Eigen::Ref<const matrix_d>& x) const { return quantize_impl<double>(x); }

  /// Reconstruction values of `s` (any shape), same shape.
  /// @throws decode_error  if a symbol is outside `alphabet()` (symbols come from a decoded code)
  [[nodiscard]] matrix_d dequantize(const Eigen::Ref<const matrix_i>& s) const {
    matrix_d out(s.rows(), s.cols());
    for (index r = 0; r < s.rows(); ++r)
      for (index c = 0; c < s.cols(); ++c) {
        const symbol v = s(r, c);
        if (v < first_symbol() || v > last_symbol())
          detail::raise<decode_error>("uniform_bins::dequantize: symbol ", v, " at row ", r, ", column ", c,
                                      " is outside the alphabet [", first_symbol(), ", ", last_symbol(), "]");
        out(r, c) = value_of(v);
      }
    return out;
  }

  /// Number of values of x outside [lo, hi] (what `clip_out_of_range` clips and otherwise quantize refuses).
  template <Real S>
  [[nodiscard]] index count_out_of_range(const Eigen::Ref<const matrix<S>>& x) const {
    index n = 0;
    for (index r = 0; r < x.rows(); ++r)
      for (index c = 0; c < x.cols(); ++c) {
        const double v = static_cast<double>(x(r, c));
        n += v < opt_.lo || v > opt_.hi ? 1 : 0;
      }
    return n;
  }

  /// Symbols emitted: [1, n] (openvla) or [0, n − 1] (plain).
  [[nodiscard]] std::optional<symbol_range> alphabet() const { return symbol_range{first_symbol(), last_symbol()}; }

  /// The reconstruction value of one in-alphabet symbol (no check: callers iterate `alphabet()`).
  [[nodiscard]] double value_of(symbol s) const {
    ACTTOK_ASSERT(s >= first_symbol() && s <= last_symbol());
    // openvla: clip(d - 1, 0, n - 2) — the top symbol n shares the last center (OpenVLA decode).
    const auto i = opt_.conv == convention::openvla ? std::min<index>(s - 1, static_cast<index>(centers_.size()) - 1) : index{s};
    return centers_[static_cast<std::size_t>(i)];
  }

  /// Bin edges (n for openvla, n + 1 for plain) and centers (one per interval).
  [[nodiscard]] const std::vector<double>& edges() const noexcept { return edges_; }
  [[nodiscard]] const std::vector<double>& centers() const noexcept { return centers_; }
  [[nodiscard]] const options& settings() const noexcept { return opt_; }
  [[nodiscard]] double lo() const noexcept { return opt_.lo; }
  [[nodiscard]] double hi() const noexcept { return opt_.hi; }

  /// {"kind", "convention", "lo", "hi", "bins", "clip_out_of_range", "fit_range"}; lo/hi round-trip bit-exactly.
  [[nodiscard]] json to_json() const {
    return json{{"kind", kind},
                {"convention", opt_.conv == convention::openvla ? "openvla" : "plain"},
                {"lo", opt_.lo},
                {"hi", opt_.hi},
                {"bins", opt_.bins},
                {"clip_out_of_range", opt_.clip_out_of_range},
                {"fit_range", opt_.fit_range}};
  }

  /// @throws format_error  on a missing or mistyped field, another kind, an unknown convention, or a bad range
  [[nodiscard]] static uniform_bins from_json(const json& j) {
    constexpr std::string_view where = "uniform_bins::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    options opt;
    const auto conv = detail::get_field<std::string>(j, where, "convention");
    if (conv == "openvla") {
      opt.conv = convention::openvla;
    } else if (conv == "plain") {
      opt.conv = convention::plain;
    } else {
      detail::raise<format_error>(where, ": field 'convention' is '", conv, "', expected 'openvla' or 'plain'");
    }
    opt.lo = detail::get_field<double>(j, where, "lo");
    opt.hi = detail::get_field<double>(j, where, "hi");
    opt.bins = detail::get_field<symbol>(j, where, "bins");
    opt.clip_out_of_range = detail::get_field<bool>(j, where, "clip_out_of_range");
    opt.fit_range = detail::get_field<bool>(j, where, "fit_range");
    try {
      return uniform_bins(opt);
    } catch (const invalid_input& e) {
      detail::raise<format_error>(where, ": ", e.what());
    }
  }

 private:
  [[nodiscard]] symbol first_symbol() const noexcept { return opt_.conv == convention::openvla ? 1 : 0; }
  [[nodiscard]] symbol last_symbol() const noexcept {
    return opt_.conv == convention::openvla ? opt_.bins : opt_.bins - 1;
  }

  void rebuild(std::string_view where) {
    if (!std::isfinite(opt_.lo) || !std::isfinite(opt_.hi) || !(opt_.lo < opt_.hi))
      detail::raise<invalid_input>(where, ": range [", opt_.lo, ", ", opt_.hi, "] must be finite with lo < hi");
    const symbol min_bins = opt_.conv == convention::openvla ? 2 : 1;
    if (min_bins > opt_.bins || opt_.bins > (1 << 24))
      detail::raise<invalid_input>(where, ": bins ", opt_.bins, " is outside [", min_bins, ", ", 1 << 24, "]");
    // np.linspace(lo, hi, num): step = (hi - lo) / (num - 1); y = arange(num) * step + lo; y[-1] = hi.
    const index num = opt_.conv == convention::openvla ? index{opt_.bins} : index{opt_.bins} + 1;
    const double step = (opt_.hi - opt_.lo) / static_cast<double>(num - 1);
    edges_.resize(static_cast<std::size_t>(num));
    for (index i = 0; i < num; ++i) edges_[static_cast<std::size_t>(i)] = static_cast<double>(i) * step + opt_.lo;
    edges_.back() = opt_.hi;
    centers_.resize(edges_.size() - 1);
    for (std::size_t i = 0; i + 1 < edges_.size(); ++i) centers_[i] = (edges_[i] + edges_[i + 1]) / 2.0;
    inv_step_ = 1.0 / step;
  }

  /// np.digitize(x, edges) for increasing edges, right=False: the count of edges <= x, in 0..num.
  [[nodiscard]] index digitize(double x) const noexcept {
    const auto num = static_cast<index>(edges_.size());
    // Arithmetic guess, then exact correction against the stored edges (the guess can be off by one in floating
    // point; the comparisons are what np.digitize does).
    double g = std::floor((x - opt_.lo) * inv_step_);
    g = std::min(std::max(g, -1.0), static_cast<double>(num - 1));
    auto k = static_cast<index>(g);  // candidate: index of the last edge <= x, or -1
    while (k + 1 < num && edges_[static_cast<std::size_t>(k + 1)] <= x) ++k;
    while (k >= 0 && edges_[static_cast<std::size_t>(k)] > x) --k;
    return k + 1;
  }

  template <Real S>
  [[nodiscard]] matrix_i quantize_impl(const Eigen::Ref<const matrix<S>>& x) const {
    constexpr std::string_view where = "uniform_bins::quantize";
    matrix_i out(x.rows(), x.cols());
    for (index r = 0; r < x.rows(); ++r)
      for (index c = 0; c < x.cols(); ++c) {
        auto v = static_cast<double>(x(r, c));  // exact widening, as numpy compares float32 against float64 edges
        if (!std::isfinite(v))
          detail::raise<invalid_input>(where, ": value ", v, " at row ", r, ", column ", c, " is not finite");
        if (v < opt_.lo || v > opt_.hi) {
          if (!opt_.clip_out_of_range)
            detail::raise<invalid_input>(where, ": value ", v, " at row ", r, ", column ", c,
                                         " is outside the bin range [", opt_.lo, ", ", opt_.hi,
                                         "] (set clip_out_of_range to saturate like OpenVLA)");
          v = std::min(std::max(v, opt_.lo), opt_.hi);
        }
        const index d = digitize(v);  // 1..num for v in [lo, hi]
        out(r, c) = opt_.conv == convention::openvla ? static_cast<symbol>(d)
                                                     : static_cast<symbol>(std::min<index>(d - 1, opt_.bins - 1));
      }
    return out;
  }

  options opt_;
  std::vector<double> edges_;
  std::vector<double> centers_;
  double inv_step_ = 1.0;
};
}  // namespace policy
using uniform_bins = policy::uniform_bins<>;

static_assert(Quantizer<uniform_bins>);

}  // namespace acttok
