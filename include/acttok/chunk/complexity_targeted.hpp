// SPDX-License-Identifier: Apache-2.0
// acttok: Stable-FAST's complexity-targeted chunker (variable H, a near-constant count of non-zero coefficients).
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/parallel.hpp"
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

#if defined(__GNUC__) || defined(__clang__)
#define ACTTOK_CHUNK_INLINE [[gnu::always_inline]] inline
#else
#define ACTTOK_CHUNK_INLINE inline
#endif
// Before a loop over the dimensions of buffers that never overlap: GCC ignores __restrict on local pointers in an
// inlined member function, and with more than ten run-time alias checks it would leave the loop scalar. (Clang's
// equivalent, vectorize(assume_safety), fails the build with -Wpass-failed where it cannot vectorize at -O2.)
#if defined(__GNUC__) && !defined(__clang__)
#define ACTTOK_CHUNK_NO_ALIAS _Pragma("GCC ivdep")
#else
#define ACTTOK_CHUNK_NO_ALIAS
#endif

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
/// the lengths whose complexity provably stays below C (energy bounds from the DCT-II's diagonalisation of the
/// second-difference operator: j non-zero rows above the mean need the j lowest weights' worth of each energy;
/// monotone in H, so a few evaluations per start cover all short lengths; lengths with H·D < C need none), then
/// grow all of an episode's starts level by level: the windows of one length are counted together, their columns
/// side by side in one vectorized product per block of coefficient rows (long windows of wide actions stop as soon
/// as their count is provably below C or exact; the others are computed whole, which is cheaper there;
/// detail::dct_window_counter::count_batch). A coefficient too close to a rounding boundary to decide is recounted by
/// the measure. The padded rows and prefix sums are prepared only as far as windows reach, and buffers live on in the
/// thread (no allocation per episode beyond the result). The windows are identical to the literal algorithm's
/// (`detail::naive_targeted_windows`, which any other measure uses); bench_chunking times three ways on the shared
/// datasets at levels 1–4 (docs/performance.md): against the literal algorithm with every window's DCT planned
/// afresh and against the same algorithm on dct2's cached plans. What bounds it: the lengths between the provable skip (40–83% of the crossing length) and the crossing have counts within a
/// factor 2 of C, which the energy bounds do not separate from C, so their low-frequency rows must be computed; at
/// levels 1–2 a fixed cost per start and per episode remains.
/// @see the Stable-FAST paper, §4, Algorithm 1, Appendix D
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
  /// @param threads     episodes are counted on this many threads (0: all hardware threads); C does not depend on it
  /// @throws invalid_input on an empty dataset, an empty episode, non-finite values, or a calibrated C of 0 (every
  ///         chunk quantizes to zeros: no length can target it)
  template <class F>
  void fit(const dataset<double>& normalized, const F& measure, unsigned threads = 0);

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
  if (const auto at = first_non_finite(episode)) [[unlikely]]
    raise<invalid_input>(where, ": ", name, " row ", at->first, " dim ", at->second, " is ",
                         episode(at->first, at->second), ", expected a finite value");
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

/// What the counters need of one window length, whatever the episode: dct2's cached basis, the Laplacian's
/// eigenvalues and the basis folded for count_batch. Cached per h like the basis (thread-safe, built once).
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

/// Counts the non-zero symbols of round(γ · DCT-II(window)) for windows [t, t + h) of one (padded) episode, exactly
/// as `scale_round::count_nonzero(dct2::forward(window))` does, without copying windows one by one; and bounds the
/// count of every window [t, t + h'), h' ≤ h, from above in O(D) without computing coefficients.
///
/// Why a count is identical to the measure's: a coefficient computed here, X̃ (another summation order, the
/// same cached dct2 basis), and the measure's X are both within `err` of the exact coefficient (the standard
/// dot-product bound, basis rounding included). A symbol is non-zero iff |fl(γX)| > 0.5, so X̃ decides it whenever
/// |γX̃| is more than 2γ·err from 0.5; otherwise the window is reported unsure and the caller asks the measure.
/// The bounds rest on exact identities of the orthonormal DCT-II of a column x (see laplacian_eigenvalues):
///   Σ_k X_k² = Σ x²,   Σ_k μ_k X_k² = Σ (Δx)²,   Σ_k μ_k² X_k² = ‖Lx‖²,   μ_k increasing in k.
/// A non-zero symbol needs |X_k| > τ = 0.5/(γ(1 + u)) − err, so at most ⌊R/(w_{k0} τ²)⌋ rows k ≥ k0 are non-zero
/// when Σ_{k≥k0} w_k X_k² ≤ R (w = 1, μ or μ²). Energies come from prefix sums with margins covering their
/// rounding; rows already computed are subtracted from them (by a lower bound on each |X|), so a window stops as
/// soon as its remaining rows are provably zero (for smooth actions, after a few rows).
class dct_window_counter {
 public:
  /// @param episode  N×D normalized episode
  /// @param rows     rows it may be asked about, ≥ N (the last start plus the longest window); rows ≥ N repeat row
  ///                 N − 1. They are prepared on first use (a window that stops early never pays for the rest).
  /// @param scale    γ of the scale_round quantizer
  dct_window_counter(const Eigen::Ref<const matrix_d>& episode, index rows, double scale) {
    reset(episode, rows, scale);
  }
  /// An empty counter, to be reset before use (a reused counter keeps its buffers: no allocation per episode).
  dct_window_counter() = default;

  /// Prepares the counter for another episode (as the constructor).
  void reset(const Eigen::Ref<const matrix_d>& episode, index rows, double scale) {
    d_ = episode.cols();
    n_ = episode.rows();
    rows_ = std::max(rows, n_);
    scale_ = scale;
    half_step_ = 0.5 / (scale * (1.0 + unit_roundoff));
    const index d = d_;
    const auto ds = static_cast<std::size_t>(d);
    padded_.resize(static_cast<std::size_t>(rows_ * d));
    for (index r = 0; r < n_; ++r) {
      const double* from = episode.data() + r * episode.outerStride();  // a row: D adjacent values
      std::copy(from, from + d, padded_.data() + r * d);
    }
    for (auto* v : {&ps_, &p0_, &p1_, &p2_}) {
      v->resize(static_cast<std::size_t>((rows_ + 1) * d));
      std::fill_n(v->data(), ds, 0.0);  // the sums before row 0
    }
    abs_sum_.assign(ds, 0.0);
    margin_.resize(4 * ds);
    // Padding repeats row N − 1, so the episode's rows hold every value's magnitude: max|x| (and every length's
    // rounding bounds, length_info) do not depend on how many rows get prepared.
    max_abs_ = episode.cwiseAbs().maxCoeff();
    prepared_ = 0;
    ++epoch_;
    if (lengths_.size() < static_cast<std::size_t>(rows_ + 1)) lengths_.resize(static_cast<std::size_t>(rows_ + 1));
    e0_.resize(ds);
    e1_.resize(ds);
    e2_.resize(ds);
    prepare_to(std::min(rows_, n_ + 2));
  }

  [[nodiscard]] index rows() const noexcept { return rows_; }
  [[nodiscard]] index dims() const noexcept { return d_; }

  /// The window [t, t + h) as a view of the padded episode (what the measure is called on when in doubt).
  [[nodiscard]] Eigen::Map<const matrix_d> view(index t, index h) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    prepare_to(t + h);
    return {padded_.data() + t * d_, h, d_};
  }

  /// An upper bound on the count of every window [t, t + h'), 1 ≤ h' ≤ h (never below the measure's count), so
  /// non-decreasing in h (preparing more rows only widens the rounding margins, so a later call never gives less); it
  /// stops once the bound reaches `limit` (and then returns a value ≥ limit).
  /// Per dimension: the mean row, plus at most j rows above it, where j rows need (in units of τ²) energy at
  /// least j in Σ_{k≥1} X_k² = Σx² − (Σx)²/h, at least Σ_{i≤j} μ_i in Σ μ_k X_k² = Σ(Δx)² and at least
  /// Σ_{i≤j} μ_i² in Σ μ_k² X_k² = ‖Lx‖² (the cheapest rows are the lowest, μ increasing), so the largest j
  /// meeting all three bounds the rest. Why it covers h' ≤ h: each energy only grows with the window, μ_i and τ
  /// only shrink as h grows. ‖Lx‖²'s end term is replaced by a bound monotone in h:
  /// (Δx)²_{t+h'−2} ≤ 2(Δx)²_t + 2(h'−2)·Σ(Δ²x)² (Cauchy–Schwarz), so ‖Lx‖² ≤ 3(Δx)²_t + (2h − 1)·Σ(Δ²x)².
  [[nodiscard]] index upper_bound(index t, index h, index limit = std::numeric_limits<index>::max()) {
    ACTTOK_ASSERT(t >= 0 && h >= 1 && t + h <= rows_);
    if (h == 1) return d_;  // one coefficient per dimension
    prepare_to(t + h);
    const length_info& g = info(h);
#if ACTTOK_DCT_DISPATCH
    switch (active_simd_level()) {
      case simd_level::avx512: return upper_bound_avx512(g, t, h, limit);
      case simd_level::avx2: return upper_bound_avx2(g, t, h, limit);
      default: break;
    }
#endif
    return upper_bound_impl(g, t, h, limit);
  }

  /// What count_batch knows of one window's count (the measure's): it lies in [lo, hi]. lo == hi: exact;
  /// hi < target: provably below the target (the exact value was not needed). `unsure`: a coefficient fell within
  /// rounding distance of a quantization boundary, only the measure itself can say (lo and hi are meaningless).
  struct batch_count {
    index lo = 0;
    index hi = 0;
    bool unsure = false;
  };

  /// Counts the windows [t, t + h) for every t in `starts` (one length, many starts) together: the windows'
  /// D columns side by side form one wide matrix, so every coefficient row is one vectorized product over all of
  /// them (lanes = start × dimension, whatever D is). Rows are computed in blocks from frequency 0 up, each block
  /// on the even/odd folded window; after a block, each window's decided non-zero symbols plus the energy bound on
  /// its remaining rows bracket its count. A window stops as soon as that bracket is below `target` (hi < target)
  /// or exact (no remaining row can be non-zero); the others go on with the next block, compacted. With
  /// target = 0 every count is exact (or unsure).
  ///
  /// Why it equals the measure: each coefficient here is a dot product of the cached dct2 basis with the folded
  /// window (⌈h/2⌉ terms, one rounding per folded sample): within (h/2 + 12)·u·√(2h)·max|x| of the exact
  /// coefficient, inside length_info::err like the measure's own, so |γX̃| decides the symbol outside
  /// [decide_lo, decide_hi] and marks the window unsure inside.
  void count_batch(index h, std::span<const index> starts, double target, std::span<batch_count> out) {
    ACTTOK_ASSERT(h >= 1 && out.size() >= starts.size());
    index last = 0;
    for (const index t : starts) last = std::max(last, t);
    if (!starts.empty()) prepare_to(last + h);
    // As many starts at a time as fill about 256 lanes (the scratch then stays in the L2 cache).
    const auto batch = static_cast<std::size_t>(std::max<index>(1, 256 / d_));
    for (std::size_t first = 0; first < starts.size(); first += batch) {
      const std::size_t size = std::min(batch, starts.size() - first);
      count_lanes(h, starts.subspan(first, size), target, out.subspan(first, size));
    }
  }

  static constexpr double unit_roundoff = std::numeric_limits<double>::epsilon() / 2;

 private:
  // count_batch for starts that fit in the lanes of one pass.
  void count_lanes(index h, std::span<const index> starts, double target, std::span<batch_count> out) {
    const length_info& g = info(h);
    const index nb = static_cast<index>(starts.size());
    if (nb == 0) return;
    const auto lanes = static_cast<std::size_t>(round_up_lanes(nb * d_));
    // ⌈h/2⌉ folded rows; as many coefficient rows of each parity for a window counted whole, else a block's.
    const auto rows = std::max(static_cast<std::size_t>((h + 1) / 2), static_cast<std::size_t>(max_block / 2));
    if (rows * lanes > fold_s_.size())
      for (auto* v : {&fold_s_, &fold_d_, &coef_e_, &coef_o_}) v->resize(rows * lanes);
    if (lanes > tail_.size()) {
      for (auto* v : {&r0_, &r1_, &r2_, &nonzero_, &possible_}) v->resize(lanes);
      tail_.resize(lanes);
    }
    if (starts.size() > active_.size()) active_.resize(starts.size());
#if ACTTOK_DCT_DISPATCH
    switch (active_simd_level()) {
      case simd_level::avx512: count_batch_avx512(g, h, starts, target, out); return;
      case simd_level::avx2: count_batch_avx2(g, h, starts, target, out); return;
      default: break;
    }
#endif
    count_batch_impl<2, 16>(g, h, starts, target, out);
  }

  // Prepares rows [prepared_, r) and a little beyond (geometric growth, capped at rows_): padding copies of row
  // N − 1, the prefix sums (one row per time so that a window's D values are adjacent) of x, x², (Δx)² and (Δ²x)²,
  // and the margins for the prepared extent. Differences take rows past the end as repeats of row N − 1 whatever
  // rows_ is, so a prefix sum never depends on how far the rows go (the terms a window reads lie inside it).
  void prepare_to(index r) {
    if (r <= prepared_) return;
    const index from = prepared_, to = std::min(rows_, std::max(r, prepared_ + prepared_ / 2 + 8));
    const index d = d_, n = n_;
    for (index i = std::max(from, n); i < to; ++i)
      std::copy(padded_.data() + (n - 1) * d, padded_.data() + n * d, padded_.data() + i * d);
    double* const abs_sum = abs_sum_.data();
    for (index i = from; i < to; ++i) {
      const double* __restrict x0 = padded_.data() + i * d;
      const auto at = static_cast<std::size_t>(i * d);
      const double* __restrict s0 = ps_.data() + at;
      const double* __restrict q0 = p0_.data() + at;
      const double* __restrict a0 = p1_.data() + at;
      const double* __restrict b0 = p2_.data() + at;
      double* __restrict s1 = ps_.data() + at + static_cast<std::size_t>(d);
      double* __restrict q1 = p0_.data() + at + static_cast<std::size_t>(d);
      double* __restrict a1 = p1_.data() + at + static_cast<std::size_t>(d);
      double* __restrict b1 = p2_.data() + at + static_cast<std::size_t>(d);
      if (i >= n - 1) {  // the last row and its repeats: both differences are 0, a loop without them
        ACTTOK_CHUNK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          const double x = x0[c];
          s1[c] = s0[c] + x;
          q1[c] = q0[c] + x * x;
          a1[c] = a0[c];
          b1[c] = b0[c];
          abs_sum[c] += std::abs(x);
        }
        continue;
      }
      const double* __restrict x1 = x0 + d;
      const double* __restrict x2 = i + 2 < n ? x1 + d : x1;
      ACTTOK_CHUNK_NO_ALIAS
      for (index c = 0; c < d; ++c) {
        const double x = x0[c];
        const double d1 = x1[c] - x;
        const double d2 = x2[c] - 2.0 * x1[c] + x;
        s1[c] = s0[c] + x;
        q1[c] = q0[c] + x * x;
        a1[c] = a0[c] + d1 * d1;
        b1[c] = b0[c] + d2 * d2;
        abs_sum[c] += std::abs(x);
      }
    }
    prepared_ = to;
    // Rounding of a window's energy: the prefix sums' (≤ rows·u·their total, twice for a difference) plus each
    // difference term's (≤ 64·u·max|x|² per term, added per window length as length_info::term); and of Σx. The
    // totals grow with the extent, so the margins cover every window inside it.
    const double f = 8.0 * static_cast<double>(to + 4) * unit_roundoff;
    const auto last = static_cast<std::size_t>(to * d), ds = static_cast<std::size_t>(d);
    for (std::size_t c = 0; c < ds; ++c) {
      margin_[c] = f * p0_[last + c];
      margin_[ds + c] = f * p1_[last + c];
      margin_[2 * ds + c] = f * p2_[last + c];
      margin_[3 * ds + c] = f * abs_sum[c];
    }
  }

  // What depends on the window length for this episode's max|x| (scalars; the geometry is shared).
  struct length_info {
    std::uint64_t epoch = 0;  // the reset it was built for
    const dct_length_geometry* geometry = nullptr;
    double err = 0;        // bound on |computed − exact| for any coefficient of a window of this length
    double term = 0;       // rounding of one window energy's difference terms
    double decide_hi = 0;  // |γX̃| above: the measure's symbol is non-zero
    double decide_lo = 0;  // |γX̃| below: the measure's symbol is zero
    double iw0 = 0;        // slack/τ² (+∞ when τ is 0: nothing can be bounded)
    // slack/(μ_k τ²) and slack/(μ_k² τ²), k ≥ 1 (one more rounding than a table: inside the slack)
    [[nodiscard]] double w1(index k) const noexcept { return iw0 / geometry->mu[k]; }
    [[nodiscard]] double w2(index k) const noexcept { return iw0 / geometry->mu[k] / geometry->mu[k]; }
  };

  const length_info& info(index h) {
    length_info& g = lengths_[static_cast<std::size_t>(h)];
    if (g.epoch == epoch_) return g;
    const double u = unit_roundoff;
    g.geometry = &dct_length_geometry::of(h);
    g.err = g.geometry->err_unit * max_abs_;
    g.term = g.geometry->term_unit * max_abs_ * max_abs_;
    const double tau = std::max(0.0, half_step_ - g.err);
    const double gap = 2.0 * scale_ * g.err;
    g.decide_hi = (0.5 + gap) * (1.0 + 8.0 * u);
    g.decide_lo = (0.5 - gap) * (1.0 - 8.0 * u);
    // The slack covers the relative rounding of μ, of the products and of the running residuals (all ≪ 1e-12).
    const double slack = 1.0 + 1e-12, tau2 = tau * tau;
    g.iw0 = tau2 > 0 ? slack / tau2 : std::numeric_limits<double>::infinity();
    g.epoch = epoch_;
    return g;
  }

  // Rows per block double from the first block up to this (even): few checks while most windows stop early, then
  // longer products for the windows that need most rows.
  static constexpr index max_block = 16;
  // Windows are counted whole (count_batch_impl) up to this many rows, or this many times the rows per dimension of
  // a window at the target if that is more.
  static constexpr index whole_window_rows = 16;
  static constexpr index whole_window_factor = 12;
  // Lanes are padded to a multiple of 8 doubles (one AVX-512 vector, two AVX2, four SSE2).
  static constexpr index lane_pad = 8;
  [[nodiscard]] static index round_up_lanes(index m) noexcept { return (m + lane_pad - 1) / lane_pad * lane_pad; }

#if ACTTOK_DCT_DISPATCH
  [[gnu::target("avx2,fma")]] index upper_bound_avx2(const length_info& g, index t, index h, index limit) {
    return upper_bound_impl(g, t, h, limit);
  }
  [[gnu::target("avx512f,avx2,fma")]] index upper_bound_avx512(const length_info& g, index t, index h, index limit) {
    return upper_bound_impl(g, t, h, limit);
  }
  [[gnu::target("avx2,fma")]] void count_batch_avx2(const length_info& g, index h, std::span<const index> starts,
                                                     double target, std::span<batch_count> out) {
    count_batch_impl<4, 16>(g, h, starts, target, out);
  }
  [[gnu::target("avx512f,avx2,fma")]] void count_batch_avx512(const length_info& g, index h,
                                                               std::span<const index> starts, double target,
                                                               std::span<batch_count> out) {
    count_batch_impl<8, 32>(g, h, starts, target, out);
  }
#endif

  // The body of upper_bound (compiled once per instruction set: its dimension loops are plain loops the compiler
  // vectorizes at that width).
  ACTTOK_CHUNK_INLINE index upper_bound_impl(const length_info& g, index t, index h, index limit) {
    const dct_length_geometry& geo = *g.geometry;
    const index d = d_;
    // 1/h rounded: one more relative rounding in (Σx)²/h, inside its (1 − 4u) (a vector division per dimension is
    // the slowest step here).
    const double u = unit_roundoff, inv_h = 1.0 / static_cast<double>(h), iw = g.iw0;
    const double* __restrict sa = ps_.data() + t * d;
    const double* __restrict sb = ps_.data() + (t + h) * d;
    const double* __restrict qa = p0_.data() + t * d;
    const double* __restrict qb = p0_.data() + (t + h) * d;
    const double* __restrict a1 = p1_.data() + t * d;
    const double* __restrict b1 = p1_.data() + (t + h - 1) * d;
    const double* __restrict a2 = p2_.data() + t * d;
    const double* __restrict b2 = p2_.data() + (t + std::max<index>(h - 2, 0)) * d;
    const double* __restrict x = padded_.data() + t * d;
    const double* __restrict m0 = margin_.data();
    const double* __restrict m1 = m0 + d;
    const double* __restrict m2 = m0 + 2 * d;
    const double* __restrict m3 = m0 + 3 * d;
    double* __restrict f0 = e0_.data();
    double* __restrict f1 = e1_.data();
    double* __restrict f2 = e2_.data();
    const double grow = static_cast<double>(2 * h - 1), term = g.term;
    ACTTOK_CHUNK_NO_ALIAS
    for (index c = 0; c < d; ++c) {
      // Σx² − (Σx)²/h from above: Σx² rounded up, |Σx| rounded down by its margin and the subtraction's rounding.
      // max(v, 0) as v/2 + |v|/2 (exact but for subnormals, never overflows): selects on selects would keep the loop
      // from vectorizing.
      const double sum = sb[c] - sa[c];
      const double below = std::abs(sum) * (1.0 - 2.0 * u) - 2.0 * m3[c];
      const double low = 0.5 * below + 0.5 * std::abs(below);
      const double q = qb[c] - qa[c], e1 = b1[c] - a1[c], e2 = b2[c] - a2[c];
      const double sq = (q > 0.0 ? q : 0.0) + m0[c] + term;
      const double rest = sq - low * low * inv_h * (1.0 - 4.0 * u);
      f0[c] = (0.5 * rest + 0.5 * std::abs(rest)) * (1.0 + 2.0 * u) * iw;
      const double first = x[d + c] - x[c];
      f1[c] = ((e1 > 0.0 ? e1 : 0.0) + m1[c] + term) * iw;
      f2[c] = (3.0 * first * first * (1.0 + 4.0 * u) + grow * ((e2 > 0.0 ? e2 : 0.0) + m2[c] + term)) * iw;
    }
    // Rows above the mean: j is possible while j ≤ e0, Σ_{i≤j} μ_i ≤ e1 and Σ_{i≤j} μ_i² ≤ e2, each side increasing in
    // j, so the possible j form a prefix 1 … j_c and Σ_c j_c is the number of (j, c) that pass, added up one j at a
    // time over all dimensions at once (a NaN energy, when τ is 0, fails no test: j_c = h − 1).
    index total = d;
    for (index j = 1; j < h && total < limit; ++j) {
      const double jd = static_cast<double>(j), c1 = geo.cum1[static_cast<std::size_t>(j)],
                   c2 = geo.cum2[static_cast<std::size_t>(j)];
      index grew = 0;
      for (index c = 0; c < d; ++c) grew += (!(jd > f0[c]) & !(c1 > f1[c]) & !(c2 > f2[c])) ? 1 : 0;
      if (grew == 0) break;  // no dimension passes j, so none passes a larger one
      total += grew;
    }
    return total;
  }

  // The body of count_batch for W-lane vectors and R vector registers (compiled once per instruction set; the
  // lane loops are plain loops the compiler vectorizes at that width).
  template <int W, int R>
  ACTTOK_CHUNK_INLINE void count_batch_impl(const length_info& g, index h, std::span<const index> starts, double target,
                                            std::span<batch_count> out) {
    const index d = d_, nb = static_cast<index>(starts.size());
    const index hs = (h + 1) / 2, hd = h / 2;
    index lanes = round_up_lanes(nb * d);  // the row stride of every per-lane array
    double* const s = fold_s_.data();
    double* const df = fold_d_.data();
    double* const ce = coef_e_.data();
    double* const co = coef_o_.data();
    double* const r0 = r0_.data();
    double* const r1 = r1_.data();
    double* const r2 = r2_.data();
    double* const nz = nonzero_.data();
    double* const maybe = possible_.data();
    std::int32_t* const tail = tail_.data();
    index* const active = active_.data();
    const double* const x = padded_.data();
    const double term = g.term;
    const dct_length_geometry& geo = *g.geometry;
    const double grow = 1.0 + 4.0 * unit_roundoff;
    // About the rows per dimension a window at the target has non-zero.
    const auto rows_at_target = static_cast<index>(std::ceil(target / static_cast<double>(2 * d)));
    // A window is computed whole, every row without the energies (no bracket, every count exact or unsure), where
    // its products cost less than the energies' set-up and updates and the rounds of decisions would save: when it
    // is short for its target, and always when D is below one lane vector (each start then has few lanes to share
    // its decisions and compaction). Measured on the shared datasets (bench_chunking): whole windows are faster for
    // D = 2 and 7 at every level, and for D = 26 up to 12 rows per dimension at the target; beyond, the early stop
    // pays (unitree level 4: windows of ~40 rows, ~4.4 non-zero rows per dimension).
    const bool whole = d < lane_pad || h <= std::max(whole_window_rows, whole_window_factor * rows_at_target);

    // Fold every window and, unless it is counted whole, set up its energies (one lane per start and dimension).
    // The buffers never overlap: restrict-qualified pointers, and ACTTOK_CHUNK_NO_ALIAS where GCC ignores them.
    const double* __restrict m0 = margin_.data();
    const double* __restrict m1 = m0 + d;
    const double* __restrict m2 = m0 + 2 * d;
    for (index b = 0; b < nb; ++b) {
      const index t = starts[static_cast<std::size_t>(b)];
      ACTTOK_ASSERT(t >= 0 && t + h <= rows_);
      for (index n = 0; n < hd; ++n) {
        const double* __restrict lo = x + (t + n) * d;
        const double* __restrict hi = x + (t + h - 1 - n) * d;
        double* __restrict sl = s + n * lanes + b * d;
        double* __restrict dl = df + n * lanes + b * d;
        ACTTOK_CHUNK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          sl[c] = lo[c] + hi[c];
          dl[c] = lo[c] - hi[c];
        }
      }
      if (h % 2 != 0) {
        const double* __restrict mid = x + (t + hd) * d;
        double* __restrict sl = s + hd * lanes + b * d;
        for (index c = 0; c < d; ++c) sl[c] = mid[c];
      }
      active[b] = b;
      if (whole) continue;
      double* __restrict e0 = r0 + b * d;
      double* __restrict e1 = r1 + b * d;
      double* __restrict e2 = r2 + b * d;
      const double* __restrict q_a = p0_.data() + t * d;
      const double* __restrict q_b = p0_.data() + (t + h) * d;
      for (index c = 0; c < d; ++c) e0[c] = std::max(q_b[c] - q_a[c], 0.0) + m0[c] + term;
      if (h >= 2) {
        const double* __restrict a1 = p1_.data() + t * d;
        const double* __restrict b1 = p1_.data() + (t + h - 1) * d;
        const double* __restrict a2 = p2_.data() + t * d;
        const double* __restrict b2 = p2_.data() + (t + h - 2) * d;
        const double* __restrict xf = x + t * d;
        const double* __restrict xe = x + (t + h - 2) * d;
        ACTTOK_CHUNK_NO_ALIAS
        for (index c = 0; c < d; ++c) {
          const double first = xf[d + c] - xf[c], end = xe[d + c] - xe[c];
          e1[c] = std::max(b1[c] - a1[c], 0.0) + m1[c] + term;
          e2[c] = (first * first + end * end) * grow + std::max(b2[c] - a2[c], 0.0) + m2[c] + term;
        }
      } else {
        for (index c = 0; c < d; ++c) e1[c] = e2[c] = 0.0;  // no row beyond the mean
      }
    }
    for (index l = nb * d; l < lanes; ++l) {  // padding lanes: zeros, never read back
      for (index n = 0; n < hs; ++n) s[n * lanes + l] = 0.0;
      for (index n = 0; n < hd; ++n) df[n * lanes + l] = 0.0;
      r0[l] = r1[l] = r2[l] = 0.0;
    }
    for (index l = 0; l < lanes; ++l) nz[l] = maybe[l] = 0.0;

    index na = nb;      // active starts, packed at lanes [0, na·d)
    index width = lanes;
    index k = 0;        // rows [0, k) are done for every active lane
    // The first block: about the rows per dimension of a window at the target, plus two (a block that stops most
    // windows saves a round of decisions; a longer one wastes products). The schedule changes only the brackets of
    // windows below the target, never an exact count. A block has an even number of rows (k stays even) unless it is
    // the last.
    index block = whole ? h : target > 0 ? std::clamp<index>(2 * rows_at_target + 2, 2, max_block) : 4;
    const double scale = scale_, err = g.err, hi_cut = g.decide_hi, lo_cut = g.decide_lo;
    while (true) {
      const index end = std::min(k + block, h);
      const index ne = (end - k + 1) / 2, no = (end - k) / 2;  // even rows k, k + 2, …; odd rows k + 1, …
      dct_product<double, W, R>(geo.even.data() + (k / 2) * hs, ne, hs, s, lanes, ce, lanes, width);
      if (no > 0) dct_product<double, W, R>(geo.odd.data() + (k / 2) * hd, no, hd, df, lanes, co, lanes, width);
      for (index kk = k; kk < end; ++kk) {
        const double* xk = ((kk - k) % 2 == 0 ? ce : co) + ((kk - k) / 2) * lanes;
        if (whole) decide_row<false>(xk, r0, r1, r2, nz, maybe, width, scale, err, hi_cut, lo_cut, geo.mu[kk]);
        else decide_row<true>(xk, r0, r1, r2, nz, maybe, width, scale, err, hi_cut, lo_cut, geo.mu[kk]);
      }
      k = end;
      if (k < h) {
        tail_bounds(r0, r1, r2, tail, width, g.iw0, g.w1(k), g.w2(k), static_cast<double>(h - k));
      } else {
        for (index l = 0; l < width; ++l) tail[l] = 0;
      }
      // Decide each active start; keep the undecided ones packed at the front.
      index kept = 0;
      for (index a = 0; a < na; ++a) {
        const index b = active[a];
        const index base = a * d;
        // Whole numbers: summed as integers, which vectorizes (a double sum keeps its order)
        std::int32_t sure = 0, possible = 0, rest = 0;
        for (index c = 0; c < d; ++c) {
          sure += static_cast<std::int32_t>(nz[base + c]);
          possible += static_cast<std::int32_t>(maybe[base + c]);
          rest += tail[base + c];
        }
        batch_count& o = out[static_cast<std::size_t>(b)];
        o.lo = sure;
        o.hi = o.lo + rest;
        o.unsure = possible > sure;  // a symbol between the cuts
        if (o.unsure || rest == 0 || static_cast<double>(o.hi) < target) continue;  // decided
        if (kept != a) move_lanes(a * d, kept * d, hs, hd, lanes);
        active[kept++] = b;
      }
      if (kept == 0) return;
      na = kept;
      width = round_up_lanes(na * d);
      block = std::min(2 * block, max_block);
    }
  }

  // One coefficient row of every lane: counts the symbols it decides non-zero and those that may be non-zero, and
  // (Energies) removes what the row certainly holds from the lane's three energies. Separate restrict-qualified
  // arrays and selects instead of branches, so that the loop vectorizes.
  template <bool Energies>
  ACTTOK_CHUNK_INLINE static void decide_row(const double* __restrict xk, [[maybe_unused]] double* __restrict r0,
                                             [[maybe_unused]] double* __restrict r1,
                                             [[maybe_unused]] double* __restrict r2, double* __restrict nz,
                                             double* __restrict maybe, index width, double scale,
                                             [[maybe_unused]] double err, double hi_cut, double lo_cut,
                                             [[maybe_unused]] double mu) {
    for (index l = 0; l < width; ++l) {
      const double v = std::abs(scale * xk[l]);
      nz[l] += v > hi_cut ? 1.0 : 0.0;
      maybe[l] += v >= lo_cut ? 1.0 : 0.0;  // every non-zero one too: the undecided are maybe − nz
      if constexpr (Energies) {
        const double a = std::abs(xk[l]);
        const double lb = a > err ? a - err : 0.0;  // a lower bound on the exact |X|
        const double l2 = lb * lb;
        r0[l] -= l2;
        r1[l] -= mu * l2;
        r2[l] -= mu * mu * l2;
      }
    }
  }

  // At most how many rows from k on are non-zero, per lane: ⌊min(h − k, r0·w0, r1·w1, r2·w2)⌋, 0 when negative.
  ACTTOK_CHUNK_INLINE static void tail_bounds(const double* __restrict r0, const double* __restrict r1,
                                              const double* __restrict r2, std::int32_t* __restrict tail, index width,
                                              double w0, double w1, double w2, double cap) {
    for (index l = 0; l < width; ++l) {
      // From the cap down: a NaN product (0 · ∞ when τ is 0) fails every comparison and leaves the cap.
      double v = cap;
      v = r0[l] * w0 < v ? r0[l] * w0 : v;
      v = r1[l] * w1 < v ? r1[l] * w1 : v;
      v = r2[l] * w2 < v ? r2[l] * w2 : v;
      v = v > 0.0 ? v : 0.0;
      tail[l] = static_cast<std::int32_t>(v);  // ⌊v⌋ for v ≥ 0
    }
  }

  // Moves the lanes [from, from + D) of every per-lane array to [to, to + D) (to < from).
  ACTTOK_CHUNK_INLINE void move_lanes(index from, index to, index hs, index hd, index lanes) {
    const index d = d_;
    for (index n = 0; n < hs; ++n)
      for (index c = 0; c < d; ++c) fold_s_[static_cast<std::size_t>(n * lanes + to + c)] = fold_s_[static_cast<std::size_t>(n * lanes + from + c)];
    for (index n = 0; n < hd; ++n)
      for (index c = 0; c < d; ++c) fold_d_[static_cast<std::size_t>(n * lanes + to + c)] = fold_d_[static_cast<std::size_t>(n * lanes + from + c)];
    for (auto* v : {&r0_, &r1_, &r2_, &nonzero_, &possible_})
      for (index c = 0; c < d; ++c) (*v)[static_cast<std::size_t>(to + c)] = (*v)[static_cast<std::size_t>(from + c)];
  }

  index d_ = 0;
  index n_ = 0;         // the episode's rows
  index rows_ = 0;      // rows the counter may be asked about
  index prepared_ = 0;  // rows [0, prepared_) of padded_ and the prefix sums are ready
  double scale_ = 1.0;
  double half_step_ = 0.5;  // 0.5/(γ(1 + u)): |X| above it may round to a non-zero symbol
  double max_abs_ = 0;
  std::uint64_t epoch_ = 0;                // counts resets: a length_info of an earlier one is stale
  std::vector<double> padded_;             // rows_×D, row-major; rows past the episode repeat its last action
  std::vector<double> ps_, p0_, p1_, p2_;  // (rows_ + 1)×D prefix sums of x, x², (Δx)², (Δ²x)²
  std::vector<double> abs_sum_;            // Σ|x| over the prepared rows, per dimension
  std::vector<double> margin_;             // 4×D absolute margins of the three energies and of Σx
  std::vector<length_info> lengths_;  // by window length, built on first use in each episode
  std::vector<double> e0_, e1_, e2_;  // upper_bound's per-dimension scratch
  // count_batch's scratch: folded windows (row n, lane = start × D + dimension), a block of coefficient rows, the
  // per-lane residual energies, decided non-zero symbols, possibly non-zero ones and tail bounds; positions of active
  // starts.
  std::vector<double> fold_s_, fold_d_, coef_e_, coef_o_, r0_, r1_, r2_, nonzero_, possible_;
  std::vector<std::int32_t> tail_;
  std::vector<index> active_;
};

/// The fast path: identical windows to naive_targeted_windows for a dct2 (full) + scale_round measure.
/// 1. Per start, the longest prefix of lengths that provably stays below C is found with a few calls to the
///    monotone energy bound (`upper_bound`), searching from the previous start's (neighbours are alike).
/// 2. Level-synchronous growth: the starts are bucketed by the length they are to try next; for H = 1, 2, …, all
///    starts at H are counted together (`count_batch`, one wide product per block of coefficient rows). A start
///    proven below C moves to H + 1 with its count's bracket [lo, hi] (the exact value of count(H) matters only
///    if H + 1 is the first length to reach C); a start that reaches C has its exact count.
/// 3. The tie rule `|count(H) − C| < |count(H − 1) − C|` is monotone in count(H − 1) (rounding is monotone), so the
///    bracket of count(H − 1) decides it unless the bracket straddles the switch; only then is count(H − 1)
///    measured. A window count_batch cannot decide (rounding boundary) is measured too.
template <class F>
[[nodiscard]] std::vector<window> fast_targeted_windows(const complexity_targeted_chunker& k,
                                                        const Eigen::Ref<const matrix_d>& episode, const F& measure) {
  const auto starts = k.starts(episode.rows());
  const double target = *k.target();
  const index longest = k.max_length();
  // The counter and the scratch live on in the thread, so that short episodes do not pay for allocations.
  thread_local dct_window_counter counter;
  counter.reset(episode, starts.back() + longest, measure.quantizer().scale());
  const std::size_t n = starts.size();
  std::vector<window> out(n);
  thread_local std::vector<index> prev_lo, prev_hi;  // bracket of count(H − 1) for the length H a start tries next
  prev_lo.assign(n, 0);
  prev_hi.assign(n, 0);
  thread_local std::vector<std::vector<index>> bucket;  // by next length, start positions
  if (bucket.size() < static_cast<std::size_t>(longest + 1)) bucket.resize(static_cast<std::size_t>(longest + 1));
  for (index h = 0; h <= longest; ++h) bucket[static_cast<std::size_t>(h)].clear();  // longer ones are never read
  // A window of h rows has at most h·D non-zero symbols: every h ≤ certain is below C without a look.
  const index d = episode.cols();
  const index certain = std::min(longest, static_cast<index>(std::ceil(target / static_cast<double>(d))) - 1);
  index skip = 0;  // every length ≤ skip provably stays below C (0: none)
  index first_length = longest + 1, pending = 0;  // the shortest length in a bucket; starts in buckets
  for (std::size_t i = 0; i < n; ++i) {
    const index t = starts[i];
    out[i].start = t;
    index bound = 0;
    const auto below = [&](index h) {
      if (h <= certain) {
        bound = h * d;
        return true;
      }
      const index b = counter.upper_bound(t, h, static_cast<index>(std::ceil(target)));
      if (static_cast<double>(b) >= target) return false;
      bound = b;
      return true;
    };
    skip = std::clamp(skip, certain, longest);
    if (below(skip)) {
      while (skip < longest && below(skip + 1)) ++skip;
    } else {
      do --skip;
      while (!below(skip));
    }
    if (skip == longest) {  // C is out of reach within max_length rows: the documented cap
      out[i].length = longest;
      continue;
    }
    if (skip > 0) prev_hi[i] = bound;  // the last length `below` proved is `skip`
    bucket[static_cast<std::size_t>(skip + 1)].push_back(static_cast<index>(i));
    first_length = std::min(first_length, skip + 1);
    ++pending;
  }

  // The starts of one length are counted together (count_batch takes them a lane-full at a time).
  thread_local std::vector<index> ts;
  thread_local std::vector<dct_window_counter::batch_count> counts;
  // Starts that reached C at h whose tie rule needs count(h − 1) exactly: (position, count(h)), counted together.
  thread_local std::vector<std::pair<index, index>> recount;
  // Strict <: on a tie, H − 1 (the shorter chunk) wins, Algorithm 1 line 29 (as targeted_length).
  const auto keep_longer = [target](index current, index previous) {
    return std::abs(static_cast<double>(current) - target) < std::abs(static_cast<double>(previous) - target);
  };
  for (index h = first_length; pending > 0; ++h) {  // a start leaves the buckets once its length is known
    const std::vector<index>& here = bucket[static_cast<std::size_t>(h)];
    pending -= static_cast<index>(here.size());
    recount.clear();
    ts.clear();
    for (const index i : here) ts.push_back(starts[static_cast<std::size_t>(i)]);
    counts.assign(ts.size(), {});
    counter.count_batch(h, ts, target, counts);
    for (std::size_t j = 0; j < here.size(); ++j) {
      const auto i = static_cast<std::size_t>(here[j]);
      auto c = counts[j];
      if (c.unsure) c.lo = c.hi = static_cast<index>(measure(counter.view(ts[j], h)));
      if (static_cast<double>(c.hi) < target) {  // below C for certain
        if (h == longest) {
          out[i].length = longest;
        } else {
          prev_lo[i] = c.lo;
          prev_hi[i] = c.hi;
          bucket[static_cast<std::size_t>(h + 1)].push_back(static_cast<index>(i));
          ++pending;
        }
        continue;
      }
      ACTTOK_ASSERT(c.lo == c.hi);  // count_batch goes on until a window is below C or exact
      if (keep_longer(c.lo, prev_hi[i])) out[i].length = h;                             // for every count(H − 1) ≤ hi
      else if (!keep_longer(c.lo, prev_lo[i])) out[i].length = std::max<index>(h - 1, 1);  // for every one ≥ lo
      else recount.emplace_back(static_cast<index>(i), c.lo);  // h ≥ 2: count(0) is exact
    }
    // The straddling brackets: count(h − 1) exactly, all such starts at once (target 0: every count exact or unsure).
    if (recount.empty()) continue;  // always at h = 1
    ts.clear();
    for (const auto& r : recount) ts.push_back(starts[static_cast<std::size_t>(r.first)]);
    counts.assign(ts.size(), {});
    counter.count_batch(h - 1, ts, 0.0, counts);
    for (std::size_t j = 0; j < recount.size(); ++j) {
      const auto [i, current] = recount[j];
      const auto& c = counts[j];
      const index previous = c.unsure ? static_cast<index>(measure(counter.view(ts[j], h - 1))) : c.lo;
      out[static_cast<std::size_t>(i)].length = keep_longer(current, previous) ? h : h - 1;
    }
  }
  return out;
}

}  // namespace detail

template <class F>
void complexity_targeted_chunker::fit(const dataset<double>& normalized, const F& measure, unsigned threads) {
  constexpr const char* where = "complexity_targeted_chunker::fit";
  if (target_given_) return;  // a given target is kept; nothing to calibrate
  if (normalized.empty()) detail::raise<invalid_input>(where, ": the dataset has no episodes");
  for (std::size_t e = 0; e < normalized.size(); ++e) detail::check_targeted_episode(normalized[e], where, e);
  double c = 0;
  if constexpr (detail::dct_round_measure<F>) {
    if (!measure.transform().truncated()) {
      const fixed_chunker calibration(initial_length_, 1);
      std::vector<std::int64_t> sums(normalized.size()), counted(normalized.size());  // per episode: exact integers
      detail::parallel_for(normalized.size(), threads, [&](std::size_t e) {
        const auto& episode = normalized[e];
        const auto ws = calibration.windows(episode.rows());
        thread_local detail::dct_window_counter counter;
        counter.reset(episode, ws.back().start + initial_length_, measure.quantizer().scale());
        // Every window has the initial length: counted together, exactly (target 0: none is "below").
        std::vector<index> ts;
        for (const window w : ws) ts.push_back(w.start);
        std::vector<detail::dct_window_counter::batch_count> counts(ts.size());
        counter.count_batch(initial_length_, ts, 0.0, counts);
        for (std::size_t i = 0; i < ts.size(); ++i) {
          const auto& k = counts[i];
          sums[e] += k.unsure ? static_cast<index>(measure(counter.view(ts[i], initial_length_))) : k.lo;
        }
        counted[e] = static_cast<std::int64_t>(ts.size());
      });
      std::int64_t sum = 0, n = 0;
      for (std::size_t e = 0; e < normalized.size(); ++e) {
        sum += sums[e];
        n += counted[e];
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

#undef ACTTOK_CHUNK_INLINE
#undef ACTTOK_CHUNK_NO_ALIAS
