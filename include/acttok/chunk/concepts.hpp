// SPDX-License-Identifier: Apache-2.0
// acttok: the Chunker role (episode → windows of possibly different lengths).
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <concepts>
#include <vector>

namespace acttok {

/// Rows [start, start + length) of an episode. Rows past the episode's end repeat its last action.
struct window {
  index start = 0;
  index length = 0;
  friend bool operator==(const window&, const window&) = default;
};

namespace detail {
/// Stand-in for the tokenizer's complexity measure (count of non-zero quantized coefficients of a chunk).
struct complexity_archetype {
  index operator()(const matrix_d& chunk) const;
};
}  // namespace detail

/// A Chunker says which windows of an episode become chunks. Complexity-driven chunkers measure a candidate chunk
/// with the tokenizer's own transform and quantizer through the `complexity` callable, never a DCT of their own.
/// Optional: `template <class F> void fit(const dataset<double>& normalized, F&& complexity)` (calibration), or the
/// same with a third argument, `unsigned threads`, which the tokenizer passes its fit_options::threads.
template <class K>
concept Chunker = std::copy_constructible<K> && Serializable<K> &&
  requires(const K k, const matrix_d& episode, const detail::complexity_archetype& complexity) {
    { k.windows(episode, complexity) } -> std::same_as<std::vector<window>>;
    { k.max_length() } -> std::convertible_to<index>;  // longest chunk produced: bound for decode and buffers
  };

}  // namespace acttok
