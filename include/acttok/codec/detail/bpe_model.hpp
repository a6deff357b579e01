// SPDX-License-Identifier: Apache-2.0
// acttok: the BPE encoder: a trained or loaded merge list applied to base-id sequences in rank order.
#pragma once

#include "acttok/codec/detail/bpe_heap.hpp"
#include "acttok/codec/detail/bpe_pair_table.hpp"
#include "acttok/codec/detail/bpe_scan.hpp"
#include "acttok/codec/detail/bpe_vocab.hpp"
#include "acttok/core/detail/compiler.hpp"
#include "acttok/core/error.hpp"
#include "acttok/core/types.hpp"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <utility>
#include <vector>

namespace acttok::detail {

namespace lazy {
/// A trained (or loaded) BPE model over integer ids. The alphabet is the base ids [0, alphabet_size); the ids
/// >= alphabet_size are merge results, dense and in order of first creation (HF's `id_to_word` order).
template <class = void>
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
    vocab_ = detail::bpe_vocab(alphabet_size_);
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

  /// automatic: the fastest exact path; the others force one (tests compare them)
  enum class encode_path { automatic, by_heap, by_level, by_scan };

  /// Encodes base ids by applying merges in rank order, exactly as HF tokenizers `Word::merge_all`
  /// (models/bpe/word.rs): HF pops (rank, position) from a min-heap, lowest rank first, leftmost position on ties,
  /// and skips an entry when its symbol was absorbed, has no right neighbour, or the pair there no longer maps to
  /// the entry's result. Here the heap is indexed by position and holds one key per position, the rank of the pair
  /// that starts there now, updated in place when that pair changes. It pops the same sequence: HF pushes an entry
  /// on every change of a position's pair, and an older entry of that position can never be live again, because
  /// each change lengthens the pair's span and a result id has a single expansion (so a single span length).
  /// Without stale entries a pop is a merge. Linked arrays, O(n log n) for n base ids. When the model is
  /// rank_monotone() (every trained model whose merge results are new tokens), the same pops are made level by
  /// level without a heap (encode_by_level), O(n) plus a bitmap scan. Sequences of at most bpe_scan_max_length ids
  /// (with fewer than 65,535 merges, on x86-64) take a vector scan for the lowest rank instead (bpe_scan_merge): the
  /// same pops, O(n^2 / 8) but without dependent loads. Appends the tokens to `out`.
  /// @param path  automatic: two or three ids directly, else by scan, by level or by heap, the first that applies;
  ///              tests force one (by_level and by_scan fall back to by_heap where they do not apply)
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
    const bool automatic = path == encode_path::automatic;
    if (n <= 3 && automatic) {
      encode_short(base, out);  // most Hugging Face pieces
      return;
    }
#if ACTTOK_SSE2
    if (n <= bpe_scan_max_length && merges_.size() < bpe_scan_none && (automatic || path == encode_path::by_scan)) {
      encode_by_scan(base, out);
      return;
    }
#endif
    if (monotone_ && (automatic || path == encode_path::by_level))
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
    with_rank_of([&](auto rank_of) { encode_by_level(base, out, rank_of); });
  }

#if ACTTOK_SSE2
  // bpe_scan_merge with the model's lookups (requires n <= bpe_scan_max_length and fewer than 65,535 merges).
  void encode_by_scan(std::span<const token_id> base, std::vector<token_id>& out) const {
    with_rank_of([&](auto rank_of) {
      const auto rank16 = [rank_of](token_id l, token_id r) ACTTOK_INLINE_LAMBDA {
        const std::uint32_t k = rank_of(l, r);
        return k < bpe_scan_none ? static_cast<std::uint16_t>(k) : bpe_scan_none;
      };
      const bpe_merge* const merges = merges_.data();
      const auto result = [merges](std::uint32_t k) { return merges[k].result; };
      if (base_ranks_.empty()) {
        bpe_scan_merge(base, out, rank16, rank16, result);
        return;
      }
      // the dense table's none (base_none) is bpe_scan_none already
      const std::uint16_t* const dense = base_ranks_.data();
      const auto row = static_cast<std::size_t>(alphabet_size_);
      const auto dense16 = [dense, row](token_id l, token_id r) {
        return dense[static_cast<std::size_t>(l) * row + static_cast<std::size_t>(r)];
      };
      bpe_scan_merge(base, out, dense16, rank16, result);
    });
  }
#endif

  // Calls f(rank_of) with the model's fastest pair -> rank lookup.
  template <class F>
  void with_rank_of(F&& f) const {
    if (!packed_ranks_.empty()) {
      // the table's fields as locals: the callers' stores (uint32) could alias the members and force reloads
      const std::uint64_t* const table = packed_ranks_.data();
      const int shift = packed_shift_;
      const std::uint32_t seed = packed_seed_;
      f([table, shift, seed](token_id l, token_id r) noexcept { return packed_rank(table, shift, seed, l, r); });
    } else {
      f([this](token_id l, token_id r) noexcept { return rank(l, r); });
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
    const auto insert = [&](std::uint32_t pos, std::uint32_t rank) ACTTOK_INLINE_LAMBDA {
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
    const auto unlink = [&](std::uint32_t pos) ACTTOK_INLINE_LAMBDA {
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
    const auto merge_at = [&](std::uint32_t pos, const bpe_merge& m) ACTTOK_INLINE_LAMBDA {
      const std::uint32_t right = next[pos], after = next[right], before = prev[pos];
      const std::uint32_t rank_after = after != none ? rank_of(m.result, sym[after]) : detail::bpe_pair_table::npos;
      const std::uint32_t rank_before = before != none ? rank_of(sym[before], m.result) : detail::bpe_pair_table::npos;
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
    constexpr std::uint32_t npos = detail::bpe_pair_table::npos;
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
    const bpe_merge* const merges = merges_.data();
    bpe_heap_merge(base, out, [this](token_id l, token_id r) { return rank(l, r); },
                   [merges](std::uint32_t k) { return merges[k].result; });
  }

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
    std::uint32_t out = detail::bpe_pair_table::npos;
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
  static_assert(base_none == bpe_scan_none, "encode_by_scan reads the dense table as its base ranks");
  static constexpr std::size_t max_base_ranks = std::size_t{1} << 17;
  [[nodiscard]] static std::uint32_t widen_base_rank(std::uint16_t r) noexcept {
    return r == base_none ? detail::bpe_pair_table::npos : std::uint32_t{r};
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
  detail::bpe_vocab vocab_;
  detail::bpe_pair_table ranks_;  // pair -> rank of its last entry
  bool monotone_ = true;
  std::vector<std::uint64_t> packed_ranks_;  // empty when some id needs more than 16 bits
  std::vector<std::uint16_t> base_ranks_;    // empty when the alphabet or the merge list is too large
  int packed_shift_ = 32;
  std::uint32_t packed_seed_ = 0;
};
}  // namespace lazy
using bpe_model = lazy::bpe_model<>;

}  // namespace acttok::detail
