// SPDX-License-Identifier: Apache-2.0
// acttok: Stable-FAST's complexity-targeted chunker (variable H, a near-constant count of non-zero coefficients).
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/chunk/detail/targeted_search.hpp"
#include "acttok/chunk/fixed.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/result.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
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

namespace policy {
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
template <class = void>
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

  /// Part I's statistics: the total complexity of the initial-length chunks and their count (exact integers).
  /// Sums over the parts of a dataset add up to the whole's, so fit split over parts (acttok/fit/split.hpp) is fit.
  struct calibration {
    std::int64_t complexity = 0;
    std::int64_t chunks = 0;
  };
  /// Part I's statistics of normalized episodes; `first_episode` is the index of the first one in the whole
  /// dataset (errors name it). Does not need or change the target.
  /// @throws invalid_input on an empty dataset, an empty episode or non-finite values
  template <class F>
  [[nodiscard]] calibration calibrate(const dataset<double>& normalized, const F& measure, unsigned threads = 0,
                                      std::size_t first_episode = 0) const;
  /// Sets C to the mean of `c` (what fit does after calibrate); a given target is kept.
  /// @throws invalid_input if the mean is not > 0 (every chunk quantizes to zeros)
  void assign_calibration(const calibration& c);

  /// Part II: the windows of one normalized episode, in start order.
  /// @throws invalid_input if there is no target (not fitted and none given), the episode is empty or has
  ///         non-finite values
  template <class F>
  [[nodiscard]] std::vector<window> windows(const Eigen::Ref<const matrix_d>& episode, const F& measure) const;

  /// Consecutive windows of one normalized episode, as a runtime cuts it: from step 0, each window is the one Part II
  /// cuts at the step where the previous ended (every step is a start here, whatever the stride and start rule), so
  /// each tile's length is the decision for its own start. The windows at those starts equal `windows`' at the same
  /// starts. @throws invalid_input like windows
  template <class F>
  [[nodiscard]] std::vector<window> tiles(const Eigen::Ref<const matrix_d>& episode, const F& measure) const {
    complexity_targeted_chunker every = *this;
    every.stride_ = 1;
    every.starts_ = chunk_starts::every_step;
    const std::vector<window> all = every.windows(episode, measure);  // all[t].start == t
    std::vector<window> out;
    for (index t = 0; t < episode.rows(); t += all[static_cast<std::size_t>(t)].length)
      out.push_back(all[static_cast<std::size_t>(t)]);
    return out;
  }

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
}  // namespace policy
using complexity_targeted_chunker = policy::complexity_targeted_chunker<>;

static_assert(Chunker<complexity_targeted_chunker>);

template <class U>
template <class F>
void policy::complexity_targeted_chunker<U>::fit(const dataset<double>& normalized, const F& measure, unsigned threads) {
  if (target_given_) return;  // a given target is kept; nothing to calibrate
  assign_calibration(calibrate(normalized, measure, threads));
}

template <class U>
template <class F>
auto policy::complexity_targeted_chunker<U>::calibrate(const dataset<double>& normalized, const F& measure,
                                                       unsigned threads, std::size_t first_episode) const
    -> calibration {
  constexpr const char* where = "complexity_targeted_chunker::fit";
  if (normalized.empty()) detail::raise<invalid_input>(where, ": the dataset has no episodes");
  for (std::size_t e = 0; e < normalized.size(); ++e)
    detail::check_targeted_episode(normalized[e], where, first_episode + e);
  if constexpr (detail::dct_round_measure<F>) {
    if (!measure.transform().truncated()) {
      const fixed_chunker chunks(initial_length_, 1);
      std::vector<std::int64_t> sums(normalized.size()), counted(normalized.size());  // per episode: exact integers
      detail::parallel_for(normalized.size(), threads, [&](std::size_t e) {
        const auto& episode = normalized[e];
        const auto ws = chunks.windows(episode.rows());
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
      calibration out;
      for (std::size_t e = 0; e < normalized.size(); ++e) {
        out.complexity += sums[e];
        out.chunks += counted[e];
      }
      return out;
    }
  }
  const auto [sum, n] = detail::naive_targeted_calibration_sum(initial_length_, normalized, measure);
  return {sum, n};
}

template <class U>
void policy::complexity_targeted_chunker<U>::assign_calibration(const calibration& k) {
  constexpr const char* where = "complexity_targeted_chunker::fit";
  if (target_given_) return;
  if (k.chunks < 1)
    detail::raise<invalid_input>(where, ": the calibration counted ", k.chunks, " chunks, expected at least 1");
  const double c = static_cast<double>(k.complexity) / static_cast<double>(k.chunks);
  if (!(c > 0))
    detail::raise<invalid_input>(where, ": the calibrated target complexity is ", c, " (every chunk of ",
                                 initial_length_, " steps quantizes to zeros), expected > 0; give options.target");
  target_ = c;
}

template <class U>
template <class F>
std::vector<window> policy::complexity_targeted_chunker<U>::windows(const Eigen::Ref<const matrix_d>& episode,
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
