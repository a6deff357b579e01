// SPDX-License-Identifier: Apache-2.0
// acttok: FAST's quantizer, round(γ·x) with ties to even, in the input's precision.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/quantize/concepts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <type_traits>

namespace acttok {

/// What `scale_round::quantize` does with a symbol outside the fitted alphabet.
enum class out_of_range {
  error,      ///< invalid_input naming the symbol, its position and the alphabet (default)
  saturate,   ///< clamp to the alphabet; only when the caller asks for it
  unchecked,  ///< no alphabet check; the codec decides (Hugging Face mode clamps below min_token like the reference)
};

namespace policy {
/// FAST's quantizer: symbol = round(γ·x), ties to even (`np.around`; here round_even, equal to `std::nearbyint` in
/// the default rounding mode), computed in the input's precision (float32 stays float32, as scipy/numpy do). Fitting records the range of
/// symbols seen, which becomes the BPE alphabet. Dequantize is s / γ in double (the reference's `coeff / scale`).
/// @see Pertsch et al. 2025 (FAST); docs/hf-compatibility.md (np.around)
template <class Tag = void>
class scale_round {
  using matrix_d = lazy_t<Tag, acttok::matrix_d>;
  using matrix_f = lazy_t<Tag, acttok::matrix_f>;
  using matrix_i = lazy_t<Tag, acttok::matrix_i>;
  using json = lazy_t<Tag, acttok::json>;

 public:
  using symbol_type = symbol;
  static constexpr std::string_view kind = "scale_round";

  /// @throws invalid_input unless scale is finite and positive
  explicit scale_round(double scale = 10.0, out_of_range mode = out_of_range::error) : scale_(scale), mode_(mode) {
    if (!std::isfinite(scale) || scale <= 0)
      detail::raise<invalid_input>("scale_round: scale is ", scale, ", expected a finite value > 0");
  }

  /// Records the alphabet [min, max] of the rounded coefficients (throws like quantize on symbols beyond int32).
  /// @throws invalid_input if there are no coefficients
  void fit(std::span<const matrix_d> coefficients) {
    symbol lo = std::numeric_limits<symbol>::max(), hi = std::numeric_limits<symbol>::min();
    bool any = false;
    for (const auto& c : coefficients) {
      for (index i = 0; i < c.size(); ++i) {
        const symbol s = round_one<double>(c.data()[i], i);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
        any = true;
      }
    }
    if (!any) detail::raise<invalid_input>("scale_round::fit: no coefficients to fit on (empty dataset)");
    alphabet_ = symbol_range{lo, hi};
  }

  /// Widens the fitted alphabet to cover `part`'s too: the merge of a split fit (acttok/fit/split.hpp), where each
  /// part of the data was fitted on its own. The merged alphabet is the one fit on all the data gives.
  /// @throws invalid_input if the scales differ or `part` is not fitted
  void merge_fit(const scale_round& part) {
    if (!part.alphabet_ || part.scale_ != scale_)
      detail::raise<invalid_input>("scale_round::merge_fit: the part ", part.alphabet_ ? "has scale " : "is not fitted",
                                   part.alphabet_ ? std::to_string(part.scale_) : std::string(), ", expected a part "
                                   "fitted with scale ", scale_);
    alphabet_ = alphabet_ ? symbol_range{std::min(alphabet_->lo, part.alphabet_->lo),
                                         std::max(alphabet_->hi, part.alphabet_->hi)}
                          : *part.alphabet_;
  }

  /// Forgets the fitted alphabet (the tokenizer refits from scratch).
  void reset() noexcept { alphabet_.reset(); }

  /// R×D coefficients → R×D symbols.
  /// @throws invalid_input if γ·x is not representable as int32, or (mode error) outside the fitted alphabet
  [[nodiscard]] matrix_i quantize(const Eigen::Ref<const matrix_f>& x) const { return quantize_impl<float>(x); }
  [[nodiscard]] matrix_i quantize(const Eigen::Ref<const matrix_d>& x) const { return quantize_impl<double>(x); }

  /// R×D symbols → R×D coefficients s / γ.
  [[nodiscard]] matrix_d dequantize(const Eigen::Ref<const matrix_i>& s) const {
    return s.template cast<double>() / scale_;
  }

  /// Number of non-zero symbols of x: Stable-FAST's complexity, without materialising the symbols.
  template <Real S>
  [[nodiscard]] index count_nonzero(const Eigen::Ref<const matrix<S>>& x) const {
    const S g = static_cast<S>(scale_);
    index n = 0;
    for (index r = 0; r < x.rows(); ++r) {
      const S* row = x.data() + r * x.outerStride();
      for (index c = 0; c < x.cols(); ++c) n += round_even<S>(g * row[c]) != S(0) ? 1 : 0;
    }
    return n;
  }

  /// Number of symbols of x outside the fitted alphabet (what `saturate` clamps and `error` refuses); 0 unfitted.
  template <Real S>
  [[nodiscard]] index count_out_of_range(const Eigen::Ref<const matrix<S>>& x) const {
    if (!alphabet_) return 0;
    const S g = static_cast<S>(scale_);
    const S lo = static_cast<S>(alphabet_->lo), hi = static_cast<S>(alphabet_->hi);
    index n = 0;
    for (index r = 0; r < x.rows(); ++r)
      for (index c = 0; c < x.cols(); ++c) {
        const S v = round_even<S>(g * x(r, c));
        n += v < lo || v > hi ? 1 : 0;
      }
    return n;
  }

  /// std::nearbyint in the default rounding mode (ties to even), as plain arithmetic that vectorizes (nearbyint is
  /// a library call unless SSE4.1 is enabled): for |v| < 2^52 (2^23 in float), |v| + 2^52 has integer spacing, so
  /// the addition rounds |v| to an integer with ties to even (2^52 is even); larger |v| are integers already. The
  /// sign is put back with copysign, so -0.3 gives -0 like nearbyint. NaN stays NaN. Exact, bit for bit.
  template <Real S>
  [[nodiscard]] static S round_even(S v) noexcept {
    constexpr S magic = std::is_same_v<S, float> ? S(8388608.0F) : S(4503599627370496.0);  // 2^23, 2^52
    const S a = std::fabs(v);
    // Needs IEEE arithmetic (no -ffast-math, which may fold (a + m) − m to a). Taking |v| first also keeps the
    // caller's γ·x out of a fused multiply-add: the product is rounded to S before it is rounded to an integer.
    const S r = (a + magic) - magic;
    return std::copysign(a < magic ? r : a, v);  // a select, not a branch: the loops stay vectorizable
  }

  [[nodiscard]] std::optional<symbol_range> alphabet() const noexcept { return alphabet_; }
  [[nodiscard]] double scale() const noexcept { return scale_; }
  [[nodiscard]] out_of_range mode() const noexcept { return mode_; }

  [[nodiscard]] json to_json() const {
    json j = {{"kind", kind}, {"scale", scale_}, {"out_of_range", mode_name(mode_)}};
    if (alphabet_) j["alphabet"] = {alphabet_->lo, alphabet_->hi};
    return j;
  }
  [[nodiscard]] static scale_round from_json(const json& j) {
    constexpr const char* where = "scale_round::from_json";
    const auto scale = detail::get_field<double>(j, where, "scale");
    const auto mode = detail::get_field<std::string>(j, where, "out_of_range");
    out_of_range m{};
    if (mode == "error") m = out_of_range::error;
    else if (mode == "saturate") m = out_of_range::saturate;
    else if (mode == "unchecked") m = out_of_range::unchecked;
    else detail::raise<format_error>(where, ": field 'out_of_range' is '", mode, "', expected error, saturate or unchecked");
    if (!std::isfinite(scale) || scale <= 0)
      detail::raise<format_error>(where, ": field 'scale' is ", scale, ", expected a finite value > 0");
    scale_round q(scale, m);
    if (j.contains("alphabet")) {
      const auto a = detail::get_field<std::array<symbol, 2>>(j, where, "alphabet");
      if (a[1] < a[0]) detail::raise<format_error>(where, ": field 'alphabet' [", a[0], ", ", a[1], "] is empty");
      q.alphabet_ = symbol_range{a[0], a[1]};
    }
    return q;
  }

 private:
  static const char* mode_name(out_of_range m) {
    switch (m) {
      case out_of_range::saturate: return "saturate";
      case out_of_range::unchecked: return "unchecked";
      default: return "error";
    }
  }

  // One coefficient → symbol; `pos` only for the message.
  template <Real S>
  [[nodiscard]] symbol round_one(S x, index pos) const {
    const S r = round_even<S>(static_cast<S>(scale_) * x);
    // int32 bounds are exact in double; in float, 2^31 is exact and is the first value out of range.
    if (!(r >= S(-2147483648.0) && r < S(2147483648.0))) [[unlikely]]
      detail::raise<invalid_input>("scale_round::quantize: coefficient ", x, " at flat index ", pos, " times scale ",
                                   scale_, " is ", r, ", outside the int32 symbol range");
    return static_cast<symbol>(r);
  }

  template <Real S>
  [[nodiscard]] matrix_i quantize_impl(const Eigen::Ref<const matrix<S>>& x) const {
    const index rows = x.rows(), cols = x.cols(), ld = x.outerStride();
    matrix_i out(rows, cols);
    const S g = static_cast<S>(scale_);
    // Fast path, branch-free so it vectorizes (SSE2 included): one pass rounds, converts and tracks whether every
    // rounded value is an int32 (NaN is not) and the symbols' range, in S (min/max of doubles are SSE2, of int32
    // not). Anything unusual (beyond int32, outside the alphabet) is redone by the element-wise path below, which
    // raises or saturates exactly as before, at the first offender. A contiguous input (the common R×D chunk) is one
    // flat run of rows·cols values, so the loop runs over the whole chunk instead of a few columns per row.
    const bool flat = ld == cols || rows == 1;
    const index runs = flat ? 1 : rows, run = flat ? rows * cols : cols;
    bool representable = true;
    S lo = std::numeric_limits<S>::infinity(), hi = -std::numeric_limits<S>::infinity();
    for (index r = 0; r < runs; ++r) {
      const S* row = x.data() + r * ld;
      symbol* o = out.data() + r * run;
      for (index c = 0; c < run; ++c) {
        const S v = round_even<S>(g * row[c]);
        const bool fits = (v >= S(-2147483648.0)) & (v < S(2147483648.0));
        representable &= fits;
        o[c] = static_cast<symbol>(fits ? v : S(0));  // converting a value beyond int32 would be undefined
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (representable) {
      const bool checked = alphabet_ && mode_ != out_of_range::unchecked;
      if (!checked || out.size() == 0) return out;
      if (alphabet_->contains(static_cast<symbol>(lo)) && alphabet_->contains(static_cast<symbol>(hi))) return out;
    }
    for (index r = 0; r < rows; ++r) {
      for (index c = 0; c < cols; ++c) {
        symbol s = round_one<S>(x(r, c), r * cols + c);
        if (alphabet_ && mode_ != out_of_range::unchecked && !alphabet_->contains(s)) [[unlikely]] {
          if (mode_ == out_of_range::saturate) {
            s = std::clamp(s, alphabet_->lo, alphabet_->hi);
          } else {
            detail::raise<invalid_input>("scale_round::quantize: symbol ", s, " (coefficient row ", r, ", dim ", c,
                                         ") is outside the fitted alphabet [", alphabet_->lo, ", ", alphabet_->hi,
                                         "]; refit on wider data or construct with out_of_range::saturate");
          }
        }
        out(r, c) = s;
      }
    }
    return out;
  }

  double scale_ = 10.0;
  out_of_range mode_ = out_of_range::error;
  std::optional<symbol_range> alphabet_;
};
}  // namespace policy
using scale_round = policy::scale_round<>;

static_assert(Quantizer<scale_round>);

}  // namespace acttok
