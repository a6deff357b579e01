// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE trainer: Hugging Face BpeTrainer's merge sequence, reproduced over integer ids.
#pragma once

#include "acttok/codec/detail/bpe_memory.hpp"
#include "acttok/codec/detail/bpe_pair_table.hpp"
#include "acttok/codec/detail/bpe_trainer_lists.hpp"
#include "acttok/codec/detail/bpe_vocab.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <thread>
#include <vector>

namespace acttok::detail {

/// A training word over base ids, with its multiplicity (HF: one entry of the trainer's word-count map).
struct bpe_word {
  std::vector<token_id> symbols;
  std::uint64_t count;
};

/// Training settings; the names and the stop rules are Hugging Face `BpeTrainer`'s.
struct bpe_train_options {
  std::int64_t vocab_size;           // stop when alphabet + distinct tokens reaches it (alphabet counts)
  std::uint64_t min_frequency = 2;   // stop when the best pair count is below it (HF: `min_frequency > count`)
  std::size_t max_token_length = 0;  // HF BpeTrainer max_token_length semantics; 0 = unlimited
  unsigned threads = 0;              // 0 = std::thread::hardware_concurrency()
};

/// The trainer behind train_bpe. Reproduces HF `BpeTrainer::do_train` (models/bpe/trainer.rs) and `Word::merge`
/// (word.rs) merge for merge, but with linked arrays and per-pair occurrence lists instead of rescanning and
/// shifting whole words:
/// - words live in one global array of nodes (bpe_narrow_nodes, 4 bytes, when ids and word lengths allow; else
///   bpe_wide_nodes). A position's word is found through a 1-in-64 block index, not stored per position.
/// - per pair: HF's `pair_counts` value (same arithmetic, same quirks), and a list of positions where the pair was
///   formed, invalidated lazily (checked against the nodes when read, compacted when mostly stale).
/// - the queue holds HF's `Merge` entries: (count, pair, set of words). The word sets are HF's `where_to_update`
///   sets (delta-varint coded in one arena, single words inline: most entries never pop, and their sets would
///   otherwise be most of the memory); a merge touches only words in the popped entry's set, as HF does.
template <class Nodes>
class bpe_trainer {
 public:
  /// Loads the words; with `owned` (the same words, handed over by the caller), frees each word's symbols once
  /// copied.
  bpe_trainer(std::span<const bpe_word> words, std::vector<bpe_word>* owned, std::int32_t alphabet_size,
              const bpe_train_options& options)
      : alphabet_size_(alphabet_size), options_(options), vocab_(alphabet_size) {
    scan_threads_ = options_.threads != 0 ? options_.threads : std::thread::hardware_concurrency();
    scan_threads_ = std::clamp(scan_threads_, 1U, 8U);
    load_words(words, owned);
    count_pairs();
  }

  /// Runs the merge loop and returns the merges in rank order.
  std::vector<bpe_merge> run() {
    std::vector<bpe_merge> merges;
    const std::uint64_t min_frequency = options_.min_frequency;
    while (true) {
      // HF stops as soon as `word_to_id.len() >= vocab_size`, checked before each pop; the alphabet counts
      if (vocab_.size() >= options_.vocab_size) break;
      if (queue_.empty()) break;
      const bpe_merge_queue::entry top = queue_.pop();
      const std::uint32_t p = find_pair(top.key);  // every queued pair is indexed (pairs are never dropped)
      const std::int64_t current = pairs_[p].count;
      if (top.count != current) {
        // Lazy re-push of a stale count (HF: `top.count = pair_counts[&top.pair]; queue.push(top)`), keeping the
        // entry's word set. The count is never negative here: a queued pair's count is >= its true count.
        ACTTOK_ASSERT(current >= 0);
        queue_.push(current, top.key, top.set);
        continue;
      }
      // HF: `if top.count < 1 || self.min_frequency > top.count { break; }`
      if (top.count < 1 || min_frequency > static_cast<std::uint64_t>(top.count)) break;
      const token_id l = left_of(top.key), r = right_of(top.key);
      // A merge whose expansion already exists reuses that token: the merge is recorded, the vocab does not grow
      // (HF looks the concatenated string up in `word_to_id`). This happens when the same pair is merged again
      // from a second queue entry, or when (a, bc) follows (ab, c).
      token_id id = vocab_.find_concat(l, r);
      if (id < 0) id = vocab_.add_concat(l, r);
      merges.push_back({l, r, id});
      apply(top.set, p, l, r, id);
    }
    return merges;
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint32_t lookahead = 16;  // prefetch distance in position lists
  using node = typename Nodes::node;

  struct pair_state {
    std::uint64_t key = 0;   // bpe_pair_key(left, right)
    std::int64_t count = 0;  // HF's pair_counts[pair] (HF keeps it in i32; int64 cannot overflow here)
    bpe_pos_list where;      // positions where the pair was formed, stale ones dropped lazily; where.live
                             // counts the adjacencies that exist now (for compaction only)
  };

  /// Pair states in fixed chunks: the store grows to millions of pairs, and a vector would move (and fault in)
  /// all of them on every doubling.
  class pair_store {
   public:
    static constexpr std::size_t chunk = 4096;
    [[nodiscard]] std::size_t size() const noexcept { return size_; }
    pair_state& operator[](std::size_t i) noexcept { return chunks_[i / chunk][i % chunk]; }
    const pair_state& operator[](std::size_t i) const noexcept { return chunks_[i / chunk][i % chunk]; }
    pair_state& emplace_back() {
      if (size_ % chunk == 0) chunks_.push_back(std::make_unique<pair_state[]>(chunk));
      return (*this)[size_++];
    }
    void resize(std::size_t n) {
      while (size_ < n) emplace_back();
    }

   private:
    std::vector<std::unique_ptr<pair_state[]>> chunks_;
    std::size_t size_ = 0;
  };

  /// A word set being collected in the current step (HF's where_to_update[pair]).
  struct pending_set {
    std::uint32_t pair;
    std::uint32_t first_word;
    std::uint32_t last_word;
    std::uint32_t buffer;  // index into buffers_ once a second word arrives, else none
    std::uint32_t slot;    // its slot in pending_slots_
  };

  [[nodiscard]] static token_id left_of(std::uint64_t key) noexcept { return static_cast<token_id>(key >> 32); }
  [[nodiscard]] static token_id right_of(std::uint64_t key) noexcept {
    return static_cast<token_id>(key & 0xFFFFFFFFU);
  }

  void load_words(std::span<const bpe_word> words, std::vector<bpe_word>* owned) {
    std::size_t total = 0;
    for (const auto& w : words) total += w.symbols.size();
    // word ids must fit a set handle (31 bits), positions a node link (32 bits, none reserved)
    if (words.size() >= bpe_word_sets::single || total >= none)
      raise<invalid_input>("train_bpe: ", words.size(), " words of ", total,
                           " symbols in total; at most 2147483647 words and 4294967294 symbols are supported");
    if (alphabet_size_ < 1) raise<invalid_input>("train_bpe: alphabet_size is ", alphabet_size_, "; expected >= 1");
    word_begin_.resize(words.size() + 1);
    word_count_.resize(words.size());
    nodes_.resize(total);
    block_word_.resize(total / block + 2);
    std::size_t g = 0;
    for (std::size_t w = 0; w < words.size(); ++w) {
      word_begin_[w] = static_cast<std::uint32_t>(g);
      word_count_[w] = words[w].count;
      const auto& s = words[w].symbols;
      for (std::size_t i = 0; i < s.size(); ++i, ++g) {
        if (s[i] < 0 || s[i] >= alphabet_size_) [[unlikely]]
          raise<invalid_input>("train_bpe: symbol ", s[i], " at position ", i, " of word ", w,
                               " is outside the alphabet [0, ", alphabet_size_, ")");
        const auto pos = static_cast<std::uint32_t>(g);
        nodes_[g] = Nodes::live(s[i], pos, i + 1 < s.size() ? pos + 1 : none);
        if (g % block == 0) block_word_[g / block] = static_cast<std::uint32_t>(w);
      }
      if (owned != nullptr) std::vector<token_id>().swap((*owned)[w].symbols);
    }
    word_begin_[words.size()] = static_cast<std::uint32_t>(g);
    // the blocks past the last position point at the last word, so a search range always ends in a valid word
    for (std::size_t b = (total + block - 1) / block; b < block_word_.size(); ++b)
      block_word_[b] = static_cast<std::uint32_t>(words.empty() ? 0 : words.size() - 1);
    word_mark_.assign(words.size(), 0);
  }

  [[nodiscard]] token_id sym(std::uint32_t g) const noexcept { return Nodes::sym(nodes_[g]); }
  [[nodiscard]] std::uint32_t next(std::uint32_t g) const noexcept { return Nodes::next(nodes_[g], g); }

  /// The word holding position g: a binary search between the words at the two block boundaries around g.
  [[nodiscard]] std::uint32_t word_of(std::uint32_t g) const noexcept {
    const std::uint32_t lo = block_word_[g / block], hi = block_word_[g / block + 1];
    const auto it = std::upper_bound(word_begin_.begin() + lo, word_begin_.begin() + hi + 1, g);
    return static_cast<std::uint32_t>(it - word_begin_.begin() - 1);
  }

  /// HF `count_pairs`: every window of two symbols counts, overlapping ones included ("aaa" gives (a, a) twice),
  /// weighted by the word's count; each pair's word set is every word containing it. Words are split over threads
  /// in contiguous ranges; each thread counts into its own table, then writes its positions into the global lists
  /// at precomputed offsets, so the lists come out in position order regardless of the thread count.
  void count_pairs() {
    const std::size_t n_words = word_count_.size();
    unsigned threads = options_.threads != 0 ? options_.threads : std::thread::hardware_concurrency();
    if (threads == 0) threads = 1;
    const std::size_t total = nodes_.size();
    // below ~64k symbols per thread, starting threads costs more than it saves
    threads = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, total / 65536 + 1)));
    std::vector<std::size_t> cut(threads + 1, n_words);
    cut[0] = 0;
    for (unsigned t = 1; t < threads; ++t) {
      const auto target = static_cast<std::uint32_t>(total * t / threads);
      cut[t] = static_cast<std::size_t>(std::lower_bound(word_begin_.begin(), word_begin_.end() - 1, target) -
                                        word_begin_.begin());
      cut[t] = std::max(cut[t], cut[t - 1]);
    }

    struct local_pair {
      std::uint64_t key;
      std::int64_t count = 0;
      std::uint32_t occurrences = 0;
    };
    struct local_state {
      bpe_pair_table index;
      std::vector<local_pair> pairs;
      std::vector<std::uint32_t> global, where_at;
    };
    std::vector<local_state> local(threads);

    auto pass = [&](unsigned t, bool fill) {
      local_state& ls = local[t];
      for (std::size_t w = cut[t]; w < cut[t + 1]; ++w) {
        const std::uint32_t b = word_begin_[w], e = word_begin_[w + 1];
        for (std::uint32_t g = b; g + 1 < e; ++g) {
          const std::uint64_t key = bpe_pair_key(sym(g), sym(g + 1));
          if (!fill) {
            bool inserted = false;
            const std::uint32_t li = ls.index.insert(key, static_cast<std::uint32_t>(ls.pairs.size()), inserted);
            if (inserted) ls.pairs.push_back(local_pair{key});
            local_pair& lp = ls.pairs[li];
            lp.count += static_cast<std::int64_t>(word_count_[w]);
            ++lp.occurrences;
          } else {
            const std::uint32_t li = ls.index.find(key);
            pairs_[ls.global[li]].where.data()[ls.where_at[li]++] = g;
          }
        }
      }
    };
    run_threads(threads, [&](unsigned t) { pass(t, false); });

    // global pair indices in key order, so everything downstream is independent of the thread count
    std::vector<std::uint64_t> keys;
    for (const auto& ls : local)
      for (const auto& lp : ls.pairs) keys.push_back(lp.key);
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    pairs_.resize(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) pairs_[i].key = keys[i];
    rebuild_index(keys.size());
    std::vector<std::uint32_t> where_size(keys.size(), 0);
    for (auto& ls : local) {
      ls.global.resize(ls.pairs.size());
      ls.where_at.resize(ls.pairs.size());
      for (std::size_t li = 0; li < ls.pairs.size(); ++li) {
        local_pair& lp = ls.pairs[li];
        const std::uint32_t gi = find_pair(lp.key);
        ls.global[li] = gi;
        ls.where_at[li] = where_size[gi];
        where_size[gi] += lp.occurrences;
        pairs_[gi].count += lp.count;
      }
    }
    for (std::size_t i = 0; i < keys.size(); ++i) {
      pairs_[i].where.assign_size(where_size[i]);
      pairs_[i].where.live = where_size[i];
    }
    run_threads(threads, [&](unsigned t) { pass(t, true); });
    local.clear();
    // Each pair's word set (HF's initial where_to_update) from its position list, which is in position order, so
    // the words come ascending; pairs are independent, so threads take interleaved pairs.
    std::vector<std::vector<std::uint8_t>> bytes(keys.size());
    std::vector<std::uint32_t> first(keys.size(), none);
    run_threads(threads, [&](unsigned t) {
      for (std::size_t i = t; i < keys.size(); i += threads) {
        std::uint32_t last = none;
        for (const std::uint32_t g : pairs_[i].where.view()) {
          const std::uint32_t w = word_of(g);
          if (w == last) continue;
          if (last == none)
            first[i] = w;
          else if (bytes[i].empty())
            bpe_word_sets::append(bytes[i], none, first[i]), bpe_word_sets::append(bytes[i], first[i], w);
          else
            bpe_word_sets::append(bytes[i], last, w);
          last = w;
        }
      }
    });

    // HF pushes every pair with count > 0 (the order among distinct pairs does not matter: they never tie)
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (pairs_[i].count <= 0) continue;
      const std::uint32_t set = bytes[i].empty() ? (bpe_word_sets::single | first[i]) : sets_.add(bytes[i]);
      std::vector<std::uint8_t>().swap(bytes[i]);
      queue_.push(pairs_[i].count, pairs_[i].key, set);
    }
  }

  // f(t) for t in [0, threads), on the shared pool.
  template <class F>
  static void run_threads(unsigned threads, F&& f) {
    thread_pool::shared().run(threads, threads, [&](std::size_t t) { f(static_cast<unsigned>(t)); });
  }

  [[nodiscard]] bool is_pair_at(std::uint32_t g, token_id l, token_id r) const noexcept {
    const node a = nodes_[g];
    if (Nodes::sym(a) != l) return false;
    const std::uint32_t h = Nodes::next(a, g);
    return h != none && sym(h) == r;
  }
  /// The live position before g in its word, or none (through the back link stored in an absorbed position).
  [[nodiscard]] std::uint32_t prev_of(std::uint32_t g, std::uint32_t w) const noexcept {
    if (g == word_begin_[w]) return none;
    const node p = nodes_[g - 1];
    return Nodes::sym(p) >= 0 ? g - 1 : Nodes::back(p, g - 1);
  }

  /// Merges pair p = (l, r) in the words of the popped entry's set (HF: `Word::merge` on each word of `top.pos`),
  /// then queues the pairs that gained an occurrence (HF drains `where_to_update` into the queue).
  void apply(std::uint32_t set, std::uint32_t p, token_id l, token_id r, token_id id) {
    ++stamp_;
    if (left_pairs_.size() < static_cast<std::size_t>(vocab_.size())) {
      left_pairs_.resize(static_cast<std::size_t>(vocab_.size()));
      right_pairs_.resize(static_cast<std::size_t>(vocab_.size()));
    }
    sets_.for_each(set, [&](std::uint32_t w) { word_mark_[w] = stamp_; });
    sets_.release(set);
    // Collect the live occurrences in marked words; keep the ones in other words (a later entry for this pair may
    // cover them), drop the stale ones.
    bpe_pos_list& where = pairs_[p].where;
    hits_.clear();
    // at most one hit per listed position: one exact allocation instead of doublings that overshoot (the first
    // merges have the longest lists, so this happens a few times)
    if (hits_.capacity() < where.size()) hits_.reserve(where.size());
    std::uint32_t keep = 0;
    std::uint32_t* list = where.data();
    const std::uint32_t n = where.size();
    if (n >= parallel_scan && scan_threads_ > 1) {
      keep = scan_parallel(list, n, l, r);
    } else {
      for (std::uint32_t k = 0; k < n; ++k) {
        if (k + lookahead < n) prefetch(&nodes_[list[k + lookahead]]);
        const std::uint32_t g = list[k];
        if (!is_pair_at(g, l, r)) continue;
        const std::uint32_t w = word_of(g);
        if (word_mark_[w] == stamp_)
          hits_.push_back(g);
        else
          list[keep++] = g;
      }
    }
    where.truncate(keep);
    // Left to right within each word, as HF's scan; positions never move, so position order is that order.
    if (!std::is_sorted(hits_.begin(), hits_.end())) std::sort(hits_.begin(), hits_.end());
    std::uint32_t w = 0;
    for (std::size_t k = 0; k < hits_.size(); ++k) {
      if (k + lookahead < hits_.size()) {
        const std::uint32_t ahead = hits_[k + lookahead];
        prefetch(&nodes_[ahead]);
        if (ahead > 0) prefetch(&nodes_[ahead - 1]);
      }
      const std::uint32_t g = hits_[k];
      // the word again (not stored with the hit, which would double the largest buffer of the first merges);
      // consecutive hits are mostly in the same word
      if (g >= word_begin_[w + 1] || g < word_begin_[w]) w = word_of(g);
      // HF's scan resumes after the new symbol, so in "aaa" the (a, a) at 1 is gone once 0 merged: re-check
      if (is_pair_at(g, l, r)) merge_at(g, w, id, p, l, r);
    }
    for (const pending_set& ps : pending_) {
      const pair_state& qs = pairs_[ps.pair];
      pending_slots_[ps.slot] = none;
      // HF: `if count > 0 { queue.push(..) }`; the drained set is dropped either way
      if (qs.count <= 0) continue;
      std::uint32_t h = bpe_word_sets::single | ps.first_word;
      if (ps.buffer != none) h = sets_.add(buffers_[ps.buffer]);
      queue_.push(qs.count, qs.key, h);
    }
    for (const pending_set& ps : pending_) {
      if (ps.buffer == none) continue;
      auto& b = buffers_[ps.buffer];
      b.clear();
      if (b.capacity() > 4096) std::vector<std::uint8_t>().swap(b);  // one big step must not pin its buffers
      free_buffers_.push_back(ps.buffer);
    }
    pending_.clear();
  }

  /// The scan of a long list (the first merges of frequent pairs: millions of positions) on scan_threads_ threads:
  /// each filters a contiguous part in place and collects its hits; the parts are then joined in list order, so
  /// hits_ and the kept positions come out exactly as from the serial loop. Reads only the nodes, word tables and
  /// marks, which no thread writes. Returns the number of kept positions, moved to the front of `list`.
  std::uint32_t scan_parallel(std::uint32_t* list, std::uint32_t n, token_id l, token_id r) {
    const unsigned t_count = scan_threads_;
    std::vector<std::uint32_t> begin(t_count + 1), kept(t_count), found(t_count);
    for (unsigned t = 0; t <= t_count; ++t) begin[t] = static_cast<std::uint32_t>(std::uint64_t{n} * t / t_count);
    // each part's hits go to the same range of hits_ as its positions in the list (at most one hit per position),
    // then move left behind the previous part's: no second buffer
    hits_.resize(n);
    auto* const hits = hits_.data();
    run_threads(t_count, [&](unsigned t) {
      std::uint32_t keep = begin[t], hit = begin[t];
      for (std::uint32_t k = begin[t], e = begin[t + 1]; k < e; ++k) {
        if (k + lookahead < e) prefetch(&nodes_[list[k + lookahead]]);
        const std::uint32_t g = list[k];
        if (!is_pair_at(g, l, r)) continue;
        const std::uint32_t w = word_of(g);
        if (word_mark_[w] == stamp_)
          hits[hit++] = g;
        else
          list[keep++] = g;
      }
      kept[t] = keep - begin[t];
      found[t] = hit - begin[t];
    });
    std::uint32_t keep = kept[0], hit = found[0];
    for (unsigned t = 1; t < t_count; ++t) {
      std::copy(list + begin[t], list + begin[t] + kept[t], list + keep);  // moves left: the ranges are in order
      std::copy(hits + begin[t], hits + begin[t] + found[t], hits + hit);
      keep += kept[t];
      hit += found[t];
    }
    hits_.resize(hit);
    return keep;
  }

  /// One merge of (l, r) at position g, with HF's change list: (prev, l) -1 and (prev, new) +1 before it,
  /// (r, next) -1 and (new, next) +1 after it, each weighted by the word's count. The merged pair's own count is
  /// not decreased (HF quirk: `pair_counts[pair]` keeps its value, and a later entry for the same pair can merge
  /// again). A +1 is made only when the two tokens' lengths sum to less than max_token_length (HF:
  /// `a.len + b.len < max_length`, strictly); such pairs never get a count, so they are not tracked at all.
  void merge_at(std::uint32_t g, std::uint32_t w, token_id id, std::uint32_t p, token_id l, token_id r) {
    const auto c = static_cast<std::int64_t>(word_count_[w]);
    const std::uint32_t h = next(g);
    const std::uint32_t before = prev_of(g, w);
    const std::uint32_t after = next(h);
    --pairs_[p].where.live;
    const std::size_t max_len =
        options_.max_token_length == 0 ? std::numeric_limits<std::size_t>::max() : options_.max_token_length;
    const std::size_t new_len = vocab_.length(id);
    if (before != none) {
      const token_id a = sym(before);
      neighbour_pairs& e = neighbour(left_pairs_, a, bpe_pair_key(a, l));
      lose(e.lost, c);
      if (vocab_.length(a) + new_len < max_len) {
        if (e.gained == none) e.gained = find_or_add_pair(bpe_pair_key(a, id));
        gain(e.gained, before, w, c);
      }
    }
    nodes_[g] = Nodes::live(id, g, after);
    Nodes::absorb(nodes_[h]);
    if (after != none) {
      // back link: the absorbed position ending the new span points at its start
      Nodes::set_back(nodes_[after - 1], after - 1, g);
      const token_id b = sym(after);
      neighbour_pairs& e = neighbour(right_pairs_, b, bpe_pair_key(r, b));
      lose(e.lost, c);
      if (new_len + vocab_.length(b) < max_len) {
        if (e.gained == none) e.gained = find_or_add_pair(bpe_pair_key(id, b));
        gain(e.gained, g, w, c);
      }
    }
  }

  /// The pairs one step's merges change next to neighbour token t: (t, l) and (t, id) on the left, (r, t) and
  /// (id, t) on the right. They depend on t alone, and a step meets few distinct neighbours, so their ids are
  /// looked up once per step and neighbour instead of hashing into the (cache-cold) pair index at every merge.
  struct neighbour_pairs {
    std::uint32_t stamp = 0;  // the step the ids belong to
    std::uint32_t lost;       // the pair that loses the adjacency, none when untracked (never becomes tracked)
    std::uint32_t gained;     // the pair that gains it, none until first needed (created then)
  };
  neighbour_pairs& neighbour(std::vector<neighbour_pairs>& cache, token_id t, std::uint64_t lost_key) {
    neighbour_pairs& e = cache[static_cast<std::size_t>(t)];
    if (e.stamp != stamp_) e = {stamp_, find_pair(lost_key), none};
    return e;
  }

  void lose(std::uint32_t q, std::int64_t c) {
    if (q == none) return;  // an untracked pair (over the length limit): its count is never read
    pair_state& qs = pairs_[q];
    qs.count -= c;
    // No compaction here: a loss never grows the list, and compacting lists that only shrink costs a tenth of the
    // training time (a scan of scattered nodes). Their stale positions go when the pair is merged (apply), or when
    // it gains again (gain), so the memory stays bounded by the positions ever listed.
    --qs.where.live;
  }

  void gain(std::uint32_t q, std::uint32_t pos, std::uint32_t w, std::int64_t c) {
    pair_state& qs = pairs_[q];
    qs.count += c;
    ++qs.where.live;
    qs.where.push_back(pos);
    if (qs.where.size() > 2 * std::size_t{qs.where.live} + 16) compact(qs);
    // HF adds the word to where_to_update on every +1 change, even if the same step removes the pair again
    if (2 * (pending_.size() + 1) > pending_slots_.size()) grow_pending_slots();
    const std::size_t mask = pending_slots_.size() - 1;
    std::size_t i = pending_slot(q);
    while (pending_slots_[i] != none && pending_[pending_slots_[i]].pair != q) i = (i + 1) & mask;
    if (pending_slots_[i] == none) {
      pending_slots_[i] = static_cast<std::uint32_t>(pending_.size());
      pending_.push_back({q, w, w, none, static_cast<std::uint32_t>(i)});
      return;
    }
    pending_set& ps = pending_[pending_slots_[i]];
    if (ps.last_word == w) return;  // words arrive in ascending order, so a repeat is the last one
    if (ps.buffer == none) {
      if (free_buffers_.empty()) {
        free_buffers_.push_back(static_cast<std::uint32_t>(buffers_.size()));
        buffers_.emplace_back();
      }
      ps.buffer = free_buffers_.back();
      free_buffers_.pop_back();
      bpe_word_sets::append(buffers_[ps.buffer], none, ps.first_word);
    }
    bpe_word_sets::append(buffers_[ps.buffer], ps.last_word, w);
    ps.last_word = w;
  }

  // The pending set of a pair in the current step is found through a small table keyed by pair id (it is cleared
  // every step, which keeps a field per pair — millions of them — out of the pair states).
  [[nodiscard]] std::size_t pending_slot(std::uint32_t q) const noexcept {
    return static_cast<std::size_t>((std::uint64_t{q} * 0x9E3779B97F4A7C15ULL) >> pending_shift_);
  }
  void grow_pending_slots() {
    const std::size_t cap = std::max<std::size_t>(64, 2 * pending_slots_.size());
    pending_slots_.assign(cap, none);
    pending_shift_ = 64;
    for (std::size_t c = cap; c > 1; c >>= 1) --pending_shift_;
    for (std::size_t k = 0; k < pending_.size(); ++k) {
      std::size_t i = pending_slot(pending_[k].pair);
      while (pending_slots_[i] != none) i = (i + 1) & (cap - 1);
      pending_slots_[i] = static_cast<std::uint32_t>(k);
      pending_[k].slot = static_cast<std::uint32_t>(i);
    }
  }

  [[nodiscard]] std::size_t index_slot(std::uint64_t key) const noexcept {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> index_shift_);
  }
  /// The id of the pair with this key, or none.
  [[nodiscard]] std::uint32_t find_pair(std::uint64_t key) const noexcept {
    const std::size_t mask = index_.size() - 1;
    for (std::size_t i = index_slot(key);; i = (i + 1) & mask) {
      const std::uint32_t id = index_[i];
      if (id == none || pairs_[id].key == key) return id;
    }
  }
  /// The id of the pair with this key, creating its state (count 0) when it is new.
  std::uint32_t find_or_add_pair(std::uint64_t key) {
    const std::size_t mask = index_.size() - 1;
    for (std::size_t i = index_slot(key);; i = (i + 1) & mask) {
      const std::uint32_t id = index_[i];
      if (id != none && pairs_[id].key != key) continue;
      if (id != none) return id;
      const auto fresh = static_cast<std::uint32_t>(pairs_.size());
      if (fresh == none) raise<invalid_input>("train_bpe: more than 4294967294 distinct pairs");
      pairs_.emplace_back().key = key;
      if (2 * pairs_.size() > index_.size())
        rebuild_index(pairs_.size());
      else
        index_[i] = fresh;
      return fresh;
    }
  }
  /// Re-creates the index for the pairs [0, pairs_.size()) with room for `n` of them; the old table is freed first,
  /// so growing never holds two tables.
  void rebuild_index(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n + 2) cap *= 2;
    bpe_big_vector<std::uint32_t>().swap(index_);
    index_.assign(cap, none);
    index_shift_ = 64;
    for (std::size_t c = cap; c > 1; c >>= 1) --index_shift_;
    for (std::size_t id = 0; id < pairs_.size(); ++id) {
      std::size_t i = index_slot(pairs_[id].key);
      while (index_[i] != none) i = (i + 1) & (cap - 1);
      index_[i] = static_cast<std::uint32_t>(id);
    }
  }

  void compact(pair_state& qs) {
    const token_id l = left_of(qs.key), r = right_of(qs.key);
    std::uint32_t keep = 0;
    std::uint32_t* list = qs.where.data();
    for (std::uint32_t k = 0, n = qs.where.size(); k < n; ++k) {
      if (k + lookahead < n) prefetch(&nodes_[list[k + lookahead]]);
      if (is_pair_at(list[k], l, r)) list[keep++] = list[k];
    }
    qs.where.truncate(keep);
  }

  std::int32_t alphabet_size_;
  bpe_train_options options_;
  bpe_vocab vocab_;
  std::vector<std::uint32_t> word_begin_;
  std::vector<std::uint64_t> word_count_;
  static constexpr std::uint32_t block = 64;  // positions per entry of block_word_
  bpe_big_vector<node> nodes_;
  std::vector<std::uint32_t> block_word_;  // word holding position b·block (the last word past the end)
  std::vector<std::uint32_t> word_mark_;
  std::uint32_t stamp_ = 0;  // the merge step, for word_mark_ and the neighbour caches
  std::vector<neighbour_pairs> left_pairs_, right_pairs_;  // by neighbour token id
  pair_store pairs_;
  // pair key -> pair id: open addressing over the ids alone (the key is in the pair state), a third of a table
  // that also stores keys; linear probing, power-of-two capacity, load at most 1/2
  bpe_big_vector<std::uint32_t> index_;
  int index_shift_ = 64;
  bpe_word_sets sets_;
  bpe_merge_queue queue_;
  std::vector<pending_set> pending_;
  std::vector<std::uint32_t> pending_slots_;  // pair id -> index into pending_, none when empty
  int pending_shift_ = 64;
  std::vector<std::vector<std::uint8_t>> buffers_;  // byte buffers of pending sets, reused across steps
  std::vector<std::uint32_t> free_buffers_;
  // below this many listed positions a merge's scan stays on one thread (2^14 and 2^12 measured the same: the
  // merge loop, not the scans, is the training time)
  static constexpr std::uint32_t parallel_scan = std::uint32_t{1} << 17;
  unsigned scan_threads_ = 1;
  bpe_big_vector<std::uint32_t> hits_;  // positions of the merges of one step
};

}  // namespace acttok::detail
