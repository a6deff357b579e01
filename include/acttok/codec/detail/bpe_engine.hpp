// SPDX-License-Identifier: Apache-2.0
// acttok: byte-pair-encoding engine over integer ids: HF-exact training (fast) and rank-ordered encoding.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <span>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "acttok/core/error.hpp"
#include "acttok/core/parallel.hpp"
#include "acttok/core/types.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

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

// Forces a lambda inline (GCC and clang; elsewhere a plain lambda): the encoder's helpers are called from several
// places, and out of line their captured state is reloaded from the stack on every call.
#if defined(__GNUC__) || defined(__clang__)
#define ACTTOK_BPE_INLINE_LAMBDA __attribute__((always_inline))
#else
#define ACTTOK_BPE_INLINE_LAMBDA
#endif

/// Hint that `p` is read soon. The trainer's lists visit positions scattered over the word array, and the loads
/// are independent, so fetching a few iterations ahead overlaps the cache misses.
inline void prefetch(const void* p) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

/// Advises the 2 MiB-aligned part of [p, p + bytes) as transparent huge pages (Linux; elsewhere a no-op). The
/// trainer reads its node array and pair tables at random over hundreds of MB: with 4 KiB pages nearly every such
/// read misses the TLB, and faulting the memory in costs one fault per 4 KiB instead of one per 2 MiB.
inline void advise_huge_pages([[maybe_unused]] void* p, [[maybe_unused]] std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t{1} << 21;
  const auto begin = (reinterpret_cast<std::uintptr_t>(p) + huge - 1) & ~(huge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge - 1);
  if (end > begin) (void)::madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#endif
}

/// Allocator of the trainer's large arrays: blocks of 2 MiB or more are 2 MiB aligned and advised as huge pages.
template <class T>
struct bpe_big_allocator {
  using value_type = T;
  static constexpr std::size_t huge = std::size_t{1} << 21;
  bpe_big_allocator() = default;
  template <class U>
  bpe_big_allocator(const bpe_big_allocator<U>&) noexcept {}  // NOLINT: allocators convert implicitly
  [[nodiscard]] T* allocate(std::size_t n) {
    if (n > std::numeric_limits<std::size_t>::max() / sizeof(T) - huge) throw std::bad_array_new_length();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < huge) return std::allocator<T>{}.allocate(n);
    const std::size_t rounded = (bytes + huge - 1) & ~(huge - 1);
    void* p = std::aligned_alloc(huge, rounded);
    if (p == nullptr) throw std::bad_alloc();
    advise_huge_pages(p, rounded);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < huge)
      std::allocator<T>{}.deallocate(p, n);
    else
      std::free(p);
  }
  template <class U>
  friend bool operator==(const bpe_big_allocator&, const bpe_big_allocator<U>&) noexcept {
    return true;
  }
};
template <class T>
using bpe_big_vector = std::vector<T, bpe_big_allocator<T>>;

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
                          " base symbols; token expansions are limited to ", max_token_expansion, " symbols and ",
                          max_total_expansion, " in total");
    const auto id = static_cast<token_id>(hashes_.size());
    const std::uint64_t h = concat_hash(l, r);
    const std::uint64_t p = powers_[static_cast<std::size_t>(l)] * powers_[static_cast<std::size_t>(r)];
    // copy through indices: `data_` may reallocate while appending
    const std::size_t lb = offsets_[static_cast<std::size_t>(l)], rb = offsets_[static_cast<std::size_t>(r)];
    const std::size_t ll = length(l), rl = length(r);
    // geometric growth: an exact reserve would copy every expansion on every merge (quadratic in the vocab)
    if (data_.capacity() < data_.size() + len) data_.reserve(std::max(data_.size() + len, 2 * data_.capacity()));
    for (std::size_t i = 0; i < ll; ++i) data_.push_back(data_[lb + i]);
    for (std::size_t i = 0; i < rl; ++i) data_.push_back(data_[rb + i]);
    offsets_.push_back(data_.size());
    hashes_.push_back(h);
    powers_.push_back(p);
    ++merged_;
    if (2 * merged_ > table_.size())
      rebuild_table(table_.empty() ? 64 : 2 * table_.size());
    else
      insert_table(id);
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
    return std::equal(el.begin(), el.end(), et.begin()) &&
           std::equal(er.begin(), er.end(), et.begin() + static_cast<std::ptrdiff_t>(el.size()));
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
    monotone_ = ranks_are_monotone();
    build_packed_ranks();
    build_base_ranks();
  }

  [[nodiscard]] std::int32_t alphabet_size() const noexcept { return alphabet_size_; }
  /// Alphabet plus distinct merge results; 0 for a default-constructed model.
  [[nodiscard]] std::int64_t vocab_size() const noexcept { return vocab_.size(); }
  [[nodiscard]] const std::vector<bpe_merge>& merges() const noexcept { return merges_; }

  /// Rank of the merge that applies to (left, right) — its last entry in the list — or npos.
  [[nodiscard]] std::uint32_t rank(token_id left, token_id right) const noexcept {
    return ranks_.find(bpe_pair_key(left, right));
  }

  enum class encode_path { automatic, by_heap };

  /// Encodes base ids by applying merges in rank order, exactly as HF tokenizers `Word::merge_all`
  /// (models/bpe/word.rs): HF pops (rank, position) from a min-heap, lowest rank first, leftmost position on ties,
  /// and skips an entry when its symbol was absorbed, has no right neighbour, or the pair there no longer maps to
  /// the entry's result. Here the heap is indexed by position and holds one key per position, the rank of the pair
  /// that starts there now, updated in place when that pair changes. It pops the same sequence: HF pushes an entry
  /// on every change of a position's pair, and an older entry of that position can never be live again, because
  /// each change lengthens the pair's span and a result id has a single expansion (so a single span length).
  /// Without stale entries a pop is a merge. Linked arrays, O(n log n) for n base ids. When the model is
  /// rank_monotone() (every trained model whose merge results are new tokens), the same pops are made level by
  /// level without a heap (encode_by_level), O(n) plus a bitmap scan. Appends the tokens to `out`.
  /// @param path  automatic: by level when rank_monotone(), else by heap; tests force by_heap to compare the two
  /// @throws invalid_input  if an id is outside [0, alphabet_size) (callers check first; this stays on anyway)
  void encode(std::span<const token_id> base, std::vector<token_id>& out,
              encode_path path = encode_path::automatic) const {
    const std::size_t n = base.size();
    for (std::size_t i = 0; i < n; ++i)
      if (base[i] < 0 || base[i] >= alphabet_size_) [[unlikely]]
        raise<invalid_input>("bpe_model::encode: base id ", base[i], " at position ", i,
                             " is outside the alphabet [0, ", alphabet_size_, ")");
    if (n < 2 || merges_.empty()) {
      out.insert(out.end(), base.begin(), base.end());
      return;
    }
    if (n <= 3 && path == encode_path::automatic) {
      encode_short(base, out);  // most Hugging Face pieces
      return;
    }
    if (monotone_ && path == encode_path::automatic)
      encode_by_level(base, out);
    else
      encode_by_heap(base, out);
  }

  /// True when every merge's result only takes part in merges of higher rank (always so for a trained model
  /// whose results are all new tokens). Then the ranks that `encode` applies never decrease, and it merges one
  /// rank level at a time without a heap; otherwise it uses the position-indexed heap.
  [[nodiscard]] bool rank_monotone() const noexcept { return monotone_; }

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
  /// The rank-level algorithm (requires rank_monotone(), validated ids, n >= 2). Pops of HF's heap then come rank
  /// by rank, and within a rank left to right: the pairs a merge of rank r creates contain its result, so their
  /// ranks exceed r, and no pair of rank r appears once level r starts. The occurrences of a level are therefore
  /// known when it starts; for left != right they never touch each other (an occurrence at the right neighbour
  /// would need right == left), so their order does not matter, and for left == right (runs like a a a) they are
  /// merged left to right. Levels are found through a two-level bitmap
  /// over ranks; each level lists its candidate positions (stale ones, whose pair has changed since, are skipped:
  /// a position's pair only grows, so it never becomes the same pair again). O(n) merges plus the bitmap scan.
  void encode_by_level(std::span<const token_id> base, std::vector<token_id>& out) const {
    if (!packed_ranks_.empty()) {
      // the table's fields as locals: the list stores (uint32) could alias the members and force reloads
      const std::uint64_t* const table = packed_ranks_.data();
      const int shift = packed_shift_;
      const std::uint32_t seed = packed_seed_;
      encode_by_level(base, out, [table, shift, seed](token_id l, token_id r) noexcept {
        return packed_rank(table, shift, seed, l, r);
      });
    } else {
      encode_by_level(base, out, [this](token_id l, token_id r) noexcept { return rank(l, r); });
    }
  }

  template <class RankOf>
  void encode_by_level(std::span<const token_id> base, std::vector<token_id>& out, RankOf rank_of) const {
    const std::size_t n = base.size();
    constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    // `sink` marks a position whose pair has no merge (and, plus one, an absorbed position).
    const auto sink = static_cast<std::uint32_t>(merges_.size());
    thread_local level_scratch scratch;
    level_scratch& sc = scratch;
    sc.prepare(merges_.size(), n);
    // Every position with a right neighbour is in exactly one level's list, the one of its current pair: lists are
    // circular and doubly linked through `links`, positions at [0, n) and level r's sentinel at n + r, so moving a
    // position between levels has no branches and a level never holds stale entries. Raw pointers: nothing below
    // reallocates.
    token_id* const sym = sc.sym.data();
    std::uint32_t* const next = sc.next.data();
    std::uint32_t* const prev = sc.prev.data();
    std::uint32_t* const level = sc.level.data();  // the level a position is listed in; sink + 1 once absorbed
    level_link* const links = sc.links.data();
    std::uint64_t* const bits = sc.bits.data();
    const bpe_merge* const merges = merges_.data();
    const auto sentinel = [n](std::uint32_t r) { return static_cast<std::uint32_t>(n) + r; };
    const auto words = static_cast<std::uint32_t>((merges_.size() + 63) / 64);
    const std::uint32_t spare_word = words;  // written by pairs without a merge, never read
    // the bitmap words that can be non-zero: short inputs (a Hugging Face piece of a few bytes) touch one or two of
    // a large model's hundreds
    std::uint32_t low_word = words, high_word = 0;
    std::copy(base.begin(), base.end(), sym);
    sc.dirty = true;  // cleared on the way out; an exception in between leaves bits set for prepare to wipe
    // A pair without a merge (rank npos) makes pos a list of its own: no level, no bit, and no store shared with
    // other such positions (a common sink list would chain every insertion through memory). The helpers are forced
    // inline: out of line (GCC's choice for insert, called three times) the captured counters and pointers live on
    // the stack and every call reloads them (7-14% of encode).
    const auto insert = [&](std::uint32_t pos, std::uint32_t rank) ACTTOK_BPE_INLINE_LAMBDA {
      const bool merges_here = rank < sink;
      const std::uint32_t w = merges_here ? rank >> 6 : spare_word;
      const std::uint64_t bit = merges_here ? std::uint64_t{1} << (rank & 63) : 0;
      const std::uint32_t s = merges_here ? sentinel(rank) : pos;
      const std::uint64_t had = bits[w];
      // loaded whether or not the list is empty (then it is stale and unused), so that GCC selects instead of
      // branching: both conditions are close to random
      const std::uint32_t front = links[s].next;
      const std::uint32_t first = (had & bit) != 0 ? front : s;  // first insertion: empty
      bits[w] = had | bit;
      low_word = std::min(low_word, w);  // the spare word is past every real one: never lowers it
      high_word = std::max(high_word, merges_here ? w : 0U);
      links[pos] = {first, s};
      links[first].prev = pos;
      links[s].next = pos;
      level[pos] = merges_here ? rank : sink;
    };
    const auto unlink = [&](std::uint32_t pos) ACTTOK_BPE_INLINE_LAMBDA {
      const level_link x = links[pos];
      links[x.prev].next = x.next;
      links[x.next].prev = x.prev;
    };
    // The initial ranks first, into `level` (insert overwrites it): independent lookups whose cache misses overlap,
    // where the insertions between them would chain each through the list stores. A dense entry is not widened:
    // base_none is >= sink, which insert takes as "no merge" like npos, and widening compiled to a branch that
    // mispredicted on about every other pair.
    if (!base_ranks_.empty()) {
      const std::uint16_t* const dense = base_ranks_.data();
      const auto row = static_cast<std::size_t>(alphabet_size_);
      for (std::size_t i = 0; i + 1 < n; ++i) {
        const std::size_t cell = static_cast<std::size_t>(sym[i]) * row + static_cast<std::size_t>(sym[i + 1]);
        level[i] = dense[cell];
      }
    } else {
      for (std::size_t i = 0; i + 1 < n; ++i) level[i] = rank_of(sym[i], sym[i + 1]);
    }
    for (std::size_t i = 0; i + 1 < n; ++i) {
      next[i] = static_cast<std::uint32_t>(i + 1);
      prev[i + 1] = static_cast<std::uint32_t>(i);
      insert(static_cast<std::uint32_t>(i), level[i]);
    }
    next[n - 1] = none;
    prev[0] = none;
    links[n - 1] = {static_cast<std::uint32_t>(n - 1), static_cast<std::uint32_t>(n - 1)};  // no pair: unlink is a no-op
    level[n - 1] = sink;
    // All loads and both lookups first: sym (int32) may alias the uint32 arrays, so the compiler cannot move the
    // loads above the list stores by itself, and the lookups are the longest latency here.
    const auto merge_at = [&](std::uint32_t pos, const bpe_merge& m) ACTTOK_BPE_INLINE_LAMBDA {
      const std::uint32_t right = next[pos], after = next[right], before = prev[pos];
      const std::uint32_t rank_after = after != none ? rank_of(m.result, sym[after]) : bpe_pair_table::npos;
      const std::uint32_t rank_before = before != none ? rank_of(sym[before], m.result) : bpe_pair_table::npos;
      unlink(pos);
      unlink(right);
      level[right] = sink + 1;
      sym[pos] = m.result;
      sym[right] = -1;
      next[pos] = after;
      if (after != none) {
        prev[after] = pos;
        insert(pos, rank_after);
      } else {
        links[pos] = {pos, pos};
        level[pos] = sink;
      }
      if (before != none) {
        unlink(before);
        insert(before, rank_before);
      }
    };
    for (std::uint32_t w = low_word; w <= high_word && w < words;) {
      const std::uint64_t word = bits[w];
      if (word == 0) {
        ++w;  // new levels are always above the current one, so the cursor only moves forward
        continue;
      }
      const auto r = static_cast<std::uint32_t>(w * 64 + static_cast<std::uint32_t>(std::countr_zero(word)));
      bits[w] = word & (word - 1);
      const bpe_merge m = merges[r];
      const std::uint32_t s = sentinel(r);
      if (m.left != m.right) {
        // merging one occurrence moves it, its left neighbour and its absorbed right neighbour out of other
        // levels' lists (their pairs differ from (left, right)), so the next entry stays valid
        for (std::uint32_t e = links[s].next; e != s;) {
          const std::uint32_t following = links[e].next;
          merge_at(e, m);
          e = following;
        }
      } else {
        // a run a a a lists overlapping occurrences: left to right, each only if still listed here
        std::vector<std::uint32_t>& order = sc.order;
        order.clear();
        for (std::uint32_t e = links[s].next; e != s; e = links[e].next) order.push_back(e);
        std::sort(order.begin(), order.end());
        for (const std::uint32_t pos : order)
          if (level[pos] == r) merge_at(pos, m);
      }
    }
    bits[spare_word] = 0;
    sc.dirty = false;
    // The survivors in position order: a linear pass without branches (absorbed positions hold -1), instead of
    // following `next` one dependent load at a time.
    const std::size_t at = out.size();
    out.resize(at + n);
    token_id* const o = out.data() + at;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      o[kept] = sym[i];
      kept += sym[i] >= 0 ? 1 : 0;
    }
    out.resize(at + kept);
  }

  /// Two or three base ids (any merge list): the lowest-ranked pair first (the left one on a tie: both are then
  /// the same pair), then the pair it leaves, as the heap would pop them.
  void encode_short(std::span<const token_id> base, std::vector<token_id>& out) const {
    constexpr std::uint32_t npos = bpe_pair_table::npos;
    const auto result = [&](std::uint32_t r) { return merges_[r].result; };
    if (base.size() == 2) {
      const std::uint32_t r = base_rank(base[0], base[1]);
      if (r == npos) {
        out.insert(out.end(), base.begin(), base.end());
      } else {
        out.push_back(result(r));
      }
      return;
    }
    const std::uint32_t r0 = base_rank(base[0], base[1]), r1 = base_rank(base[1], base[2]);
    if (r0 == npos && r1 == npos) {
      out.insert(out.end(), base.begin(), base.end());
    } else if (r0 <= r1) {
      const token_id t = result(r0);
      const std::uint32_t r = rank(t, base[2]);
      if (r == npos) {
        out.push_back(t);
        out.push_back(base[2]);
      } else {
        out.push_back(result(r));
      }
    } else {
      const token_id t = result(r1);
      const std::uint32_t r = rank(base[0], t);
      if (r == npos) {
        out.push_back(base[0]);
        out.push_back(t);
      } else {
        out.push_back(result(r));
      }
    }
  }

  /// The position-indexed heap (any merge list; validated ids, n >= 2).
  void encode_by_heap(std::span<const token_id> base, std::vector<token_id>& out) const {
    const std::size_t n = base.size();
    constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
    // Per-thread scratch: encode runs once per chunk, and allocating the arrays each time costs more than the
    // merging itself on chunks of a few dozen symbols.
    thread_local encode_scratch scratch;
    std::vector<token_id>& sym = scratch.sym;
    std::vector<std::uint32_t>& next = scratch.next;
    std::vector<std::uint32_t>& prev = scratch.prev;
    std::vector<std::uint64_t>& heap = scratch.heap;  // keys rank << 32 | position: lowest rank, then leftmost
    std::vector<std::uint32_t>& slot = scratch.slot;  // position -> its index in heap, or none
    sym.assign(base.begin(), base.end());
    next.resize(n);
    prev.resize(n);
    slot.assign(n, none);
    heap.clear();
    for (std::size_t i = 0; i < n; ++i) {
      next[i] = i + 1 < n ? static_cast<std::uint32_t>(i + 1) : none;
      prev[i] = i > 0 ? static_cast<std::uint32_t>(i - 1) : none;
    }
    const auto place = [&](std::size_t i, std::uint64_t key) {
      heap[i] = key;
      slot[static_cast<std::size_t>(key & 0xFFFFFFFFU)] = static_cast<std::uint32_t>(i);
    };
    const auto sift_up = [&](std::size_t i) {
      const std::uint64_t key = heap[i];
      while (i > 0 && key < heap[(i - 1) / 2]) {
        place(i, heap[(i - 1) / 2]);
        i = (i - 1) / 2;
      }
      place(i, key);
    };
    const auto sift_down = [&](std::size_t i) {
      const std::uint64_t key = heap[i];
      const std::size_t size = heap.size();
      while (true) {
        std::size_t c = 2 * i + 1;
        if (c >= size) break;
        if (c + 1 < size && heap[c + 1] < heap[c]) ++c;
        if (heap[c] >= key) break;
        place(i, heap[c]);
        i = c;
      }
      place(i, key);
    };
    const auto erase = [&](std::uint32_t pos) {
      const std::uint32_t i = slot[pos];
      if (i == none) return;
      slot[pos] = none;
      const std::uint64_t last = heap.back();
      heap.pop_back();
      if (i == heap.size()) return;
      heap[i] = last;
      sift_up(i);
      sift_down(slot[static_cast<std::size_t>(last & 0xFFFFFFFFU)]);
    };
    // The pair starting at pos changed: give pos its new key, or drop it when no merge applies.
    const auto update = [&](std::uint32_t pos) {
      const std::uint32_t r = next[pos] == none ? bpe_pair_table::npos : rank(sym[pos], sym[next[pos]]);
      if (r == bpe_pair_table::npos) {
        erase(pos);
        return;
      }
      const std::uint64_t key = (std::uint64_t{r} << 32) | pos;
      std::uint32_t i = slot[pos];
      if (i == none) {
        i = static_cast<std::uint32_t>(heap.size());
        heap.push_back(key);
      }
      heap[i] = key;
      sift_up(i);
      sift_down(slot[pos]);
    };
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::uint32_t r = rank(sym[i], sym[i + 1]);
      if (r != bpe_pair_table::npos) heap.push_back((std::uint64_t{r} << 32) | i);
    }
    // bottom-up heap construction, O(n)
    for (std::size_t i = 0; i < heap.size(); ++i)
      slot[static_cast<std::size_t>(heap[i] & 0xFFFFFFFFU)] = static_cast<std::uint32_t>(i);
    for (std::size_t i = heap.size() / 2; i-- > 0;) sift_down(i);
    while (!heap.empty()) {
      const std::uint64_t top = heap[0];
      const auto pos = static_cast<std::uint32_t>(top & 0xFFFFFFFFU);
      const std::uint32_t right = next[pos];
      sym[pos] = merges_[static_cast<std::size_t>(top >> 32)].result;
      sym[right] = -1;
      erase(right);
      next[pos] = next[right];
      if (next[pos] != none) prev[next[pos]] = pos;
      update(pos);
      if (prev[pos] != none) update(prev[pos]);
    }
    for (std::uint32_t i = 0; i != none; i = next[i]) out.push_back(sym[i]);
  }

  struct encode_scratch {
    std::vector<token_id> sym;
    std::vector<std::uint32_t> next, prev, slot;
    std::vector<std::uint64_t> heap;
  };

  struct level_link {
    std::uint32_t next, prev;
  };
  // Per-thread state of encode_by_level, shared by every model a thread encodes with: the bitmaps are all zero
  // between calls (every level found is cleared), and a level's sentinel is only read while its bit is set.
  struct level_scratch {
    std::vector<token_id> sym;
    std::vector<std::uint32_t> next, prev, level, order;
    std::vector<level_link> links;
    std::vector<std::uint64_t> bits;  // bit r: level r has been listed; one spare word past the last rank's
    bool dirty = false;
    void prepare(std::size_t levels, std::size_t n) {
      if (dirty) {
        std::fill(bits.begin(), bits.end(), 0);
        dirty = false;
      }
      const std::size_t words = (levels + 63) / 64 + 1;
      if (bits.size() < words) bits.resize(words, 0);
      if (sym.size() < n) {
        sym.resize(n);
        next.resize(n);
        prev.resize(n);
        level.resize(n);
      }
      if (links.size() < n + levels) links.resize(n + levels);
    }
  };

  // Pair -> rank for encode when every id fits in 16 bits: key (left << 16 | right) and rank in one 8-byte slot of
  // a cuckoo table, at most a quarter full. A key sits in one of its two slots, so a lookup is two loads and two
  // selects without a branch: most lookups are misses, and hit or miss is close to random.
  static constexpr std::uint32_t packed_empty = std::numeric_limits<std::uint32_t>::max();
  [[nodiscard]] static std::uint32_t packed_slot(std::uint32_t key, int which, int shift,
                                                 std::uint32_t seed) noexcept {
    const std::uint32_t h = key * (which == 0 ? 0x9E3779B1U : 0x85EBCA77U) + (which == 0 ? 0U : seed);
    return (h ^ (h >> 15)) >> shift;
  }
  [[nodiscard]] std::uint32_t packed_slot(std::uint32_t key, int which) const noexcept {
    return packed_slot(key, which, packed_shift_, packed_seed_);
  }
  [[nodiscard]] static std::uint32_t packed_rank(const std::uint64_t* table, int shift, std::uint32_t seed, token_id l,
                                                 token_id r) noexcept {
    const std::uint32_t key = (static_cast<std::uint32_t>(l) << 16) | static_cast<std::uint32_t>(r);
    const std::uint64_t a = table[packed_slot(key, 0, shift, seed)], b = table[packed_slot(key, 1, shift, seed)];
    std::uint32_t out = bpe_pair_table::npos;
    out = static_cast<std::uint32_t>(a >> 32) == key ? static_cast<std::uint32_t>(a) : out;
    out = static_cast<std::uint32_t>(b >> 32) == key ? static_cast<std::uint32_t>(b) : out;
    return out;
  }
  void build_packed_ranks() {
    packed_ranks_.clear();
    if (vocab_.size() >= 0xFFFF || merges_.empty()) return;  // ids up to 65534, so no key equals packed_empty
    std::size_t cap = 16;
    while (cap < 2 * merges_.size()) cap *= 2;
    for (packed_seed_ = 0;; ++packed_seed_) {  // a failed insertion (a cycle) retries with another second hash
      if (packed_seed_ == 8) {
        cap *= 2;
        packed_seed_ = 0;
      }
      if (try_build_packed(cap)) return;
    }
  }
  bool try_build_packed(std::size_t cap) {
    constexpr std::uint64_t empty = ~std::uint64_t{0};
    packed_ranks_.assign(cap, empty);
    packed_shift_ = 32 - std::countr_zero(cap);
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      const bpe_merge m = merges_[i];
      const std::uint32_t rank_i = rank(m.left, m.right);
      if (rank_i != i) continue;  // a duplicate pair: its last entry is inserted
      std::uint64_t item =
          (std::uint64_t{(static_cast<std::uint32_t>(m.left) << 16) | static_cast<std::uint32_t>(m.right)} << 32) |
          rank_i;
      std::uint32_t slot = packed_slot(static_cast<std::uint32_t>(item >> 32), 0);
      for (int kick = 0;; ++kick) {
        if (kick == 256) return false;
        std::swap(item, packed_ranks_[slot]);
        if (item == empty) break;
        const auto key = static_cast<std::uint32_t>(item >> 32);  // evicted: move it to its other slot
        const std::uint32_t s0 = packed_slot(key, 0);
        slot = slot == s0 ? packed_slot(key, 1) : s0;
      }
    }
    return true;
  }

  // Pair -> rank of two base ids, dense (row = left), for the first lookups of encode: every pair of the input is
  // one, and a single load of a small table beats hashing. Only for small alphabets and merge lists (the table
  // stays within 256 KiB at 16 bits a rank; base_none is npos).
  static constexpr std::uint16_t base_none = std::numeric_limits<std::uint16_t>::max();
  static constexpr std::size_t max_base_ranks = std::size_t{1} << 17;
  [[nodiscard]] static std::uint32_t widen_base_rank(std::uint16_t r) noexcept {
    return r == base_none ? bpe_pair_table::npos : std::uint32_t{r};
  }
  [[nodiscard]] std::uint32_t base_rank(token_id l, token_id r) const noexcept {
    if (base_ranks_.empty()) return rank(l, r);
    return widen_base_rank(base_ranks_[static_cast<std::size_t>(l) * static_cast<std::size_t>(alphabet_size_) +
                                      static_cast<std::size_t>(r)]);
  }
  void build_base_ranks() {
    base_ranks_.clear();
    const auto a = static_cast<std::size_t>(alphabet_size_);
    if (a * a > max_base_ranks || merges_.size() >= base_none) return;
    base_ranks_.assign(a * a, base_none);
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      const bpe_merge m = merges_[i];
      if (m.left < alphabet_size_ && m.right < alphabet_size_)  // a duplicate pair: the later entry wins
        base_ranks_[static_cast<std::size_t>(m.left) * a + static_cast<std::size_t>(m.right)] =
            static_cast<std::uint16_t>(i);
    }
  }

  // Effective merges only (a pair's last entry): merge i is monotone when its result's first use as the left or
  // right of an effective merge comes after i. A result re-created by a later merge can break it.
  [[nodiscard]] bool ranks_are_monotone() const {
    constexpr std::uint32_t unused = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> first_use(static_cast<std::size_t>(vocab_.size()), unused);
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      const bpe_merge m = merges_[i];
      if (rank(m.left, m.right) != i) continue;
      for (const token_id t : {m.left, m.right}) {
        std::uint32_t& f = first_use[static_cast<std::size_t>(t)];
        f = std::min(f, static_cast<std::uint32_t>(i));
      }
    }
    for (std::size_t i = 0; i < merges_.size(); ++i) {
      const bpe_merge m = merges_[i];
      if (rank(m.left, m.right) == i && first_use[static_cast<std::size_t>(m.result)] <= i) return false;
    }
    return true;
  }

  std::int32_t alphabet_size_ = 0;
  std::vector<bpe_merge> merges_;
  bpe_vocab vocab_;
  bpe_pair_table ranks_;  // pair -> rank of its last entry
  bool monotone_ = true;
  std::vector<std::uint64_t> packed_ranks_;  // empty when some id needs more than 16 bits
  std::vector<std::uint16_t> base_ranks_;    // empty when the alphabet or the merge list is too large
  int packed_shift_ = 32;
  std::uint32_t packed_seed_ = 0;
};

/// Node layouts of the trainer's word array. All words live in one global array of nodes; a node holds its symbol
/// (or "absorbed") and a link: for a live node the next live position of its word (or none at the word's end); for
/// an absorbed node that ends a merged span, the span's first position (a back link that replaces a prev array).
/// Wide nodes (8 bytes) take any id and word length.
struct bpe_wide_nodes {
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  struct node {
    token_id sym;        // -1 once absorbed
    std::uint32_t link;  // absolute position
  };
  [[nodiscard]] static token_id sym(node n) noexcept { return n.sym; }
  [[nodiscard]] static std::uint32_t next(node n, std::uint32_t) noexcept { return n.link; }
  [[nodiscard]] static std::uint32_t back(node n, std::uint32_t) noexcept { return n.link; }
  [[nodiscard]] static node live(token_id s, std::uint32_t, std::uint32_t next) noexcept { return {s, next}; }
  static void absorb(node& n) noexcept { n.sym = -1; }
  static void set_back(node& n, std::uint32_t, std::uint32_t start) noexcept { n.link = start; }
};

/// Narrow nodes (4 bytes, half the memory of the largest structure): ids below 65535 and words of at most 65536
/// symbols, since links are distances within a word (0 = none; a live node's successor is never itself).
struct bpe_narrow_nodes {
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint16_t dead = 0xFFFF;
  static constexpr std::int64_t max_ids = 0xFFFF;        // ids [0, 65535)
  static constexpr std::size_t max_word_length = 65536;  // distances up to 65535
  struct node {
    std::uint16_t sym;
    std::uint16_t link;
  };
  [[nodiscard]] static token_id sym(node n) noexcept { return n.sym == dead ? -1 : static_cast<token_id>(n.sym); }
  [[nodiscard]] static std::uint32_t next(node n, std::uint32_t g) noexcept { return n.link == 0 ? none : g + n.link; }
  [[nodiscard]] static std::uint32_t back(node n, std::uint32_t g) noexcept { return g - n.link; }
  [[nodiscard]] static node live(token_id s, std::uint32_t g, std::uint32_t next) noexcept {
    return {static_cast<std::uint16_t>(s), static_cast<std::uint16_t>(next == none ? 0 : next - g)};
  }
  static void absorb(node& n) noexcept { n.sym = dead; }
  static void set_back(node& n, std::uint32_t at, std::uint32_t start) noexcept {
    n.link = static_cast<std::uint16_t>(at - start);
  }
};

/// Positions where a pair was formed. Up to two inline (most of the millions of pairs a long run creates occur
/// once or twice, and a heap block each would cost more than the pair); longer lists in a malloc'd block whose
/// first element is its capacity. Invariant: the list is inline exactly when size() <= 2.
class bpe_pos_list {
 public:
  /// Free for the owner (the trainer keeps the pair's live adjacency count here: it fills what would be padding).
  std::uint32_t live = 0;

  bpe_pos_list() noexcept : inline_{0, 0} {}
  bpe_pos_list(const bpe_pos_list&) = delete;
  bpe_pos_list& operator=(const bpe_pos_list&) = delete;
  ~bpe_pos_list() {
    if (on_heap()) std::free(heap_);
  }

  [[nodiscard]] std::uint32_t size() const noexcept { return size_; }
  [[nodiscard]] std::uint32_t* data() noexcept { return on_heap() ? heap_ + 1 : inline_; }
  [[nodiscard]] const std::uint32_t* data() const noexcept { return on_heap() ? heap_ + 1 : inline_; }
  [[nodiscard]] std::span<const std::uint32_t> view() const noexcept { return {data(), size_}; }

  void push_back(std::uint32_t g) {
    if (size_ < inline_cap) {
      inline_[size_++] = g;
      return;
    }
    if (size_ == inline_cap) {
      std::uint32_t* block = allocate(nullptr, 4);
      block[1] = inline_[0];
      block[2] = inline_[1];
      heap_ = block;
    } else if (size_ == heap_[0]) {
      heap_ = allocate(heap_, heap_[0] + heap_[0] / 2);
    }
    heap_[1 + size_++] = g;
  }
  /// Sets the size to n (n <= size()), then releases spare capacity when it is most of the block.
  void truncate(std::uint32_t n) {
    if (on_heap() && n <= inline_cap) {
      std::uint32_t* block = heap_;
      for (std::uint32_t i = 0; i < n; ++i) inline_[i] = block[1 + i];
      std::free(block);
    } else if (on_heap() && heap_[0] > 2 * n + 16) {
      heap_ = allocate(heap_, n);
    }
    size_ = n;
  }
  /// Sizes an empty list to n positions; the caller writes them through data().
  void assign_size(std::uint32_t n) {
    if (n > inline_cap) heap_ = allocate(nullptr, n);
    size_ = n;
  }

 private:
  static constexpr std::uint32_t inline_cap = 2;

  [[nodiscard]] bool on_heap() const noexcept { return size_ > inline_cap; }
  static std::uint32_t* allocate(std::uint32_t* old, std::uint32_t cap) {
    const std::uint32_t old_cap = old != nullptr ? old[0] : 0;
    void* fresh = std::realloc(old, (std::size_t{cap} + 1) * sizeof(std::uint32_t));
    if (fresh == nullptr) {
      if (old != nullptr && cap < old_cap) return old;  // a failed shrink keeps the old block
      throw std::bad_alloc();
    }
    auto* block = static_cast<std::uint32_t*>(fresh);
    block[0] = cap;
    // the lists of frequent pairs hold millions of positions (malloc maps such blocks on their own)
    if (cap >= (std::uint32_t{1} << 20) && old_cap < cap) advise_huge_pages(block, (std::size_t{cap} + 1) * 4);
    return block;
  }

  std::uint32_t size_ = 0;
  union {
    std::uint32_t inline_[inline_cap];
    std::uint32_t* heap_;
  };
};

/// The word sets of queue entries (HF `Merge::pos`): ascending word ids as LEB128 gaps, all in one arena, compacted
/// when released sets are most of it. A set of one word (the usual case) is its handle alone, `single | w`, and
/// takes no storage.
class bpe_word_sets {
 public:
  static constexpr std::uint32_t single = 0x80000000U;
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();

  /// Appends word w (> last, or the first when last is none) to a set under construction.
  static void append(std::vector<std::uint8_t>& bytes, std::uint32_t last, std::uint32_t w) {
    std::uint32_t gap = last == none ? w + 1 : w - last;  // >= 1
    while (gap >= 0x80) {
      bytes.push_back(static_cast<std::uint8_t>(gap | 0x80));
      gap >>= 7;
    }
    bytes.push_back(static_cast<std::uint8_t>(gap));
  }

  /// Stores a set of at least two words built with append; returns its handle.
  std::uint32_t add(const std::vector<std::uint8_t>& bytes) {
    std::uint32_t id;
    if (!free_.empty()) {
      id = free_.back();
      free_.pop_back();
    } else {
      if (offset_.size() >= single) throw std::length_error("bpe_word_sets: more than 2^31 word sets");
      id = static_cast<std::uint32_t>(offset_.size());
      offset_.push_back(0);
      length_.push_back(0);
    }
    offset_[id] = arena_.size();
    length_[id] = static_cast<std::uint32_t>(bytes.size());
    arena_.insert(arena_.end(), bytes.begin(), bytes.end());
    live_bytes_ += bytes.size();
    return id;
  }

  void release(std::uint32_t h) {
    if ((h & single) != 0) return;
    live_bytes_ -= length_[h];
    length_[h] = 0;
    free_.push_back(h);
    if (arena_.size() > 2 * live_bytes_ + (std::size_t{1} << 20)) compact();
  }

  /// Calls f(w) for every word of the set, ascending.
  template <class F>
  void for_each(std::uint32_t h, F&& f) const {
    if ((h & single) != 0) {
      f(h & ~single);
      return;
    }
    const std::uint8_t* p = arena_.data() + offset_[h];
    const std::uint8_t* end = p + length_[h];
    std::uint32_t w = none;  // none + 1 wraps to 0: the first gap is w + 1
    while (p != end) {
      std::uint32_t gap = 0;
      for (int shift = 0;; shift += 7) {
        const std::uint8_t b = *p++;
        gap |= std::uint32_t{b & 0x7FU} << shift;
        if ((b & 0x80U) == 0) break;
      }
      w += gap;
      f(w);
    }
  }

 private:
  void compact() {
    std::vector<std::uint8_t> fresh;
    fresh.reserve(live_bytes_);
    for (std::size_t id = 0; id < offset_.size(); ++id) {
      if (length_[id] == 0) continue;
      const auto from = arena_.begin() + static_cast<std::ptrdiff_t>(offset_[id]);
      offset_[id] = fresh.size();
      fresh.insert(fresh.end(), from, from + length_[id]);
    }
    arena_.swap(fresh);
  }

  std::vector<std::uint8_t> arena_;
  std::vector<std::uint64_t> offset_;
  std::vector<std::uint32_t> length_;  // 0 for a released id (a stored set has at least two words, two bytes)
  std::vector<std::uint32_t> free_;
  std::size_t live_bytes_ = 0;
};

/// The trainer's priority queue of HF `Merge` entries: a binary max-heap in fixed chunks (it grows to millions of
/// entries, most never popped; chunks never move, so growing costs no copy and no transient doubling).
class bpe_merge_queue {
 public:
  struct entry {
    std::int64_t count;  // the count when queued (stale once the pair's count changes)
    std::uint64_t key;   // bpe_pair_key(left, right)
    std::uint32_t seq;   // push order, for entries equal in count and pair
    std::uint32_t set;   // bpe_word_sets handle
  };

  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }

  /// Queues an entry (its seq is assigned here).
  void push(std::int64_t count, std::uint64_t key, std::uint32_t set) {
    if (seq_ == std::numeric_limits<std::uint32_t>::max()) renumber();
    if (size_ == chunks_.size() * chunk) chunks_.push_back(std::make_unique<entry[]>(chunk));
    std::size_t i = size_++;
    const entry e{count, key, seq_++, set};
    // sift up
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (!before(e, at(parent))) break;
      at(i) = at(parent);
      i = parent;
    }
    at(i) = e;
  }

  /// Removes and returns the entry that pops first.
  entry pop() noexcept {
    const entry top = at(0);
    const entry last = at(--size_);
    std::size_t i = 0;
    // sift the last entry down from the root
    while (true) {
      std::size_t c = 2 * i + 1;
      if (c >= size_) break;
      if (c + 1 < size_ && before(at(c + 1), at(c))) ++c;
      if (!before(at(c), last)) break;
      at(i) = at(c);
      i = c;
    }
    if (size_ > 0) at(i) = last;
    if (size_ + 2 * chunk <= chunks_.size() * chunk) chunks_.pop_back();  // keep one spare chunk
    return top;
  }

 private:
  static constexpr std::size_t chunk = std::size_t{1} << 15;

  /// HF's `Merge` order: higher count first, then the smaller pair (`other.pair.cmp(&self.pair)`); entries equal in
  /// both (the same pair queued twice with the same count) pop in an order that depends on HF's HashMap iteration
  /// and BinaryHeap internals, i.e. is not deterministic there; acttok pops the one pushed first.
  [[nodiscard]] static bool before(const entry& a, const entry& b) noexcept {
    if (a.count != b.count) return a.count > b.count;
    if (a.key != b.key) return a.key < b.key;
    return a.seq < b.seq;
  }
  entry& at(std::size_t i) noexcept { return chunks_[i / chunk][i % chunk]; }

  /// Reassigns seq 0..n-1 in push order when the counter runs out; relative order, hence heap order, is kept.
  void renumber() {
    std::vector<std::pair<std::uint32_t, std::size_t>> order(size_);
    for (std::size_t i = 0; i < size_; ++i) order[i] = {at(i).seq, i};
    std::sort(order.begin(), order.end());
    for (std::size_t r = 0; r < size_; ++r) at(order[r].second).seq = static_cast<std::uint32_t>(r);
    seq_ = static_cast<std::uint32_t>(size_);
  }

  std::vector<std::unique_ptr<entry[]>> chunks_;
  std::size_t size_ = 0;
  std::uint32_t seq_ = 0;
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

/// Picks the node layout (narrow when every id and word length fits) and runs the trainer.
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
[[nodiscard]] inline bpe_model train_bpe(std::span<const bpe_word> words, std::int32_t alphabet_size,
                                         const bpe_train_options& options) {
  return train_bpe_impl(words, nullptr, alphabet_size, options);
}

/// As above, taking the words over: each word's symbols are freed as soon as they are copied into the trainer, so
/// the input and the trainer's copy are not both held at the peak. `words` keeps the counts, with empty symbols.
[[nodiscard]] inline bpe_model train_bpe(std::vector<bpe_word>&& words, std::int32_t alphabet_size,
                                         const bpe_train_options& options) {
  return train_bpe_impl(words, &words, alphabet_size, options);
}

}  // namespace acttok::detail

#undef ACTTOK_BPE_INLINE_LAMBDA
