// SPDX-License-Identifier: Apache-2.0
// acttok: fixed-length chunks with a stride (FAST, binning, VQ, Fourier).
#pragma once

#include "acttok/chunk/concepts.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/window.hpp"  // extract_window, with the chunkers

#include <vector>

namespace acttok {

namespace policy {
/// Windows of `horizon` rows starting every `stride` rows. Every row of an episode is covered and at most one
/// window is padded: windows start at 0, s, 2s, … and stop after the first one that reaches the episode's end;
/// its rows past the end repeat the last action. An episode shorter than H gives one padded window.
template <class = void>
class fixed_chunker {
 public:
  static constexpr std::string_view kind = "fixed";

  /// @throws invalid_input unless horizon >= 1 and stride >= 1
  explicit fixed_chunker(index horizon = 10, index stride = 1) : horizon_(horizon), stride_(stride) {
    if (horizon < 1) detail::raise<invalid_input>("fixed_chunker: horizon is ", horizon, ", expected at least 1");
    if (stride < 1) detail::raise<invalid_input>("fixed_chunker: stride is ", stride, ", expected at least 1");
  }

  template <class F>
  [[nodiscard]] std::vector<window> windows(const matrix_d& episode, const F& /*complexity*/) const {
    return windows(episode.rows());
  }
  /// Windows of an episode of n steps. @throws invalid_input if n < 1
  [[nodiscard]] std::vector<window> windows(index n) const {
    if (n < 1) detail::raise<invalid_input>("fixed_chunker::windows: episode has ", n, " steps, expected at least 1");
    std::vector<window> out;
    out.reserve(static_cast<std::size_t>((n + stride_ - 1) / stride_));
    for (index start = 0; start < n; start += stride_) {
      out.push_back({start, horizon_});
      if (start + horizon_ >= n) break;  // this window reaches the end: the episode is covered
    }
    return out;
  }

  [[nodiscard]] index max_length() const noexcept { return horizon_; }
  [[nodiscard]] index horizon() const noexcept { return horizon_; }
  [[nodiscard]] index stride() const noexcept { return stride_; }

  [[nodiscard]] json to_json() const { return {{"kind", kind}, {"horizon", horizon_}, {"stride", stride_}}; }
  [[nodiscard]] static fixed_chunker from_json(const json& j) {
    const auto h = detail::get_field<index>(j, "fixed_chunker::from_json", "horizon");
    const auto s = detail::get_field<index>(j, "fixed_chunker::from_json", "stride");
    if (h < 1 || s < 1)
      detail::raise<format_error>("fixed_chunker::from_json: horizon ", h, " and stride ", s, " must be at least 1");
    return fixed_chunker(h, s);
  }

 private:
  index horizon_ = 10;
  index stride_ = 1;
};
}  // namespace policy
using fixed_chunker = policy::fixed_chunker<>;

static_assert(Chunker<fixed_chunker>);

}  // namespace acttok
