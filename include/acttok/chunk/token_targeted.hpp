// SPDX-License-Identifier: Apache-2.0
// acttok: the token-targeted chunker (variable H, a near-constant BPE token count per chunk).
#pragma once

#include "acttok/chunk/complexity_targeted.hpp"
#include "acttok/chunk/concepts.hpp"
#include "acttok/chunk/token_targeted_count.hpp"
#include "acttok/codec/bpe.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace acttok {

namespace policy {
/// A chunker whose chunks have a near-constant BPE token count — what a model's context and a robot's schedule
/// pay for — rather than Stable-FAST's near-constant count of non-zero coefficients. Composed with dct2 +
/// scale_round + bpe (the `token_targeted` alias), it measures each candidate chunk with the tokenizer's own
/// transform and rounding and a BPE count model fitted like the tokenizer's codec.
///
/// - **Partition** (`windows`): Algorithm 1 of Stable-FAST with the token count as the complexity, and its rules:
///   the starts (chunk_starts), a crossing h with tokens(h − 1) < T ≤ tokens(h) (tokens(0) = 0), H = h if
///   |tokens(h) − T| < |tokens(h − 1) − T| (strict: a tie keeps h − 1, the shorter chunk), at least one row, rows
///   past the episode's end repeating its last action, and a window of max_length rows when T is out of reach.
///   The crossing is searched from the previous start's (detail::token_targeted_length): where tokens grow with h
///   it is Algorithm 1's first crossing; where a merge makes them dip, the crossing next to the previous one.
/// - **Fit** (`fit`): T, unless given, is FAST's mean token count — a BPE with the codec's settings fitted on the
///   fixed chunks of `initial_length` rows every `stride` steps, counted on every such chunk that fits (Part I's
///   chunks). Round 1 cuts Stable-FAST's windows (a complexity_targeted_chunker with the same initial length,
///   stride, max_length and starts, calibrated on the same episodes) and fits the count model on them; each further
///   round cuts the token-targeted windows with the last model and refits the model on them. Fitting stops when a
///   round's windows equal the previous round's (the count model then is the codec the tokenizer fits on them) or
///   after `rounds` rounds. Deterministic (a BPE fit does not depend on the thread count).
/// - **Decode** infers H from the symbol count as for Stable-FAST (try_actions_in, tokenizer::decode).
///
/// - **Tiles** (`tiles`): an episode cut as a runtime cuts it, each chunk the rule's decision at the step where the
///   previous one ended.
///
/// The count model lives in the chunker (and its JSON) because the windows of an episode must be cut before the
/// codec is fitted and at inference without the codec. The tokenizer fits its codec on the last round's windows
/// and then hands it to the chunker (`count_with`), which counts with it from then on: the chunks a fitted
/// tokenizer cuts are targeted with the code lengths it emits. (When fitting converged, the codec equals the count
/// model already.) Cost per start: a DCT, a rounding and a BPE encode for each of the two or three lengths the
/// search tries. @see docs/token-targeted.md
template <class = void>
class token_targeted_chunker {
 public:
  static constexpr std::string_view kind = "token_targeted";
  /// Fit rounds at most, by default (each: a BPE fit and one pass of windows over the training episodes).
  static constexpr index default_rounds = 4;

  struct options {
    index initial_length = 10;  ///< the FAST-C baseline's H: round 1's Stable-FAST level and T's calibration
    index stride = 1;           ///< steps between window starts
    index max_length = 0;       ///< upper bound on H; 0: complexity_targeted_chunker's default (4 × initial_length)
    std::optional<double> target{};  ///< T, tokens per chunk; unset: calibrated by fit
    chunk_starts starts = chunk_starts::valid;
    index rounds = default_rounds;  ///< fit rounds at most (at least 1)
    acttok::bpe::options count_model{};  ///< the count model's BPE settings: the codec's (make_token_targeted sets both)
  };

  token_targeted_chunker() = default;

  /// @throws invalid_input unless initial_length >= 1, stride >= 1, max_length (when given) >= initial_length,
  ///         rounds >= 1, target (when given) is finite and > 0, and count_model's vocab_size is valid
  explicit token_targeted_chunker(const options& opt)
      : seed_(seed_options(opt)), rounds_(opt.rounds), settings_(opt.count_model), target_(opt.target),
        target_given_(opt.target.has_value()) {
    constexpr const char* where = "token_targeted_chunker";
    if (rounds_ < 1) detail::raise<invalid_input>(where, ": rounds is ", rounds_, ", expected at least 1");
    if (target_ && !(std::isfinite(*target_) && *target_ > 0))
      detail::raise<invalid_input>(where, ": target is ", *target_, ", expected a finite value > 0");
    (void)acttok::bpe(settings_);  // checks the vocabulary size
  }

  /// Fits the count model and the target on normalized episodes (see the class comment).
  /// @param measure  the tokenizer's complexity measure: its dct2 transform and scale_round quantizer
  /// @param threads  episodes are processed on this many threads (0: all); the result does not depend on it
  /// @throws invalid_input on an empty dataset, an empty episode, non-finite values, an alphabet wider than the
  ///         count model's vocabulary, or a calibrated target of 0
  template <class F>
  void fit(const dataset<double>& normalized, const F& measure, unsigned threads = 0);

  /// The windows of one normalized episode, in start order.
  /// @throws invalid_input if not fitted, the episode is empty or has non-finite values
  template <class F>
  [[nodiscard]] std::vector<window> windows(const Eigen::Ref<const matrix_d>& episode, const F& measure) const;

  /// Consecutive windows of one normalized episode, as a runtime cuts it: from step 0, each the window `windows`'
  /// rule cuts at the step where the previous ended (every step is a start here, whatever the stride and start
  /// rule; detail::token_targeted_tiles). @throws invalid_input like windows
  template <class F>
  [[nodiscard]] std::vector<window> tiles(const Eigen::Ref<const matrix_d>& episode, const F& measure) const;

  /// Counts with `codec` from now on: the tokenizer hands over its fitted codec at the end of fit, so that the
  /// chunks it cuts afterwards are targeted with the code lengths it emits (when the fit rounds converged the codec
  /// equals the count model already; otherwise it is the BPE of one more round of windows). The count model's
  /// settings become the codec's. @throws invalid_input if the codec is not fitted
  void count_with(const acttok::bpe& codec) {
    if (codec.vocab_size() == 0)
      detail::raise<invalid_input>("token_targeted_chunker::count_with: the codec is not fitted");
    model_ = codec;
    settings_ = codec.settings();
  }

  /// The start times of an episode of n steps (complexity_targeted_chunker::starts). @throws invalid_input if n < 1
  [[nodiscard]] std::vector<index> starts(index n) const { return seed_.starts(n); }

  [[nodiscard]] index max_length() const noexcept { return seed_.max_length(); }
  [[nodiscard]] index initial_length() const noexcept { return seed_.initial_length(); }
  [[nodiscard]] index stride() const noexcept { return seed_.stride(); }
  [[nodiscard]] chunk_starts start_rule() const noexcept { return seed_.start_rule(); }
  [[nodiscard]] index rounds() const noexcept { return rounds_; }
  /// T, once calibrated or given.
  [[nodiscard]] std::optional<double> target() const noexcept { return target_; }
  [[nodiscard]] bool target_given() const noexcept { return target_given_; }
  /// The fitted count model (unfitted before fit).
  [[nodiscard]] const acttok::bpe& count_model() const noexcept { return model_; }
  /// Rounds the last fit ran, and whether its last round's windows equalled the round before's.
  [[nodiscard]] index rounds_run() const noexcept { return rounds_run_; }
  [[nodiscard]] bool converged() const noexcept { return converged_; }
  [[nodiscard]] bool fitted() const noexcept { return model_.vocab_size() > 0 && target_.has_value(); }

  /// {"kind", "initial_length", "stride", "max_length", "starts", "rounds", "target" (null until fitted),
  ///  "target_given", "rounds_run", "converged", "count_model" (the bpe's JSON)}.
  [[nodiscard]] json to_json() const {
    json j = seed_.to_json();
    j["kind"] = kind;
    j["target"] = target_ ? json(*target_) : json(nullptr);
    j["target_given"] = target_given_;
    j["rounds"] = rounds_;
    j["rounds_run"] = rounds_run_;
    j["converged"] = converged_;
    j["count_model"] = model_.to_json();
    return j;
  }

  /// @throws format_error naming the field on a missing or malformed field or an invalid value
  [[nodiscard]] static token_targeted_chunker from_json(const json& j) {
    constexpr const char* where = "token_targeted_chunker::from_json";
    const auto k = detail::get_field<std::string>(j, where, "kind");
    if (k != kind) detail::raise<format_error>(where, ": kind is '", k, "', expected '", kind, "'");
    // The Stable-FAST fields (lengths, stride, starts, target) are validated by its own reader.
    json seed = j;
    seed["kind"] = acttok::complexity_targeted_chunker::kind;
    acttok::complexity_targeted_chunker starts;
    try {
      starts = acttok::complexity_targeted_chunker::from_json(seed);
    } catch (const format_error& e) {
      detail::raise<format_error>(where, ": ", e.what());
    }
    options o;
    o.initial_length = starts.initial_length();
    o.stride = starts.stride();
    o.max_length = starts.max_length();
    o.starts = starts.start_rule();
    o.rounds = detail::get_field<index>(j, where, "rounds");
    if (o.rounds < 1) detail::raise<format_error>(where, ": field 'rounds' is ", o.rounds, ", expected at least 1");
    const index run = detail::get_field<index>(j, where, "rounds_run");
    if (run < 0 || run > o.rounds)
      detail::raise<format_error>(where, ": field 'rounds_run' is ", run, ", expected 0 to rounds (", o.rounds, ")");
    const acttok::bpe model = acttok::bpe::from_json(detail::get_field<json>(j, where, "count_model"));
    o.count_model = model.settings();
    token_targeted_chunker out(o);
    out.target_ = starts.target();
    out.target_given_ = starts.target_given();
    out.rounds_run_ = run;
    out.converged_ = detail::get_field<bool>(j, where, "converged");
    out.model_ = model;
    if (out.target_ && model.vocab_size() == 0 && !out.target_given_)
      detail::raise<format_error>(where, ": a calibrated target without a fitted count_model");
    return out;
  }

  friend bool operator==(const token_targeted_chunker&, const token_targeted_chunker&) = default;

 private:
  static acttok::complexity_targeted_chunker seed_options(const options& o) {
    acttok::complexity_targeted_chunker::options s;
    s.initial_length = o.initial_length;
    s.stride = o.stride;
    s.max_length = o.max_length;
    s.starts = o.starts;
    try {
      return acttok::complexity_targeted_chunker(s);
    } catch (const invalid_input& e) {
      detail::raise<invalid_input>("token_targeted_chunker: ", e.what());
    }
  }

  template <class F>
  static void require_dct_round() {
    static_assert(detail::dct_round_measure<F>,
                  "token_targeted_chunker counts BPE tokens with the tokenizer's dct2 transform and scale_round "
                  "quantizer: compose it as tokenizer<N, token_targeted_chunker, dct2, scale_round, bpe> (the "
                  "token_targeted alias), or use complexity_targeted_chunker with other transforms");
  }

  /// @throws invalid_input if not fitted, or the episode is empty or has non-finite values
  void check_ready(const Eigen::Ref<const matrix_d>& episode, const char* where) const {
    if (!fitted())
      detail::raise<invalid_input>(where, ": no count model and target (call fit, as the tokenizer does)");
    detail::check_targeted_episode(episode, where);
  }

  template <class F>
  [[nodiscard]] detail::episode_windows all_windows(const dataset<double>& normalized, const F& measure,
                                                    const acttok::bpe& model, double target, unsigned threads) const {
    detail::episode_windows out(normalized.size());
    detail::parallel_for(normalized.size(), threads, [&](std::size_t e) {
      out[e] = detail::token_targeted_windows(normalized[e], starts(normalized[e].rows()), target, max_length(),
                                              initial_length(), measure.transform(), measure.quantizer().scale(),
                                              model);
    });
    return out;
  }

  acttok::complexity_targeted_chunker seed_{};  ///< round 1's chunker; also holds the lengths, stride and starts
  index rounds_ = default_rounds;
  acttok::bpe::options settings_{};
  std::optional<double> target_;
  bool target_given_ = false;
  acttok::bpe model_{};
  index rounds_run_ = 0;
  bool converged_ = false;
};
}  // namespace policy
using token_targeted_chunker = policy::token_targeted_chunker<>;

static_assert(Chunker<token_targeted_chunker>);

template <class U>
template <class F>
void policy::token_targeted_chunker<U>::fit(const dataset<double>& normalized, const F& measure, unsigned threads) {
  require_dct_round<F>();
  constexpr const char* where = "token_targeted_chunker::fit";
  if (normalized.empty()) detail::raise<invalid_input>(where, ": the dataset has no episodes");
  for (std::size_t e = 0; e < normalized.size(); ++e) detail::check_targeted_episode(normalized[e], where, e);
  const auto& transform = measure.transform();
  const double scale = measure.quantizer().scale();

  // Round 1's windows: Stable-FAST's, calibrated here (the seed keeps no target, so that files do not depend on it).
  complexity_targeted_chunker seed = seed_;
  detail::episode_windows current(normalized.size());
  try {
    seed.fit(normalized, measure, threads);
    detail::parallel_for(normalized.size(), threads,
                         [&](std::size_t e) { current[e] = seed.windows(normalized[e], measure); });
  } catch (const invalid_input& e) {
    detail::raise<invalid_input>(where, ": round 1 (Stable-FAST's windows): ", e.what());
  }

  // T: FAST's mean token count — its BPE fitted on its training chunks (initial_length rows every stride steps),
  // counted on every chunk of initial_length rows that fits (Part I's chunks).
  double target = target_given_ ? *target_ : 0.0;
  if (!target_given_) {
    const fixed_chunker baseline(initial_length(), stride());
    detail::episode_windows fixed(normalized.size());
    for (std::size_t e = 0; e < normalized.size(); ++e) fixed[e] = baseline.windows(normalized[e].rows());
    const bpe fast = detail::fit_count_model(normalized, fixed, transform, scale, settings_, threads);
    target = detail::mean_fixed_tokens(normalized, initial_length(), transform, scale, fast, threads);
    if (!(target > 0))
      detail::raise<invalid_input>(where, ": the calibrated token target is ", target, ", expected > 0");
  }
  converged_ = false;
  for (index round = 1; round <= rounds_; ++round) {
    bpe model = detail::fit_count_model(normalized, current, transform, scale, settings_, threads);
    detail::episode_windows next = all_windows(normalized, measure, model, target, threads);
    model_ = std::move(model);
    target_ = target;
    rounds_run_ = round;
    if (next == current) {
      converged_ = true;
      break;
    }
    current = std::move(next);
  }
}

template <class U>
template <class F>
std::vector<window> policy::token_targeted_chunker<U>::windows(const Eigen::Ref<const matrix_d>& episode,
                                                               const F& measure) const {
  require_dct_round<F>();
  check_ready(episode, "token_targeted_chunker::windows");
  return detail::token_targeted_windows(episode, starts(episode.rows()), *target_, max_length(), initial_length(),
                                        measure.transform(), measure.quantizer().scale(), model_);
}

template <class U>
template <class F>
std::vector<window> policy::token_targeted_chunker<U>::tiles(const Eigen::Ref<const matrix_d>& episode,
                                                             const F& measure) const {
  require_dct_round<F>();
  check_ready(episode, "token_targeted_chunker::tiles");
  return detail::token_targeted_tiles(episode, *target_, max_length(), initial_length(), measure.transform(),
                                      measure.quantizer().scale(), model_);
}

}  // namespace acttok
