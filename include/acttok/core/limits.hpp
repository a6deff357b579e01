// SPDX-License-Identifier: Apache-2.0
// acttok: the largest sizes acttok accepts from untrusted input (codes, files, options), in one place.
#pragma once

#include "acttok/core/error.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

namespace acttok {

/// Bounds on what untrusted input may ask acttok to build. Every entry point checks the sizes it is given against
/// these before allocating anything that scales with them, so a hostile code, file or option costs time and memory
/// in proportion to its own size, never to a number written inside it. A violation is a typed error naming the
/// value and the limit. The defaults are far above what real robot data needs; raise a field to go beyond it.
/// docs/bad-input.md lists them with their messages.
struct limits {
  /// Nesting of JSON arrays and objects (tokenizer files, Hugging Face files, codes read as JSON).
  std::size_t json_depth = 256;
  /// Bytes of one JSON file (tokenizer files, Hugging Face files), read whole before parsing.
  std::uint64_t json_bytes = std::uint64_t{64} << 20;  // 64 MiB
  /// Bytes of one dataset file (CSV, .npy, .npz, HDF5).
  std::uint64_t file_bytes = std::uint64_t{1} << 30;  // 1 GiB
  /// Bytes of one text line (a CSV row, a code line on the tool's stdin).
  std::size_t line_bytes = std::size_t{16} << 20;  // 16 MiB
  /// Action dimension D (decode_options::dims, a file's "dims").
  std::int64_t dims = 1024;
  /// Rows of a chunk: an encoded chunk, decode's horizon and the length a code implies; it also bounds a code given
  /// to decode to chunk_length × D values (each token id or real stands for at least one symbol). The tokenizer's
  /// own max_length() is allowed when it is larger.
  std::int64_t chunk_length = 4096;
  /// Rows decode renders (decode_options::render_length).
  std::int64_t render_length = 65536;
  /// Vocabulary ids [0, vocab_size) a file may define; the codecs allocate by the largest id.
  std::int64_t vocab_size = std::int64_t{1} << 20;
};

namespace detail {

/// Throws E when `value` exceeds `limit`: "<where>: <what> is <value>, more than the limit of <limit>
/// (acttok::limits::<field>)".
template <class E, class V, class L>
void check_limit(V value, L limit, std::string_view where, std::string_view what, std::string_view field) {
  if (std::cmp_greater(value, limit))
    raise<E>(where, ": ", what, " is ", value, ", more than the limit of ", limit, " (acttok::limits::", field, ")");
}

}  // namespace detail
}  // namespace acttok
