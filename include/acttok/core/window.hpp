// SPDX-License-Identifier: Apache-2.0
// acttok: a window of an episode and its extraction with the last action repeated past the end.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <vector>

namespace acttok {

/// Rows [start, start + length) of an episode. Rows past the episode's end repeat its last action.
struct window {
  index start = 0;
  index length = 0;
  friend bool operator==(const window&, const window&) = default;
};

/// Rows [w.start, w.start + w.length) of `episode`; rows past its end repeat the last action (FAST/Stable-FAST
/// padding). @throws invalid_input if the episode is empty or the window starts outside it
template <Real S>
[[nodiscard]] matrix<S> extract_window(const Eigen::Ref<const matrix<S>>& episode, window w) {
  const index n = episode.rows();
  if (n < 1 || w.start < 0 || w.start >= n || w.length < 1)
    detail::raise<invalid_input>("extract_window: window [", w.start, ", +", w.length, ") does not start inside an ",
                                 "episode of ", n, " steps");
  matrix<S> out(w.length, episode.cols());
  const index real = std::min(w.length, n - w.start);
  out.topRows(real) = episode.middleRows(w.start, real);
  for (index r = real; r < w.length; ++r) out.row(r) = episode.row(n - 1);
  return out;
}

namespace detail {
/// Non-overlapping windows that tile an episode of `n` steps, taken from a chunker's windows `all` (sorted by
/// start): from step 0, each tile is the window that starts where the previous tile ended; where none starts there,
/// the tile takes the length of the next window that starts later (or of the last window). For fixed chunkers this
/// is exactly fixed_chunker(H, H). A variable-length chunker cuts its own tiles instead (TilingChunker), so that
/// each tile is its decision for the tile's start.
template <class = void>
[[nodiscard]] std::vector<window> tile(const std::vector<window>& all, index n) {
  std::vector<window> out;
  if (all.empty()) return out;
  std::size_t i = 0;
  for (index next = 0; next < n;) {
    while (i < all.size() && all[i].start < next) ++i;
    const index length = i < all.size() ? all[i].length : all.back().length;
    out.push_back({next, length});
    next += length;
  }
  return out;
}
}  // namespace detail

}  // namespace acttok
