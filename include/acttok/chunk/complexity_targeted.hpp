// SPDX-License-Identifier: Apache-2.0
// acttok: Stable-FAST's complexity-targeted chunker (variable H, a near-constant count of non-zero coefficients).
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/scale_round.hpp"
#include "acttok/transform/dct.hpp"
#include "acttok/transform/detail/basis_cache.hpp"

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace acttok {

/// The four complexity levels of the Stable-FAST ablation (Appendix D): the target complexity is calibrated from
/// chunks of initial length 5, 10, 30 or 50 (on LIBERO: 11.42, 18.84, 55.58 and 99.65 non-zero coefficients).
enum class complexity_level { level1 = 1, level2 = 2, level3 = 3, level4 = 4 };

/// The initial chunk length of a level: 5, 10, 30, 50.
/// @throws invalid_input for a value outside the enumeration
[[nodiscard]] inline index initial_length_for(complexity_level level) {
  switch (level) {
    case complexity_level::level1: return 5;
    case complexity_level::level2: return 10;
    case complexity_level::level3: return 30;
    case complexity_level::level4: return 50;
  }
  detail::raise<invalid_input>("initial_length_for: level ", static_cast<int>(level),
                               " is not one of the paper's levels 1..4");
}

/// Which start times an episode's windows begin at.
enum class chunk_starts {
  /// Algorithm 1's "valid start times", the same in Part I and Part II: the starts of fixed windows of the initial
  /// length that fit inside the episode (0, s, 2s, … up to the first whose initial-length window reaches the end;
  /// the starts `fixed_chunker(initial_length, stride)` uses). An episode shorter than the initial length has one
  /// start, 0. Chunks may still grow past the end (padded).
  valid,
  /// Every step 0, s, 2s, … < N. Windows that start near the end consist mostly of padding, rarely reach the target
  /// and then end at max_length.
  every_step,
};

/// Stable-FAST's chunker (Algorithm 1): chunks of variable length H whose complexity — the number of non-zero
/// quantized DCT coefficients, measured with the tokenizer's own transform and quantizer — is as close as
/// possible to a target C.
///
/// - **Calibration** (Part I, `fit`): C is the mean complexity of every chunk of `initial_length` rows that fits
///   inside an episode (stride 1), over the whole dataset. An episode shorter than the initial length contributes
///   its one padded chunk (as `fixed_chunker` makes it), so C is exactly the mean complexity of the FAST-C baseline
///   (fixed H = initial length). C may be given directly instead (`options::target`); `fit` then keeps it.
/// - **Partition** (Part II, `windows`): for each start t, H grows from 1 until complexity(H) ≥ C; the window keeps
///   H if |complexity(H) − C| < |complexity(H − 1) − C| (strict: a tie keeps H − 1), else H − 1, with
///   complexity(0) = 0. Rows past the episode's end repeat its last action (Algorithm 1 line 22 reads
///   τ[t : len − 1] followed by t + H − len copies, which has H − 1 rows; we take the evident intent, H rows, the
///   padding `extract_window` and FAST use).
/// - **Bounds**: a window has at least 1 row (when H = 1 reaches C and the tie rule prefers the empty chunk, H = 1
///   is kept). H never exceeds `max_length`: a start whose complexity stays below C up to max_length rows (a robot
///   at rest, or a tail of padding) gets a window of exactly max_length rows — the longest allowed, and among the
///   lengths tried the one whose complexity is closest to C when complexity grows with H. The default max_length
///   is 4 × initial_length: the paper's mean chunk lengths are 1.1–1.3 × the initial length (6, 11, 36, 63 for 5,
///   10, 30, 50), so 4× leaves room for slow stretches, while bounding both the work per start (the grow loop is
///   O(max_length³·D) in the worst case) and what a decoder must accept.
///
/// Speed: with the tokenizer's measure for `dct2` + `scale_round` (tokenizer::measure()), `windows` and `fit` skip
/// the lengths whose complexity provably stays below C (an energy bound from the DCT-II's diagonalisation of the
/// second-difference operator, monotone in H, so a few evaluations per start cover all short lengths), and count
/// the rest without copying windows: the mean row from prefix sums, then coefficient rows one by one until the
/// remaining rows are provably zero; windows that need most rows (noise) go to the measure's own vectorized DCT.
/// A coefficient too close to a rounding boundary to decide is recounted by the measure. The windows are identical
/// to the literal algorithm's (`detail::naive_targeted_windows`, which any other measure uses); bench_chunking
/// measures both (about 2–4× at level 2 on the shared data against the AVX-512 DCT the literal algorithm calls).
/// @see Stable-FAST (papers/stable-fast.txt) §4, Algorithm 1, Appendix D
class complexity_targeted_chunker {
 public:
  static constexpr std::string_view kind = "complexity_targeted";
  /// max_length = this × initial_length unless given.
  static constexpr index default_max_length_factor = 4;

  struct options {
    index initial_length = 10;  ///< H_initial of Algorithm 1 (the paper's level 2)
    index stride = 1;           ///< steps between window starts (the paper: 1)
    index max_length = 0;       ///< upper bound on H; 0 means default_max_length_factor × initial_length
    std::optional<double> target;             ///< C; unset: calibrated by fit
    chunk_starts starts = chunk_starts::valid;

    /// Options of one of the paper's levels (initial length 5, 10, 30 or 50).
    [[nodiscard]] static options at_level(complexity_level level) {
      options o;
      o.initial_length = initial_length_for(level);
      return o;
    }
  };

  complexity_targeted_chunker() = default;

  /// @throws invalid_input unless initial_length >= 1, stride >= 1, max_length (when given) >= initial_length,
  ///         and target (when given) is finite and > 0
  explicit complexity_targeted_chunker(const options& opt)
      : initial_length_(opt.initial_length), stride_(opt.stride), max_length_(opt.max_length), starts_(opt.starts),
        target_(opt.target), target_given_(opt.target.has_value()) {
    constexpr const char* where = "complexity_targeted_chunker";
    if (initial_length_ < 1)
      detail::raise<invalid_input>(where, ": initial_length is ", initial_length_, ", expected at least 1");
    if (stride_ < 1) detail::raise<invalid_input>(where, ": stride is ", stride_, ", expected at least 1");
    if (max_length_ == 0) max_length_ = default_max_length_factor * initial_length_;
    if (max_length_ < initial_length_)
      detail::raise<invalid_input>(where, ": max_length is ", max_length_, ", expected at least initial_length (",
                                   initial_length_, ")");
    if (starts_ != chunk_starts::valid && starts_ != chunk_starts::every_step)
      detail::raise<invalid_input>(where, ": starts is ", static_cast<int>(starts_), ", expected valid or every_step");
    if (target_) check_target(*target_, where, invalid_input_tag{});
  }

  /// A chunker at one of the paper's levels.
  [[nodiscard]] static complexity_targeted_chunker at_level(complexity_level level, index stride = 1) {
    options o = options::at_level(level);
    o.stride = stride;
    return complexity_targeted_chunker(o);
  }

  /// Part I: calibrates the target C on normalized episodes (no-op when the target was given).
  /// @param normalized  episodes N_i×D, as the tokenizer's normalizer outputs them
  /// @param measure     complexity of a normalized chunk (the tokenizer passes its own)
  /// @throws invalid_input on an empty dataset, an empty episode, non-finite values, or a calibrated C of 0 (every
  ///         chunk quantizes to zeros: no length can target it)
  template <class F>
  void fit(const dataset<double>& normalized, const F& measure);

  /// Part II: the windows of one normalized episode, in start order.
  /// @throws invalid_input if there is no target (not fitted and none given), the episode is empty or has
  ///         non-finite values
  template <class F>
  [[nodiscard]] std::vector<window> windows(const Eigen::Ref<const matrix_d>& episode, const F& measure) const;

  /// The start times of an episode of n steps (see chunk_starts). @throws invalid_input if n < 1
  [[nodiscard]] std::vector<index> starts(index n) const {
    if (n < 1)
      detail::raise<invalid_input>("complexity_targeted_chunker::starts: episode has ", n,
                                   " steps, expected at least 1");
    std::vector<index> out;
    if (starts_ == chunk_starts::every_step) {
      for (index t = 0; t < n; t += stride_) out.push_back(t);
    } else {
      for (const window w : fixed_chunker(initial_length_, stride_).windows(n)) out.push_back(w.start);
    }
    return out;
  }

  [[nodiscard]] index max_length() const noexcept { return max_length_; }
  [[nodiscard]] index initial_length() const noexcept { return initial_length_; }
  [[nodiscard]] index stride() const noexcept { return stride_; }
  [[nodiscard]] chunk_starts start_rule() const noexcept { return starts_; }
  /// C, once calibrated or given.
  [[nodiscard]] std::optional<double> target() const noexcept { return target_; }
  /// True when C was given rather than calibrated.
  [[nodiscard]] bool target_given() const noexcept { return target_given_; }

  /// {"kind", "initial_length", "stride", "max_length", "starts", "target" (null until fitted), "target_given"}.
  [[nodiscard]] json to_json() const {
    return {{"kind", kind},
            {"initial_length", initial_length_},
            {"stride", stride_},
            {"max_length", max_length_},
            {"starts", starts_ == chunk_starts::valid ? "valid" : "every_step"},
            {"target", target_ ? json(*target_) : json(nullptr)},
            {"target_given", target_given_}};
  }

  /// @throws format_error naming the field on a missing or malformed field or an invalid value
  [[nodiscard]] static complexity_targeted_chunker from_json(const json& j) {
    constexpr const char* where = "complexity_targeted_chunker::from_json";
    options o;
    o.initial_length = detail::get_field<index>(j, where, "initial_length");
    o.stride = detail::get_field<index>(j, where, "stride");
    o.max_length = detail::get_field<index>(j, where, "max_length");
    const auto starts = detail::get_field<std::string>(j, where, "starts");
    if (starts == "valid") o.starts = chunk_starts::valid;
    else if (starts == "every_step") o.starts = chunk_starts::every_step;
    else detail::raise<format_error>(where, ": field 'starts' is '", starts, "', expected valid or every_step");
    const bool given = detail::get_field<bool>(j, where, "target_given");
    if (!j.contains("target")) detail::raise<format_error>(where, ": field 'target' is missing");
    std::optional<double> target;
    if (!j["target"].is_null()) {
      target = detail::get_field<double>(j, where, "target");
      check_target(*target, where, format_error_tag{});
    } else if (given) {
      detail::raise<format_error>(where, ": field 'target' is null but 'target_given' is true");
    }
    if (o.max_length < 1) detail::raise<format_error>(where, ": field 'max_length' is ", o.max_length,
                                                      ", expected at least 1");
    complexity_targeted_chunker k;
    try {
      k = complexity_targeted_chunker(o);
    } catch (const invalid_input& e) {
      detail::raise<format_error>(where, ": ", e.what());
    }
    k.target_ = target;
    k.target_given_ = given;
    return k;
  }

  friend bool operator==(const complexity_targeted_chunker&, const complexity_targeted_chunker&) = default;

 private:
  struct invalid_input_tag {};
  struct format_error_tag {};
  template <class Tag>
  static void check_target(double c, const char* where, Tag) {
    if (std::isfinite(c) && c > 0) return;
    if constexpr (std::same_as<Tag, format_error_tag>)
      detail::raise<format_error>(where, ": field 'target' is ", c, ", expected a finite value > 0");
    else
      detail::raise<invalid_input>(where, ": target is ", c, ", expected a finite value > 0");
  }

  index initial_length_ = 10;
  index stride_ = 1;
  index max_length_ = default_max_length_factor * 10;
  chunk_starts starts_ = chunk_starts::valid;
  std::optional<double> target_;
  bool target_given_ = false;
};

static_assert(Chunker<complexity_targeted_chunker>);

namespace detail {

/// Checks that an episode handed to the chunker is non-empty and finite (the tokenizer checks raw data, but the
/// chunker is public on its own). `which` names the episode within a dataset.
inline void check_targeted_episode(const Eigen::Ref<const matrix_d>& episode, const char* where,
                                   std::optional<std::size_t> which = std::nullopt) {
  const std::string name = which ? concat("episode ", *which) : std::string("episode");
  if (episode.rows() < 1 || episode.cols() < 1)
    raise<invalid_input>(where, ": ", name, " is ", episode.rows(), "x", episode.cols(),
                         ", expected at least 1 step and 1 dimension");
  for (index r = 0; r < episode.rows(); ++r)
    for (index c = 0; c < episode.cols(); ++c)
      if (!std::isfinite(episode(r, c))) [[unlikely]]
        raise<invalid_input>(where, ": ", name, " row ", r, " dim ", c, " is ", episode(r, c),
                             ", expected a finite value");
}

/// Algorithm 1 Part II for one start, given the complexity of the window [t, t + h) as `count(h)`. `bound(h)` is
/// an upper bound on count(h) (never below it); when it is below C the length is skipped without counting, and
/// count(h − 1) is computed later only if h turns out to be the first length to reach C.
template <class Count, class Bound>
[[nodiscard]] index targeted_length(double target, index max_length, Count&& count, Bound&& bound) {
  index previous = 0;  // complexity(0) = 0, Algorithm 1 line 17
  bool previous_known = true;
  for (index h = 1; h <= max_length; ++h) {
    if (static_cast<double>(bound(h)) < target) {
      previous_known = false;  // complexity(h) < C for certain; its value matters only if h + 1 reaches C
      continue;
    }
    const index current = count(h);
    if (static_cast<double>(current) >= target) {
      if (!previous_known) previous = count(h - 1);  // h >= 2 here: h = 1 always has previous_known
      // Strict <: on a tie, H − 1 (the shorter chunk) wins, Algorithm 1 line 29. Never an empty chunk.
      const bool keep = std::abs(static_cast<double>(current) - target) < std::abs(static_cast<double>(previous) - target);
      return keep ? h : std::max<index>(h - 1, 1);
    }
    previous = current;
    previous_known = true;
  }
  return max_length;  // the target is out of reach within max_length rows: the documented cap
}

/// The literal Algorithm 1 Part II, kept as the reference the fast path is tested and benchmarked against: for
/// every start, extract the window of every H = 1, 2, … (padded) and recount its complexity with `measure`.
/// @throws invalid_input like complexity_targeted_chunker::windows
template <class F>
[[nodiscard]] std::vector<window> naive_targeted_windows(const complexity_targeted_chunker& k,
                                                         const Eigen::Ref<const matrix_d>& episode,
                                                         const F& measure) {
  constexpr const char* where = "complexity_targeted_chunker::windows";
  if (!k.target())
    raise<invalid_input>(where, ": no target complexity (call fit, as the tokenizer does, or give options.target)");
  check_targeted_episode(episode, where);
  const double target = *k.target();
  std::vector<window> out;
  for (const index t : k.starts(episode.rows())) {
    const auto count = [&](index h) {
      const matrix_d chunk = extract_window<double>(episode, {t, h});
      return static_cast<index>(measure(chunk));
    };
    const auto no_bound = [](index) { return std::numeric_limits<index>::max(); };  // never skip a length
    out.push_back({t, targeted_length(target, k.max_length(), count, no_bound)});
  }
  return out;
}

/// The literal Algorithm 1 Part I: mean complexity over the chunks of the initial length at every valid start.
template <class F>
[[nodiscard]] double naive_targeted_calibration(index initial_length, const dataset<double>& normalized,
                                                const F& measure) {
  std::int64_t sum = 0, n = 0;
  const fixed_chunker calibration(initial_length, 1);
  for (const auto& episode : normalized)
    for (const window w : calibration.windows(episode.rows())) {
      sum += static_cast<std::int64_t>(measure(extract_window<double>(episode, w)));
      ++n;
    }
  return static_cast<double>(sum) / static_cast<double>(n);
}

/// A measure that exposes the tokenizer's dct2 transform and scale_round quantizer (the tokenizer's
/// complexity_measure), which the fast path needs to bound and count coefficients itself.
template <class F>
concept dct_round_measure = requires(const F& f, const Eigen::Map<const matrix_d>& view) {
  { f.transform() } -> std::convertible_to<const dct2&>;
  { f.quantizer() } -> std::convertible_to<const scale_round&>;
  { f(view) } -> std::convertible_to<index>;
};

/// Eigenvalues μ_k = 4 sin²(πk / 2h), k in [0, h), of the path-graph Laplacian (the second-difference operator with
/// reflecting ends), which the orthonormal DCT-II diagonalises: for a chunk column x with coefficients X,
///   Σ_k μ_k X_k² = Σ_n (x_{n+1} − x_n)²   and   Σ_k μ_k² X_k² = ‖L x‖²,
/// with (Lx)_0 = x_0 − x_1, (Lx)_n = 2x_n − x_{n−1} − x_{n+1}, (Lx)_{h−1} = x_{h−1} − x_{h−2}. Cached per h.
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

/// Counts the non-zero symbols of round(γ · DCT-II(window)) for windows [t, t + h) of one (padded) episode, exactly
/// as `scale_round::count_nonzero(dct2::forward(window))` does, without copying windows; and bounds the count of
/// every window [t, t + h'), h' ≤ h, from above in O(D) without computing coefficients.
///
/// Why the count is identical to the measure's: a coefficient computed here, X̃ (another summation order, the
/// same cached dct2 basis), and the measure's X are both within `err` of the exact coefficient (the standard
/// dot-product bound, basis rounding included). A symbol is non-zero iff |fl(γX)| > 0.5, so X̃ decides it whenever
/// |γX̃| is more than 2γ·err from 0.5; otherwise `count` returns −1 and the caller asks the measure itself.
/// The bounds rest on exact identities of the orthonormal DCT-II of a column x (see laplacian_eigenvalues):
///   Σ_k X_k² = Σ x²,   Σ_k μ_k X_k² = Σ (Δx)²,   Σ_k μ_k² X_k² = ‖Lx‖²,   μ_k increasing in k.
/// A non-zero symbol needs |X_k| > τ = 0.5/(γ(1 + u)) − err, so at most ⌊R/(w_{k0} τ²)⌋ rows k ≥ k0 are non-zero
/// when Σ_{k≥k0} w_k X_k² ≤ R (w = 1, μ or μ²). Energies come from prefix sums with margins covering their
/// rounding; rows already computed are subtracted from them, so a dimension stops as soon as its remaining rows
/// are provably zero (for smooth actions, after one or two rows).
class dct_window_counter {
 public:
  /// @param episode  N×D normalized episode
  /// @param rows     rows to prepare, ≥ N (the last start plus the longest window); rows ≥ N repeat row N − 1
  /// @param scale    γ of the scale_round quantizer
  dct_window_counter(const Eigen::Ref<const matrix_d>& episode, index rows, double scale)
      : d_(episode.cols()), rows_(std::max(rows, episode.rows())), scale_(scale) {
    const index n = episode.rows();
    padded_.resize(rows_, d_);
    padded_.topRows(n) = episode;
    for (index r = n; r < rows_; ++r) padded_.row(r) = episode.row(n - 1);
    columns_ = padded_.transpose();  // row c = dimension c over time, contiguous for the dot products
    max_abs_ = padded_.cwiseAbs().maxCoeff();
    // Prefix sums, one row per time so that a window's D values are adjacent: of x, x², (Δx)² and (Δ²x)².
    ps_.setZero(rows_ + 1, d_);
    p0_.setZero(rows_ + 1, d_);
    p1_.setZero(rows_ + 1, d_);
    p2_.setZero(rows_ + 1, d_);
    for (index i = 0; i < rows_; ++i) {
      for (index c = 0; c < d_; ++c) {
        const double x = padded_(i, c);
        const double d1 = i + 1 < rows_ ? padded_(i + 1, c) - x : 0.0;
        const double d2 = i + 2 < rows_ ? padded_(i + 2, c) - 2.0 * padded_(i + 1, c) + x : 0.0;
        ps_(i + 1, c) = ps_(i, c) + x;
        p0_(i + 1, c) = p0_(i, c) + x * x;
        p1_(i + 1, c) = p1_(i, c) + d1 * d1;
        p2_(i + 1, c) = p2_(i, c) + d2 * d2;
      }
    }
    // Rounding of a window's energy: the prefix sums' (≤ rows·u·their total, twice for a difference) plus each
    // difference term's (≤ 64·u·max|x|² per term, added per window length as length_info::term).
    const double f = 8.0 * static_cast<double>(rows_ + 4) * unit_roundoff;
    margin_.resize(4, d_);
    for (index c = 0; c < d_; ++c) {
      margin_(0, c) = f * p0_(rows_, c);
      margin_(1, c) = f * p1_(rows_, c);
      margin_(2, c) = f * p2_(rows_, c);
      margin_(3, c) = f * padded_.col(c).cwiseAbs().sum();  // the mean row computed from the prefix sums of x
    }
    lengths_.resize(static_cast<std::size_t>(rows_ + 1));
    const auto ds = static_cast<std::size_t>(d_);
    e0_.resize(ds);
    e1_.resize(ds);
    e2_.resize(ds);
    bound_.resize(ds);
    even_.resize(static_cast<std::size_t>(rows_ / 2 + 1));
    odd_.resize(static_cast<std::size_t>(rows_ / 2 + 1));
  }

  [[nodiscard]] index rows() const noexcept { return rows_; }
  [[nodiscard]] index dims() const noexcept { return d_; }
  /// Coefficient rows beyond the mean the last count computed (its cost, to choose between it and the measure).
  [[nodiscard]] index rows_used() const noexcept { return rows_used_; }

  /// The window [t, t + h) as a view of the padded episode (what the measure is called on when in doubt).
  [[nodiscard]] Eigen::Map<const matrix_d> view(index t, index h) const {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    return {padded_.data() + t * d_, h, d_};
  }

  /// An upper bound on the count of every window [t, t + h'), 1 ≤ h' ≤ h (never below the measure's count), so
  /// non-decreasing in h. The energies grow with the window and the weights 1/(μ_k τ²) grow with h, so the bound
  /// at h covers the shorter windows; ‖Lx‖²'s end term is replaced by a bound monotone in h:
  /// (Δx)²_{t+h'−2} ≤ 2(Δx)²_t + 2(h'−2)·Σ(Δ²x)² (Cauchy–Schwarz), so ‖Lx‖² ≤ 3(Δx)²_t + (2h − 1)·Σ(Δ²x)².
  [[nodiscard]] index upper_bound(index t, index h) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    if (h == 1) return d_;  // one coefficient per dimension
    const length_info& g = info(h);
    const index d = d_;
    const double* a1 = p1_.data() + t * d;
    const double* b1 = p1_.data() + (t + h - 1) * d;
    const double* a2 = p2_.data() + t * d;
    const double* b2 = p2_.data() + (t + std::max<index>(h - 2, 0)) * d;
    const double* x = padded_.data() + t * d;
    const double grow = static_cast<double>(2 * h - 1);
    for (index c = 0; c < d; ++c) {
      const auto cs = static_cast<std::size_t>(c);
      const double first = x[d + c] - x[c];
      e1_[cs] = std::max(b1[c] - a1[c], 0.0) + margin_(1, c) + g.term;
      e2_[cs] = 3.0 * first * first * (1.0 + 4.0 * unit_roundoff) +
                grow * (std::max(b2[c] - a2[c], 0.0) + margin_(2, c) + g.term);
      bound_[cs] = static_cast<std::int32_t>(h);
    }
    // Rows below k0 may all be non-zero; rows from k0 on are bounded by the energies. A few k0 suffice: a looser
    // choice only weakens the bound.
    const index last = std::min<index>(h - 1, 8);
    const double cap = static_cast<double>(h);
    for (index k0 = 1; k0 <= last; ++k0) {
      const double w1 = g.iw1[static_cast<std::size_t>(k0)], w2 = g.iw2[static_cast<std::size_t>(k0)];
      const auto k0i = static_cast<std::int32_t>(k0);
      for (std::size_t c = 0; c < static_cast<std::size_t>(d); ++c) {
        const double v = std::min(std::min(e1_[c] * w1, e2_[c] * w2), cap);
        bound_[c] = std::min(bound_[c], k0i + static_cast<std::int32_t>(v));  // v ≥ 0: truncation is ⌊v⌋
      }
    }
    index total = 0;
    for (std::size_t c = 0; c < static_cast<std::size_t>(d); ++c) total += bound_[c];
    return total;
  }

  /// The exact count the measure gives for the window, or −1 if a coefficient is within rounding distance of a
  /// quantization boundary (then only the measure itself can say).
  [[nodiscard]] index count(index t, index h) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    const length_info& g = info(h);
    const index d = d_;
    const double* s_a = ps_.data() + t * d;
    const double* s_b = ps_.data() + (t + h) * d;
    const double* q_a = p0_.data() + t * d;
    const double* q_b = p0_.data() + (t + h) * d;
    const double* a1 = p1_.data() + t * d;
    const double* b1 = p1_.data() + (t + std::max<index>(h - 1, 0)) * d;
    const double* a2 = p2_.data() + t * d;
    const double* b2 = p2_.data() + (t + std::max<index>(h - 2, 0)) * d;
    const double* x = padded_.data() + t * d;
    const double* y = padded_.data() + (t + std::max<index>(h - 2, 0)) * d;
    const double b00 = g.basis[0];
    const double tight = 1.0 + 8.0 * unit_roundoff, loose = 1.0 - 8.0 * unit_roundoff;
    index total = 0;
    bool unsure = false;
    rows_used_ = 0;
    // Pass 1, every dimension: row 0 (the mean, b_00 Σx from the prefix sums; dct2's row 0 is the constant
    // √(1/h)) and what it leaves of Σx², which bounds rows 1.. (Parseval).
    const double term = g.term;
    for (index c = 0; c < d; ++c) {
      const double x0 = (s_b[c] - s_a[c]) * b00;
      const double err0 = g.err + margin_(3, c) * b00;
      const double v0 = std::abs(scale_ * x0), gap0 = 2.0 * scale_ * err0;
      const bool nonzero = v0 > (0.5 + gap0) * tight;
      unsure |= !nonzero && v0 >= (0.5 - gap0) * loose;
      total += nonzero ? 1 : 0;
      const double l0 = std::max(0.0, std::abs(x0) - err0);
      e0_[static_cast<std::size_t>(c)] = std::max(q_b[c] - q_a[c], 0.0) + margin_(0, c) + term - l0 * l0;
    }
    if (unsure) return -1;
    if (h == 1) return total;

    // Pass 2, only the dimensions whose rows 1.. are not provably zero by Parseval: the difference energies, then
    // row by row until the rest is provably zero.
    const double w0 = g.iw0;
    const index half = h / 2;
    const bool middle = (h % 2) != 0;  // odd rows vanish at the middle sample (up to basis rounding, in err)
    for (index c = 0; c < d; ++c) {
      double r0 = e0_[static_cast<std::size_t>(c)];
      if (r0 * w0 < 1.0) continue;  // no row beyond the mean can reach a non-zero symbol
      const double first = x[d + c] - x[c], end = y[d + c] - y[c];
      double r1 = std::max(b1[c] - a1[c], 0.0) + margin_(1, c) + term;
      double r2 = (first * first + end * end) * (1.0 + 4.0 * unit_roundoff) + std::max(b2[c] - a2[c], 0.0) +
                  margin_(2, c) + term;
      const double* col = columns_.row(c).data() + t;
      bool folded = false;
      for (index k = 1; k < h; ++k) {
        const auto ks = static_cast<std::size_t>(k);
        // At most ⌊min(...)⌋ of rows k.. are non-zero; below 1: none, this dimension is done.
        if (std::min(std::min(r0 * w0, r1 * g.iw1[ks]), r2 * g.iw2[ks]) < 1.0) break;
        ++rows_used_;
        if (!folded) {
          // The basis is even (k even) or odd (k odd) about the middle: fold the window once, half the products.
          for (index n = 0; n < half; ++n) {
            even_[static_cast<std::size_t>(n)] = col[n] + col[h - 1 - n];
            odd_[static_cast<std::size_t>(n)] = col[n] - col[h - 1 - n];
          }
          folded = true;
        }
        const double* b = g.basis + k * h;
        double xk = dot(b, (k % 2 == 0) ? even_.data() : odd_.data(), half);
        if (middle && k % 2 == 0) xk += b[half] * col[half];
        const double v = std::abs(scale_ * xk);
        if (v > g.decide_hi) ++total;
        else if (v >= g.decide_lo) return -1;  // too close to ±0.5 to tell how the measure's rounding falls
        // Remove what this row certainly holds from each energy; the rest bounds the rows after it.
        const double lo = std::max(0.0, std::abs(xk) - g.err);
        const double l2 = lo * lo, mk = g.mu[ks];
        r0 -= l2;
        r1 -= mk * l2;
        r2 -= mk * mk * l2;
      }
    }
    return total;
  }

 private:
  static constexpr double unit_roundoff = std::numeric_limits<double>::epsilon() / 2;

  // Everything that depends on the window length only (for this episode's max|x|).
  struct length_info {
    bool ready = false;
    const double* basis = nullptr;  // dct2's cached h×h basis, row-major, row k = frequency k
    const double* mu = nullptr;     // μ_k
    double err = 0;        // bound on |computed − exact| for any coefficient of a window of this length
    double term = 0;       // rounding of one window energy's difference terms
    double decide_hi = 0;  // |γX̃| above: the measure's symbol is non-zero
    double decide_lo = 0;  // |γX̃| below: the measure's symbol is zero
    double iw0 = 0;        // slack/τ²
    std::vector<double> iw1, iw2;  // slack/(μ_k τ²), slack/(μ_k² τ²); +inf at k = 0
  };

  const length_info& info(index h) {
    length_info& g = lengths_[static_cast<std::size_t>(h)];
    if (g.ready) return g;
    const double u = unit_roundoff, hd = static_cast<double>(h);
    g.basis = dct2::basis<double>(h).data();
    const auto& mu = laplacian_eigenvalues(h);
    g.mu = mu.data();
    g.err = 2.0 * (hd + 8.0) * u * std::sqrt(2.0 * hd) * max_abs_;
    g.term = 64.0 * (hd + 4.0) * u * max_abs_ * max_abs_;
    const double tau = std::max(0.0, 0.5 / (scale_ * (1.0 + u)) - g.err);
    const double gap = 2.0 * scale_ * g.err;
    g.decide_hi = (0.5 + gap) * (1.0 + 8.0 * u);
    g.decide_lo = (0.5 - gap) * (1.0 - 8.0 * u);
    // The slack covers the relative rounding of μ, of the products and of the running residuals (all ≪ 1e-12).
    const double slack = 1.0 + 1e-12, tau2 = tau * tau;
    const double inf = std::numeric_limits<double>::infinity();
    g.iw0 = tau2 > 0 ? slack / tau2 : inf;
    g.iw1.assign(static_cast<std::size_t>(h), inf);
    g.iw2.assign(static_cast<std::size_t>(h), inf);
    for (std::size_t k = 1; k < static_cast<std::size_t>(h); ++k) {
      const double w = mu[k] * tau2;
      g.iw1[k] = w > 0 ? slack / w : inf;
      g.iw2[k] = w * mu[k] > 0 ? slack / (w * mu[k]) : inf;
    }
    g.ready = true;
    return g;
  }

  [[nodiscard]] static double dot(const double* a, const double* b, index n) noexcept {
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    index i = 0;
    for (; i + 4 <= n; i += 4) {
      s0 += a[i] * b[i];
      s1 += a[i + 1] * b[i + 1];
      s2 += a[i + 2] * b[i + 2];
      s3 += a[i + 3] * b[i + 3];
    }
    for (; i < n; ++i) s0 += a[i] * b[i];
    return (s0 + s1) + (s2 + s3);
  }

  index d_;
  index rows_;
  double scale_;
  double max_abs_ = 0;
  matrix_d padded_;   // rows_×D, rows past the episode repeat its last action
  matrix_d columns_;  // D×rows_, the same data one dimension per row
  matrix_d ps_, p0_, p1_, p2_;  // (rows_ + 1)×D prefix sums of x, x², (Δx)², (Δ²x)²
  matrix_d margin_;             // 4×D absolute margins (x², (Δx)², (Δ²x)², |x| for the mean row)
  std::vector<length_info> lengths_;  // by window length, built on first use
  std::vector<double> e0_, e1_, e2_;  // per-dimension scratch
  std::vector<std::int32_t> bound_;
  std::vector<double> even_, odd_;    // a folded window column: x_n + x_{h−1−n}, x_n − x_{h−1−n}
  index rows_used_ = 0;
};

/// The fast path: identical windows to naive_targeted_windows for a dct2 (full) + scale_round measure.
/// Per start, the longest prefix of lengths that provably stays below C is found with a few calls to the monotone
/// bound, searching from the previous start's (neighbouring windows have similar complexity); lengths after it are
/// counted exactly.
template <class F>
[[nodiscard]] std::vector<window> fast_targeted_windows(const complexity_targeted_chunker& k,
                                                        const Eigen::Ref<const matrix_d>& episode, const F& measure) {
  const auto starts = k.starts(episode.rows());
  const double target = *k.target();
  const index longest = k.max_length();
  dct_window_counter counter(episode, starts.back() + longest, measure.quantizer().scale());
  std::vector<window> out;
  out.reserve(starts.size());
  index skip = 0;  // every length ≤ skip provably stays below C (0: none)
  for (const index t : starts) {
    const auto below = [&](index h) { return h == 0 || static_cast<double>(counter.upper_bound(t, h)) < target; };
    skip = std::min(skip, longest);
    if (below(skip)) {
      while (skip < longest && below(skip + 1)) ++skip;
    } else {
      do --skip;
      while (!below(skip));
    }
    // Noisy windows need most coefficient rows: then the measure's own (vectorized, full) transform is cheaper than
    // counting row by row here, and equally exact. Decided per start from the previous count's cost.
    bool dense = false;
    const auto count = [&](index h) {
      if (!dense) {
        const index c = counter.count(t, h);
        dense = counter.rows_used() * 4 > h * counter.dims();
        if (c >= 0) return c;
      }
      return static_cast<index>(measure(counter.view(t, h)));
    };
    const index known = skip;
    const auto bound = [known](index h) { return h <= known ? index{0} : std::numeric_limits<index>::max(); };
    out.push_back({t, targeted_length(target, longest, count, bound)});
  }
  return out;
}

}  // namespace detail

template <class F>
void complexity_targeted_chunker::fit(const dataset<double>& normalized, const F& measure) {
  constexpr const char* where = "complexity_targeted_chunker::fit";
  if (target_given_) return;  // a given target is kept; nothing to calibrate
  if (normalized.empty()) detail::raise<invalid_input>(where, ": the dataset has no episodes");
  for (std::size_t e = 0; e < normalized.size(); ++e) detail::check_targeted_episode(normalized[e], where, e);
  double c = 0;
  if constexpr (detail::dct_round_measure<F>) {
    if (!measure.transform().truncated()) {
      std::int64_t sum = 0, n = 0;
      const fixed_chunker calibration(initial_length_, 1);
      for (const auto& episode : normalized) {
        const auto ws = calibration.windows(episode.rows());
        detail::dct_window_counter counter(episode, ws.back().start + initial_length_, measure.quantizer().scale());
        for (const window w : ws) {
          const index k = counter.count(w.start, w.length);
          sum += k >= 0 ? k : static_cast<index>(measure(counter.view(w.start, w.length)));
          ++n;
        }
      }
      c = static_cast<double>(sum) / static_cast<double>(n);
    } else {
      c = detail::naive_targeted_calibration(initial_length_, normalized, measure);
    }
  } else {
    c = detail::naive_targeted_calibration(initial_length_, normalized, measure);
  }
  if (!(c > 0))
    detail::raise<invalid_input>(where, ": the calibrated target complexity is ", c, " (every chunk of ",
                                 initial_length_, " steps quantizes to zeros), expected > 0; give options.target");
  target_ = c;
}

template <class F>
std::vector<window> complexity_targeted_chunker::windows(const Eigen::Ref<const matrix_d>& episode,
                                                         const F& measure) const {
  constexpr const char* where = "complexity_targeted_chunker::windows";
  if (!target_)
    detail::raise<invalid_input>(where, ": no target complexity (call fit, as the tokenizer does, or give options.target)");
  if constexpr (detail::dct_round_measure<F>) {
    if (!measure.transform().truncated()) {
      detail::check_targeted_episode(episode, where);
      return detail::fast_targeted_windows(*this, episode, measure);
    }
  }
  return detail::naive_targeted_windows(*this, episode, measure);
}

/// How many actions the chunk decoded from `code` holds, without rendering it — what a robot runtime needs to
/// schedule a variable-length (Stable-FAST) chunk: the codec's symbol count divided by D gives the coefficient rows,
/// and the transform's natural length for them is H. Agrees with `tok.decode(code).rows()` in strict mode.
/// Never throws on bad code (model output is untrusted): a reason says what is wrong.
/// @see tokenizer::try_decode (the same checks, the same messages' content)
template <class Tokenizer>
[[nodiscard]] result<index> try_actions_in(const Tokenizer& tok,
                                           std::span<const typename Tokenizer::code_value> code) {
  if (!tok.fitted()) return fail("actions_in: the tokenizer is not fitted (call fit or load first)");
  const index d = tok.dims();
  if (d < 1) return fail("actions_in: the action dimension is unknown (the tokenizer accepts any D)");
  auto symbols = tok.codec().try_decode(code);
  if (!symbols) return failure{symbols.reason()};
  const auto count = static_cast<index>(symbols.value().size());
  if (count == 0 || count % d != 0)
    return fail("actions_in: the code decodes to ", count, " symbols, expected a positive multiple of D = ", d, " (",
                code.size(), " code values)");
  const index h = tok.transform().natural_length(count / d);
  if (h < 1)
    return fail("actions_in: the transform renders any length (", count / d,
                " coefficient rows do not fix the chunk length)");
  return h;
}

/// try_actions_in, throwing decode_error with the reason.
template <class Tokenizer>
[[nodiscard]] index actions_in(const Tokenizer& tok, std::span<const typename Tokenizer::code_value> code) {
  return try_actions_in(tok, code).value();
}

}  // namespace acttok
