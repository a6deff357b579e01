// SPDX-License-Identifier: Apache-2.0
// acttok: the Chunker role (episode → windows of possibly different lengths).
#pragma once

#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"
#include "acttok/core/window.hpp"

#include <concepts>
#include <vector>

namespace acttok {

namespace detail {
/// Stand-in for the tokenizer's complexity measure (count of non-zero quantized coefficients of a chunk).
struct complexity_archetype {
  index operator()(const matrix_d& chunk) const;
};
}  // namespace detail

/// A Chunker says which windows of an episode become chunks. Complexity-driven chunkers measure a candidate chunk
/// with the tokenizer's own transform and quantizer through the `complexity` callable, never a DCT of their own.
/// Optional: CalibratedChunker or ThreadedCalibratedChunker (below), calibration on the normalized episodes.
template <class K>
concept Chunker = std::copy_constructible<K> && Serializable<K> &&
  requires(const K k, const matrix_d& episode, const detail::complexity_archetype& complexity) {
    { k.windows(episode, complexity) } -> std::same_as<std::vector<window>>;
    { k.max_length() } -> std::convertible_to<index>;  // longest chunk produced: bound for decode and buffers
  };

// Optional hooks the tokenizer uses when a chunker has them; F is the tokenizer's complexity measure.

/// A chunker calibrated on the normalized training episodes (Stable-FAST's target complexity).
template <class K, class F>
concept CalibratedChunker = requires(K k, const dataset<double>& normalized, const F& complexity) {
  k.fit(normalized, complexity);
};

/// A calibrated chunker that also takes the number of threads (the tokenizer passes its fit_options::threads).
template <class K, class F>
concept ThreadedCalibratedChunker =
  requires(K k, const dataset<double>& normalized, const F& complexity, unsigned threads) {
    k.fit(normalized, complexity, threads);
  };

/// A chunker that cuts an episode into consecutive chunks itself, as a runtime executing them one after another
/// does: from step 0, each tile is the chunker's own decision for the step where the previous tile ended
/// (Stable-FAST's and the token-targeted lengths at that start). Without it, tokenizer::tiles takes the tiles from
/// the chunker's windows (detail::tile), which is exact for fixed chunkers.
template <class K, class F>
concept TilingChunker = requires(const K k, const matrix_d& episode, const F& complexity) {
  { k.tiles(episode, complexity) } -> std::same_as<std::vector<window>>;
};

/// A chunker that measures candidate chunks with the tokenizer's own codec (the token-targeted chunker): the
/// tokenizer hands it the fitted codec at the end of fit.
template <class K, class C>
concept CodecCountingChunker = requires(K k, const C& codec) { k.count_with(codec); };

}  // namespace acttok
