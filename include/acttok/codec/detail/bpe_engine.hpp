// SPDX-License-Identifier: Apache-2.0
// acttok: byte-pair-encoding engine over integer ids: HF-exact training (fast) and rank-ordered encoding.
#pragma once

// In the order the pieces depend on one another (the compiler then sees the definitions in the same order wherever
// the engine is included).
#include "acttok/codec/detail/bpe_memory.hpp"
#include "acttok/codec/detail/bpe_pair_table.hpp"
#include "acttok/codec/detail/bpe_vocab.hpp"
#include "acttok/codec/detail/bpe_model.hpp"
#include "acttok/codec/detail/bpe_trainer_lists.hpp"
#include "acttok/codec/detail/bpe_trainer.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

namespace acttok::detail {

/// Picks the node layout (narrow when every id and word length fits) and runs the trainer.
template <class = void>
[[nodiscard]] inline bpe_model train_bpe_impl(std::span<const bpe_word> words, std::vector<bpe_word>* owned,
                                              std::int32_t alphabet_size, const bpe_train_options& options) {
  std::size_t longest = 0;
  for (const auto& w : words) longest = std::max(longest, w.symbols.size());
  const bool narrow = std::max<std::int64_t>(alphabet_size, options.vocab_size) <= bpe_narrow_nodes::max_ids &&
                      longest <= bpe_narrow_nodes::max_word_length;
  std::vector<bpe_merge> merges;
  if (narrow) {
    bpe_trainer<bpe_narrow_nodes> trainer(words, owned, alphabet_size, options);
    merges = trainer.run();
  } else {
    bpe_trainer<bpe_wide_nodes> trainer(words, owned, alphabet_size, options);
    merges = trainer.run();
  }
  return bpe_model(alphabet_size, std::move(merges));
}

/// Trains BPE on `words` and returns the model. Reproduces the Hugging Face `BpeTrainer` merge sequence exactly
/// (tokenizers/src/models/bpe/trainer.rs, word.rs) when given the same words with the alphabet numbered by code
/// point: pair counts with overlapping windows, the queue ordered by count then the smaller (left, right) pair,
/// lazy re-push of stale counts, merges applied only to the words of the popped entry's set, reuse of an existing
/// token (the merge is recorded, the vocab does not grow), the stop rules (vocab_size reached, queue empty, best
/// count < 1 or < min_frequency) and max_token_length. Where HF's order depends on HashMap iteration (two queue
/// entries for the same pair with the same count), the entry queued first pops first.
/// @param words          base-id words with counts; duplicates behave as one word with the summed count
/// @param alphabet_size  base ids are [0, alphabet_size); all of them are in the vocabulary, used or not
/// @throws invalid_input  if alphabet_size < 1, a symbol is outside [0, alphabet_size) (naming word and position),
///                        or there are 2^31 words or 2^32 - 1 symbols or more
template <class = void>
[[nodiscard]] inline bpe_model train_bpe(std::span<const bpe_word> words, std::int32_t alphabet_size,
                                         const bpe_train_options& options) {
  return train_bpe_impl(words, nullptr, alphabet_size, options);
}

/// As above, taking the words over: each word's symbols are freed as soon as they are copied into the trainer, so
/// the input and the trainer's copy are not both held at the peak. `words` keeps the counts, with empty symbols.
template <class = void>
[[nodiscard]] inline bpe_model train_bpe(std::vector<bpe_word>&& words, std::int32_t alphabet_size,
                                         const bpe_train_options& options) {
  return train_bpe_impl(words, &words, alphabet_size, options);
}

}  // namespace acttok::detail
