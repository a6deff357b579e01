// SPDX-License-Identifier: Apache-2.0
// acttok: byte-pair-encoding engine over integer ids: HF-exact training (fast) and rank-ordered encoding.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <memory>
#include <span>
#include <thread>
#include <utility>
#include <vector>

namespace acttok::detail {

/// One merge rule: the adjacent pair (left, right) becomes `result`. Its rank is its position in the merge list.
struct bpe_merge {
  token_id left;
  token_id right;
  token_id result;
  friend bool operator==(const bpe_merge&, const bpe_merge&) = default;
};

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

/// Key of the ordered pair (left, right): left in the high half, so key order is (left, right) order.
[[nodiscard]] constexpr std::uint64_t bpe_pair_key(token_id left, token_id right) noexcept {
  return (std::uint64_t{static_cast<std::uint32_t>(left)} << 32) | std::uint64_t{static_cast<std::uint32_t>(right)};
}

/// Open-addressing hash map from a 64-bit pair key to a 32-bit value: linear probing, power-of-two capacity,
/// Fibonacci hashing. Pair lookups dominate both training and encoding; std::unordered_map costs a node per entry.
class bpe_pair_table {
 public:
  static constexpr std::uint32_t npos = std::numeric_limits<std::uint32_t>::max();

  [[nodiscard]] std::size_t size() const noexcept { return size_; }

  /// Makes room for `n` entries without rehashing.
  void reserve(std::size_t n) {
    std::size_t cap = 16;
    while (cap < 2 * n) cap *= 2;
    if (cap > keys_.size()) rehash(cap);
  }

  /// The value stored for `key`, or npos.
  [[nodiscard]] std::uint32_t find(std::uint64_t key) const noexcept {
    if (keys_.empty()) return npos;
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == empty_key) return npos;
    }
  }

  /// The value stored for `key`; stores `value` first when the key is absent (`inserted` says which happened).
  std::uint32_t insert(std::uint64_t key, std::uint32_t value, bool& inserted) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.empty() ? 16 : 2 * keys_.size());
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) {
        inserted = false;
        return values_[i];
      }
      if (keys_[i] == empty_key) {
        keys_[i] = key;
        values_[i] = value;
        ++size_;
        inserted = true;
        return value;
      }
    }
  }

  /// Stores `value` for `key`, replacing an existing value (HF's HashMap `collect`: the later entry wins).
  void assign(std::uint64_t key, std::uint32_t value) {
    if (2 * (size_ + 1) > keys_.size()) rehash(keys_.empty() ? 16 : 2 * keys_.size());
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key || keys_[i] == empty_key) {
        if (keys_[i] == empty_key) ++size_;
        keys_[i] = key;
        values_[i] = value;
        return;
      }
    }
  }

 private:
  // The all-ones key is the pair (-1, -1), which never occurs: ids are >= 0.
  static constexpr std::uint64_t empty_key = std::numeric_limits<std::uint64_t>::max();

  [[nodiscard]] std::size_t slot(std::uint64_t key) const noexcept {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift_);
  }

  void rehash(std::size_t cap) {
    std::vector<std::uint64_t> old_keys(cap, empty_key);
    std::vector<std::uint32_t> old_values(cap);
    old_keys.swap(keys_);
    old_values.swap(values_);
    mask_ = cap - 1;
    shift_ = 64;
    for (std::size_t c = cap; c > 1; c >>= 1) --shift_;
    size_ = 0;
    for (std::size_t i = 0; i < old_keys.size(); ++i) {
      if (old_keys[i] == empty_key) continue;
      std::size_t j = slot(old_keys[i]);
      while (keys_[j] != empty_key) j = (j + 1) & mask_;
      keys_[j] = old_keys[i];
      values_[j] = old_values[i];
      ++size_;
    }
  }

  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
  std::size_t mask_ = 0;
  int shift_ = 64;
};

/// The vocabulary as expansions: token t stands for the base-id sequence expansion(t). Base ids [0, alphabet) expand
/// to themselves. Finds the token whose expansion is expansion(l) ++ expansion(r), which is how HF's trainer decides
/// that a merge re-creates an existing token (it looks the concatenated string up in `word_to_id`).
class bpe_vocab {
 public:
  /// Upper bounds that keep a hostile merge list (each merge doubling a token) from exhausting memory.
  static constexpr std::size_t max_token_expansion = std::size_t{1} << 20;
  static constexpr std::size_t max_total_expansion = std::size_t{1} << 28;

  bpe_vocab() = default;
  explicit bpe_vocab(std::int32_t alphabet_size) {
    const auto n = static_cast<std::size_t>(alphabet_size);
    data_.resize(n);
    offsets_.resize(n + 1);
    hashes_.resize(n);
    powers_.assign(n, base_);
    for (std::size_t i = 0; i < n; ++i) {
      data_[i] = static_cast<token_id>(i);
      offsets_[i + 1] = i + 1;
      hashes_[i] = i + 1;  // never 0, so sequences of id 0 hash apart
    }
  }

  [[nodiscard]] std::int64_t size() const noexcept { return static_cast<std::int64_t>(hashes_.size()); }
  [[nodiscard]] std::size_t length(token_id t) const noexcept {
    const auto i = static_cast<std::size_t>(t);
    return offsets_[i + 1] - offsets_[i];
  }
  [[nodiscard]] std::span<const token_id> expansion(token_id t) const noexcept {
    const auto i = static_cast<std::size_t>(t);
    return {data_.data() + offsets_[i], offsets_[i + 1] - offsets_[i]};
  }

  /// The token whose expansion is expansion(l) ++ expansion(r), or -1.
  [[nodiscard]] token_id find_concat(token_id l, token_id r) const noexcept {
    if (table_.empty()) return -1;
    const std::uint64_t h = concat_hash(l, r);
    const std::size_t len = length(l) + length(r);
    for (std::size_t i = slot(h);; i = (i + 1) & (table_.size() - 1)) {
      const token_id t = table_[i];
      if (t < 0) return -1;
      if (hashes_[static_cast<std::size_t>(t)] == h && length(t) == len && equals_concat(t, l, r)) return t;
    }
  }

  /// Appends the token expansion(l) ++ expansion(r) as id size() and returns it. Precondition: find_concat is -1.
  /// @throws format_error  when the expansion would exceed the size limits (only a hostile merge list gets there)
  token_id add_concat(token_id l, token_id r) {
    const std::size_t len = length(l) + length(r);
    if (len > max_token_expansion || data_.size() + len > max_total_expansion)
      raise<format_error>("bpe_model: merge (", l, ", ", r, ") makes a token of ", len,
                          " base symbols; token expansions are limited to ", max_token_expansion,
                          " symbols and ", max_total_expansion, " in total");
    const auto id = static_cast<token_id>(hashes_.size());
    const std::uint64_t h = concat_hash(l, r);
    const std::uint64_t p = powers_[static_cast<std::size_t>(l)] * powers_[static_cast<std::size_t>(r)];
    // copy through indices: `data_` may reallocate while appending
    const std::size_t lb = offsets_[static_cast<std::size_t>(l)], rb = offsets_[static_cast<std::size_t>(r)];
    const std::size_t ll = length(l), rl = length(r);
    data_.reserve(data_.size() + len);
    for (std::size_t i = 0; i < ll; ++i) data_.push_back(data_[lb + i]);
    for (std::size_t i = 0; i < rl; ++i) data_.push_back(data_[rb + i]);
    offsets_.push_back(data_.size());
    hashes_.push_back(h);
    powers_.push_back(p);
    ++merged_;
    if (2 * merged_ > table_.size()) rebuild_table(table_.empty() ? 64 : 2 * table_.size());
    else insert_table(id);
    return id;
  }

 private:
  // Polynomial hash mod 2^64, so the hash of a concatenation is h(l)·B^len(r) + h(r): O(1) per merge. Collisions
  // only cost a comparison; equality is always verified on the expansions.
  static constexpr std::uint64_t base_ = 0x100000001B3ULL;

  [[nodiscard]] std::uint64_t concat_hash(token_id l, token_id r) const noexcept {
    return hashes_[static_cast<std::size_t>(l)] * powers_[static_cast<std::size_t>(r)] +
           hashes_[static_cast<std::size_t>(r)];
  }
  [[nodiscard]] std::size_t slot(std::uint64_t h) const noexcept {
    std::uint64_t x = h ^ (h >> 31);
    x *= 0x9E3779B97F4A7C15ULL;
    return static_cast<std::size_t>(x ^ (x >> 29)) & (table_.size() - 1);
  }
  [[nodiscard]] bool equals_concat(token_id t, token_id l, token_id r) const noexcept {
    const auto et = expansion(t), el = expansion(l), er = expansion(r);
    return std::equal(el.begin(), el.end(), et.begin()) && std::equal(er.begin(), er.end(), et.begin() + static_cast<std::ptrdiff_t>(el.size()));
  }
  void insert_table(token_id t) {
    std::size_t i = slot(hashes_[static_cast<std::size_t>(t)]);
    while (table_[i] >= 0) i = (i + 1) & (table_.size() - 1);
    table_[i] = t;
  }
  void rebuild_table(std::size_t cap) {
    table_.assign(cap, -1);
    // only merged tokens are looked up: a concatenation is never a single base id
    const auto first = static_cast<token_id>(hashes_.size() - merged_);
    for (auto t = first; t < static_cast<token_id>(hashes_.size()); ++t) insert_table(t);
  }

  std::vector<token_id> data_;
  std::vector<std::size_t> offsets_{0};
  std::vector<std::uint64_t> hashes_;
  std::vector<std::uint64_t> powers_;
  std::vector<token_id> table_;
  std::size_t merged_ = 0;
};

/// A trained (or loaded) BPE model over integer ids. The alphabet is the base ids [0, alphabet_size); the ids
/// >= alphabet_size are merge results, dense and in order of first creation (HF's `id_to_word` order).
class bpe_model {
 public:
  bpe_model() = default;

  /// Validates `merges` and builds the lookup tables.
  /// @param alphabet_size  number of base ids, >= 1
  /// @param merges         in rank order; merge i may use only ids that exist before it, and its result must be
  ///                       the existing token with expansion(left) ++ expansion(right) if there is one (HF reuses
  ///                       it), else the next new id
  /// @throws format_error  naming the merge index and the bad id (and the expected range) otherwise
  bpe_model(std::int32_t alphabet_size, std::vector<bpe_merge> merges)
      : alphabet_size_(alphabet_size), merges_(std::move(merges)) {
    if (alphabet_size_ < 1)
      raise<format_error>("bpe_model: alphabet_size is ", alphabet_size_, "; expected at least 1");
    vocab_ = bpe_vocab(alphabet_size_);
    ranks_.reserve(merges_.size());
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      const bpe_merge m = merges_[i];
      const std::int64_t v = vocab_.size();
      if (m.left < 0 || m.left >= v)
        raise<format_error>("bpe_model: merge ", i, " has left id ", m.left, "; expected an id in [0, ", v,
                            ") (the alphabet and earlier merge results)");
      if (m.right < 0 || m.right >= v)
        raise<format_error>("bpe_model: merge ", i, " has right id ", m.right, "; expected an id in [0, ", v,
                            ") (the alphabet and earlier merge results)");
      const token_id existing = vocab_.find_concat(m.left, m.right);
      const token_id expected = existing >= 0 ? existing : static_cast<token_id>(v);
      if (m.result != expected)
        raise<format_error>("bpe_model: merge ", i, " (", m.left, ", ", m.right, ") has result id ", m.result,
                            "; expected ", expected,
                            existing >= 0 ? " (the existing token with that expansion)" : " (the next new id)");
      if (existing < 0) {
        if (v >= std::numeric_limits<token_id>::max())
          raise<format_error>("bpe_model: merge ", i, " would need id ", v, ", beyond the token_id range");
        vocab_.add_concat(m.left, m.right);
      }
      // duplicate pairs: the later entry wins, as HF's HashMap built from the enumerated merge list
      ranks_.assign(bpe_pair_key(m.left, m.right), static_cast<std::uint32_t>(i));
    }
  }

  [[nodiscard]] std::int32_t alphabet_size() const noexcept { return alphabet_size_; }
  /// Alphabet plus distinct merge results; 0 for a default-constructed model.
  [[nodiscard]] std::int64_t vocab_size() const noexcept { return vocab_.size(); }
  [[nodiscard]] const std::vector<bpe_merge>& merges() const noexcept { return merges_; }

  /// Rank of the merge that applies to (left, right) — its last entry in the list — or npos.
  [[nodiscard]] std::uint32_t rank(token_id left, token_id right) const noexcept {
    return ranks_.find(bpe_pair_key(left, right));
  }

  /// Encodes base ids by applying merges in rank order, exactly as HF tokenizers `Word::merge_all`
  /// (models/bpe/word.rs): a min-heap of (rank, position), lowest rank first, leftmost position on ties; an entry
  /// is stale (skipped) when its symbol was absorbed, has no right neighbour, or the pair there no longer maps to
  /// the entry's result. Linked arrays, so O(n log n) for n base ids. Appends the tokens to `out`.
  /// @throws invalid_input  if an id is outside [0, alphabet_size) (callers check first; this stays on anyway)
  void encode(std::span<const token_id> base, std::vector<token_id>& out) const {
    const std::size_t n = base.size();
    for (std::size_t i = 0; i < n; ++i)
      if (base[i] < 0 || base[i] >= alphabet_size_) [[unlikely]]
        raise<invalid_input>("bpe_model::encode: base id ", base[i], " at position ", i,
                             " is outside the alphabet [0, ", alphabet_size_, ")");
    if (n < 2 || merges_.empty()) {
      out.insert(out.end(), base.begin(), base.end());
      return;
    }
    constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    std::vector<token_id> sym(base.begin(), base.end());
    std::vector<std::uint32_t> next(n), prev(n);
    for (std::size_t i = 0; i < n; ++i) {
      next[i] = i + 1 < n ? static_cast<std::uint32_t>(i + 1) : none;
      prev[i] = i > 0 ? static_cast<std::uint32_t>(i - 1) : none;
    }
    // heap key = rank << 32 | position: the smallest key is the lowest rank, then the leftmost position
    std::vector<std::uint64_t> heap;
    heap.reserve(n);
    auto push = [&](std::uint32_t pos) {
      const std::uint32_t r = rank(sym[pos], sym[next[pos]]);
      if (r != bpe_pair_table::npos) {
        heap.push_back((std::uint64_t{r} << 32) | pos);
        std::push_heap(heap.begin(), heap.end(), std::greater<>{});
      }
    };
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::uint32_t r = rank(sym[i], sym[i + 1]);
      if (r != bpe_pair_table::npos) heap.push_back((std::uint64_t{r} << 32) | i);
    }
    std::make_heap(heap.begin(), heap.end(), std::greater<>{});
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<>{});
      const std::uint64_t top = heap.back();
      heap.pop_back();
      const auto pos = static_cast<std::uint32_t>(top & 0xFFFFFFFFU);
      const token_id result = merges_[static_cast<std::size_t>(top >> 32)].result;
      if (sym[pos] < 0 || next[pos] == none) continue;  // absorbed, or the last symbol
      const std::uint32_t right = next[pos];
      // HF checks the result id, not the rank: the entry is live iff the pair here still maps to that result
      const std::uint32_t r = rank(sym[pos], sym[right]);
      if (r == bpe_pair_table::npos || merges_[r].result != result) continue;
      sym[pos] = result;
      sym[right] = -1;
      next[pos] = next[right];
      if (next[pos] != none) prev[next[pos]] = pos;
      if (prev[pos] != none) push(prev[pos]);
      if (next[pos] != none) push(pos);
    }
    for (std::uint32_t i = 0; i != none; i = next[i]) out.push_back(sym[i]);
  }

  /// Base ids of token t (t itself for a base id).
  /// @throws invalid_input  if t is outside [0, vocab_size())
  [[nodiscard]] std::span<const token_id> expansion(token_id t) const {
    if (t < 0 || t >= vocab_.size()) [[unlikely]]
      raise<invalid_input>("bpe_model::expansion: token ", t, " is outside the vocabulary [0, ", vocab_.size(), ")");
    return vocab_.expansion(t);
  }

  friend bool operator==(const bpe_model& a, const bpe_model& b) noexcept {
    return a.alphabet_size_ == b.alphabet_size_ && a.merges_ == b.merges_;
  }

 private:
  std::int32_t alphabet_size_ = 0;
  std::vector<bpe_merge> merges_;
  bpe_vocab vocab_;
  bpe_pair_table ranks_;  // pair -> rank of its last entry
};

/// The trainer behind train_bpe. Reproduces HF `BpeTrainer::do_train` (models/bpe/trainer.rs) and `Word::merge`
/// (word.rs) merge for merge, but with linked arrays and per-pair occurrence lists instead of rescanning and
/// shifting whole words:
/// - words live in one global array of 8-byte nodes: `sym` (id, -1 once absorbed) and `next` (next live position
///   in the word, or none; for an absorbed position that ends a merged span, the span's start — a back link that
///   replaces a `prev` array). A position's word is found through a 1-in-64 block index, not stored per position.
/// - per pair: HF's `pair_counts` value (same arithmetic, same quirks), and a list of positions where the pair was
///   formed, invalidated lazily (checked against the nodes when read, compacted when mostly stale).
/// - the queue holds HF's `Merge` entries: (count, pair, set of words). The word sets are HF's `where_to_update`
///   sets (delta-varint coded: most entries never pop, and their sets are most of the memory); a merge touches
///   only words in the popped entry's set, as HF does.
class bpe_trainer {
 public:
  bpe_trainer(std::span<const bpe_word> words, std::int32_t alphabet_size, const bpe_train_options& options)
      : alphabet_size_(alphabet_size), options_(options), vocab_(alphabet_size) {
    load_words(words);
    count_pairs();
  }

  /// Runs the merge loop and returns the merges in rank order.
  std::vector<bpe_merge> run() {
    std::vector<bpe_merge> merges;
    const std::uint64_t min_frequency = options_.min_frequency;
    while (true) {
      // HF stops as soon as `word_to_id.len() >= vocab_size`, checked before each pop; the alphabet counts
      if (vocab_.size() >= options_.vocab_size) break;
      if (heap_.empty()) break;
      std::pop_heap(heap_.begin(), heap_.end(), lower);
      entry top = heap_.back();
      heap_.pop_back();
      const std::int64_t current = pairs_[top.pair].count;
      if (top.count != current) {
        // Lazy re-push of a stale count (HF: `top.count = pair_counts[&top.pair]; queue.push(top)`), keeping the
        // entry's word set. The count is never negative here: a queued pair's count is >= its true count.
        ACTTOK_ASSERT(current >= 0);
        top.count = current;
        top.seq = seq_++;
        heap_.push_back(top);
        std::push_heap(heap_.begin(), heap_.end(), lower);
        continue;
      }
      // HF: `if top.count < 1 || self.min_frequency > top.count { break; }`
      if (top.count < 1 || min_frequency > static_cast<std::uint64_t>(top.count)) break;
      const pair_state& ps = pairs_[top.pair];
      // A merge whose expansion already exists reuses that token: the merge is recorded, the vocab does not grow
      // (HF looks the concatenated string up in `word_to_id`). This happens when the same pair is merged again
      // from a second queue entry, or when (a, bc) follows (ab, c).
      token_id id = vocab_.find_concat(ps.left, ps.right);
      if (id < 0) id = vocab_.add_concat(ps.left, ps.right);
      merges.push_back({ps.left, ps.right, id});
      apply(top, id);
    }
    return merges;
  }

 private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  struct pair_state {
    token_id left;
    token_id right;
    std::int64_t count = 0;             // HF's pair_counts[pair] (HF keeps it in i32; int64 cannot overflow here)
    std::uint32_t live = 0;             // adjacencies of this pair that exist now (for compaction only)
    std::uint32_t pending = none;       // word set collected in the current step (HF's where_to_update[pair])
    std::uint32_t last_word = none;     // last word appended to `pending` (words arrive in ascending order)
    std::vector<std::uint32_t> where;   // positions where the pair was formed; stale ones dropped lazily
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

  /// HF's `Merge`: ordered by count, then the smaller pair first (`other.pair.cmp(&self.pair)`). Entries equal in
  /// both (the same pair queued twice with the same count) pop in an order that depends on HF's HashMap iteration
  /// and BinaryHeap internals, i.e. is not deterministic there; acttok pops the one pushed first (`seq`).
  struct entry {
    std::int64_t count;
    token_id left;
    token_id right;
    std::uint64_t seq;
    std::uint32_t pair;
    std::uint32_t set;
  };
  /// Heap order: `lower(a, b)` when a pops after b.
  static bool lower(const entry& a, const entry& b) noexcept {
    if (a.count != b.count) return a.count < b.count;
    if (a.left != b.left) return a.left > b.left;
    if (a.right != b.right) return a.right > b.right;
    return a.seq > b.seq;
  }

  void load_words(std::span<const bpe_word> words) {
    std::size_t total = 0;
    for (const auto& w : words) total += w.symbols.size();
    if (words.size() >= none || total >= none)
      raise<invalid_input>("train_bpe: ", words.size(), " words of ", total,
                           " symbols in total; at most 4294967294 of each are supported");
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
        nodes_[g].sym = s[i];
        nodes_[g].next = i + 1 < s.size() ? static_cast<std::uint32_t>(g + 1) : none;
        if (g % block == 0) block_word_[g / block] = static_cast<std::uint32_t>(w);
      }
    }
    word_begin_[words.size()] = static_cast<std::uint32_t>(g);
    // the blocks past the last position point at the last word, so a search range always ends in a valid word
    for (std::size_t b = (total + block - 1) / block; b < block_word_.size(); ++b)
      block_word_[b] = static_cast<std::uint32_t>(words.empty() ? 0 : words.size() - 1);
    word_mark_.assign(words.size(), 0);
  }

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
      std::uint32_t last_word = none;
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
          const std::uint64_t key = bpe_pair_key(nodes_[g].sym, nodes_[g + 1].sym);
          if (!fill) {
            bool inserted = false;
            const std::uint32_t li = ls.index.insert(key, static_cast<std::uint32_t>(ls.pairs.size()), inserted);
            if (inserted) ls.pairs.push_back(local_pair{key});
            local_pair& p = ls.pairs[li];
            p.count += static_cast<std::int64_t>(word_count_[w]);
            ++p.occurrences;
          } else {
            const std::uint32_t li = ls.index.find(key);
            pairs_[ls.global[li]].where[ls.where_at[li]++] = g;
          }
        }
      }
    };
    run_threads(threads, [&](unsigned t) { pass(t, false); });

    // global pair indices in key order, so everything downstream is independent of the thread count
    std::vector<std::uint64_t> keys;
    for (const auto& ls : local)
      for (const auto& p : ls.pairs) keys.push_back(p.key);
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    pairs_.resize(keys.size());
    sets_.resize(keys.size());
    pair_index_.reserve(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      bool inserted = false;
      pair_index_.insert(keys[i], static_cast<std::uint32_t>(i), inserted);
      pairs_[i].left = static_cast<token_id>(keys[i] >> 32);
      pairs_[i].right = static_cast<token_id>(keys[i] & 0xFFFFFFFFU);
    }
    std::vector<std::uint32_t> where_size(keys.size(), 0);
    for (auto& ls : local) {
      ls.global.resize(ls.pairs.size());
      ls.where_at.resize(ls.pairs.size());
      for (std::size_t li = 0; li < ls.pairs.size(); ++li) {
        local_pair& p = ls.pairs[li];
        const std::uint32_t gi = pair_index_.find(p.key);
        ls.global[li] = gi;
        ls.where_at[li] = where_size[gi];
        where_size[gi] += p.occurrences;
        pairs_[gi].count += p.count;
      }
    }
    for (std::size_t i = 0; i < keys.size(); ++i) {
      pairs_[i].where.resize(where_size[i]);
      pairs_[i].live = where_size[i];
    }
    run_threads(threads, [&](unsigned t) { pass(t, true); });
    local.clear();
    // Each pair's word set (HF's initial where_to_update) from its position list, which is in position order, so
    // the words come ascending; pairs are independent, so threads take interleaved pairs.
    run_threads(threads, [&](unsigned t) {
      for (std::size_t i = t; i < keys.size(); i += threads) {
        std::uint32_t last = none;
        for (const std::uint32_t g : pairs_[i].where) {
          const std::uint32_t w = word_of(g);
          if (w != last) set_append(sets_[i], last, w), last = w;
        }
        sets_[i].shrink_to_fit();
      }
    });

    // HF pushes every pair with count > 0 (the order among distinct pairs does not matter: they never tie)
    heap_.reserve(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (pairs_[i].count > 0)
        heap_.push_back({pairs_[i].count, pairs_[i].left, pairs_[i].right, seq_++, static_cast<std::uint32_t>(i),
                         static_cast<std::uint32_t>(i)});
      else
        release_set(static_cast<std::uint32_t>(i));
    }
    std::make_heap(heap_.begin(), heap_.end(), lower);
  }

  template <class F>
  static void run_threads(unsigned threads, F&& f) {
    if (threads <= 1) {
      f(0U);
      return;
    }
    std::vector<std::exception_ptr> errors(threads);
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        try {
          f(t);
        } catch (...) {
          errors[t] = std::current_exception();
        }
      });
    for (auto& th : pool) th.join();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  }

  [[nodiscard]] bool is_pair_at(std::uint32_t g, token_id l, token_id r) const noexcept {
    const node a = nodes_[g];
    return a.sym == l && a.next != none && nodes_[a.next].sym == r;
  }
  /// The live position before g in its word, or none (through the back link stored in an absorbed position).
  [[nodiscard]] std::uint32_t prev_of(std::uint32_t g, std::uint32_t w) const noexcept {
    if (g == word_begin_[w]) return none;
    return nodes_[g - 1].sym >= 0 ? g - 1 : nodes_[g - 1].next;
  }

  std::uint32_t new_set() {
    if (!free_sets_.empty()) {
      const std::uint32_t s = free_sets_.back();
      free_sets_.pop_back();
      return s;
    }
    sets_.emplace_back();
    return static_cast<std::uint32_t>(sets_.size() - 1);
  }
  void release_set(std::uint32_t s) {
    std::vector<std::uint8_t>().swap(sets_[s]);
    free_sets_.push_back(s);
  }

  /// Appends word w (> last, or the first when last is none) to a set: LEB128 varint of the gap.
  static void set_append(std::vector<std::uint8_t>& set, std::uint32_t last, std::uint32_t w) {
    std::uint32_t gap = last == none ? w + 1 : w - last;  // >= 1
    while (gap >= 0x80) {
      set.push_back(static_cast<std::uint8_t>(gap | 0x80));
      gap >>= 7;
    }
    set.push_back(static_cast<std::uint8_t>(gap));
  }
  /// Calls f(w) for every word of a set, ascending.
  template <class F>
  static void set_for_each(const std::vector<std::uint8_t>& set, F&& f) {
    std::uint32_t w = none;  // none + 1 wraps to 0: the first gap is w + 1
    for (std::size_t i = 0; i < set.size();) {
      std::uint32_t gap = 0;
      for (int shift = 0;; shift += 7) {
        const std::uint8_t b = set[i++];
        gap |= std::uint32_t{b & 0x7FU} << shift;
        if ((b & 0x80U) == 0) break;
      }
      w += gap;
      f(w);
    }
  }

  /// Merges the popped entry's pair in the words of its set (HF: `Word::merge` on each word of `top.pos`), then
  /// queues the pairs that gained an occurrence (HF drains `where_to_update` into the queue).
  void apply(const entry& top, token_id id) {
    const std::uint32_t p = top.pair;
    const token_id l = pairs_[p].left, r = pairs_[p].right;
    ++stamp_;
    set_for_each(sets_[top.set], [&](std::uint32_t w) { word_mark_[w] = stamp_; });
    release_set(top.set);
    // Collect the live occurrences in marked words; keep the ones in other words (a later entry for this pair may
    // cover them), drop the stale ones.
    std::vector<std::uint32_t>& where = pairs_[p].where;
    hits_.clear();
    std::size_t keep = 0;
    for (const std::uint32_t g : where) {
      if (!is_pair_at(g, l, r)) continue;
      const std::uint32_t w = word_of(g);
      if (word_mark_[w] == stamp_) hits_.push_back({g, w});
      else where[keep++] = g;
    }
    where.resize(keep);
    // Left to right within each word, as HF's scan; positions never move, so position order is that order.
    if (!std::is_sorted(hits_.begin(), hits_.end())) std::sort(hits_.begin(), hits_.end());
    for (const auto& [g, w] : hits_) {
      // HF's scan resumes after the new symbol, so in "aaa" the (a, a) at 1 is gone once 0 merged: re-check
      if (is_pair_at(g, l, r)) merge_at(g, w, id, p, l, r);
    }
    shrink(pairs_[p]);
    for (const std::uint32_t q : pending_) {
      pair_state& qs = pairs_[q];
      const std::uint32_t s = qs.pending;
      qs.pending = none;
      qs.last_word = none;
      if (qs.count > 0) {
        heap_.push_back({qs.count, qs.left, qs.right, seq_++, q, s});
        std::push_heap(heap_.begin(), heap_.end(), lower);
      } else {
        release_set(s);  // HF: `if count > 0 { queue.push(..) }`; the drained set is dropped either way
      }
    }
    pending_.clear();
  }

  /// One merge of (l, r) at position g, with HF's change list: (prev, l) -1 and (prev, new) +1 before it,
  /// (r, next) -1 and (new, next) +1 after it, each weighted by the word's count. The merged pair's own count is
  /// not decreased (HF quirk: `pair_counts[pair]` keeps its value, and a later entry for the same pair can merge
  /// again). A +1 is made only when the two tokens' lengths sum to less than max_token_length (HF:
  /// `a.len + b.len < max_length`, strictly); such pairs never get a count, so they are not tracked at all.
  void merge_at(std::uint32_t g, std::uint32_t w, token_id id, std::uint32_t p, token_id l, token_id r) {
    const auto c = static_cast<std::int64_t>(word_count_[w]);
    const std::uint32_t h = nodes_[g].next;
    const std::uint32_t before = prev_of(g, w);
    const std::uint32_t after = nodes_[h].next;
    --pairs_[p].live;
    const std::size_t max_len = options_.max_token_length == 0 ? std::numeric_limits<std::size_t>::max()
                                                                 : options_.max_token_length;
    const std::size_t new_len = vocab_.length(id);
    if (before != none) {
      const token_id a = nodes_[before].sym;
      lose(a, l, c);
      if (vocab_.length(a) + new_len < max_len) gain(a, id, before, w, c);
    }
    nodes_[g] = {id, after};
    nodes_[h].sym = -1;
    if (after != none) {
      nodes_[after - 1].next = g;  // back link: the absorbed position ending the new span points at its start
      const token_id b = nodes_[after].sym;
      lose(r, b, c);
      if (new_len + vocab_.length(b) < max_len) gain(id, b, g, w, c);
    }
  }

  void lose(token_id a, token_id b, std::int64_t c) {
    const std::uint32_t q = pair_index_.find(bpe_pair_key(a, b));
    if (q == bpe_pair_table::npos) return;  // an untracked pair (over the length limit): its count is never read
    pair_state& qs = pairs_[q];
    qs.count -= c;
    --qs.live;
    // drop stale positions once they are most of the list, so lists of pairs that stop growing shrink too
    if (qs.where.size() > 2 * std::size_t{qs.live} + 16) compact(qs);
  }

  void gain(token_id a, token_id b, std::uint32_t pos, std::uint32_t w, std::int64_t c) {
    bool inserted = false;
    const std::uint32_t q = pair_index_.insert(bpe_pair_key(a, b), static_cast<std::uint32_t>(pairs_.size()), inserted);
    if (inserted) {
      pair_state& fresh = pairs_.emplace_back();
      fresh.left = a;
      fresh.right = b;
    }
    pair_state& qs = pairs_[q];
    qs.count += c;
    ++qs.live;
    qs.where.push_back(pos);
    if (qs.where.size() > 2 * std::size_t{qs.live} + 16) compact(qs);
    // HF adds the word to where_to_update on every +1 change, even if the same step removes the pair again
    if (qs.pending == none) {
      qs.pending = new_set();
      pending_.push_back(q);
    }
    if (qs.last_word != w) {
      set_append(sets_[qs.pending], qs.last_word, w);
      qs.last_word = w;
    }
  }

  void compact(pair_state& qs) {
    std::size_t keep = 0;
    for (const std::uint32_t g : qs.where)
      if (is_pair_at(g, qs.left, qs.right)) qs.where[keep++] = g;
    qs.where.resize(keep);
    shrink(qs);
  }
  static void shrink(pair_state& qs) {
    if (qs.where.capacity() > 2 * qs.where.size() + 16) qs.where.shrink_to_fit();
  }

  std::int32_t alphabet_size_;
  bpe_train_options options_;
  bpe_vocab vocab_;
  std::vector<std::uint32_t> word_begin_;
  std::vector<std::uint64_t> word_count_;
  struct node {
    token_id sym;
    std::uint32_t next;
  };
  static constexpr std::uint32_t block = 64;  // positions per entry of block_word_
  std::vector<node> nodes_;
  std::vector<std::uint32_t> block_word_;     // word holding position b·block (the last word past the end)
  std::vector<std::uint32_t> word_mark_;
  std::uint32_t stamp_ = 0;
  pair_store pairs_;
  bpe_pair_table pair_index_;
  std::vector<std::vector<std::uint8_t>> sets_;
  std::vector<std::uint32_t> free_sets_;
  std::vector<entry> heap_;
  std::uint64_t seq_ = 0;
  std::vector<std::uint32_t> pending_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> hits_;  // (position, word) of the merges of one step
};

/// Trains BPE on `words` and returns the model. Reproduces the Hugging Face `BpeTrainer` merge sequence exactly
/// (tokenizers/src/models/bpe/trainer.rs, word.rs) when given the same words with the alphabet numbered by code
/// point: pair counts with overlapping windows, the queue ordered by count then the smaller (left, right) pair,
/// lazy re-push of stale counts, merges applied only to the words of the popped entry's set, reuse of an existing
/// token (the merge is recorded, the vocab does not grow), the stop rules (vocab_size reached, queue empty, best
/// count < 1 or < min_frequency) and max_token_length. Where HF's order depends on HashMap iteration (two queue
/// entries for the same pair with the same count), the entry queued first pops first.
/// @param words          base-id words with counts; duplicates behave as one word with the summed count
/// @param alphabet_size  base ids are [0, alphabet_size); all of them are in the vocabulary, used or not
/// @throws invalid_input  if alphabet_size < 1 or a symbol is outside [0, alphabet_size) (naming word and position)
[[nodiscard]] inline bpe_model train_bpe(std::span<const bpe_word> words, std::int32_t alphabet_size,
                                         const bpe_train_options& options) {
  bpe_trainer trainer(words, alphabet_size, options);
  return bpe_model(alphabet_size, trainer.run());
}

}  // namespace acttok::detail
