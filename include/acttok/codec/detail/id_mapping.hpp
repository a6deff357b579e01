// SPDX-License-Identifier: Apache-2.0
// acttok: how a discrete codec's raw codes 0, 1, … become token ids (shared by the direct and residual-VQ codecs).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"
#include "acttok/core/types.hpp"

#include <cstdint>
#include <string>
#include <string_view>

namespace acttok {

/// Where a codec's ids sit in a model's vocabulary.
/// - `offset`: raw code r has id offset + r.
/// - `from_end`: raw code r has id V − 1 − r for a vocabulary of V ids — OpenVLA's `vocab_size − d` with d from 1,
///   MiniVLA's `V − 1 − code`.
enum class id_mapping { offset, from_end };

namespace detail {

/// An id_mapping with its parameters; the arithmetic is 64-bit so that V − 1 − id cannot overflow for any int32 id.
struct id_map {
  id_mapping map = id_mapping::offset;
  std::int64_t offset = 0;      ///< offset mapping: the id of raw code 0
  std::int64_t vocab_size = 0;  ///< from_end mapping: V

  [[nodiscard]] constexpr std::int64_t id(std::int64_t raw) const noexcept {
    return map == id_mapping::from_end ? vocab_size - 1 - raw : offset + raw;
  }
  [[nodiscard]] constexpr std::int64_t raw(std::int64_t id) const noexcept {
    return map == id_mapping::from_end ? vocab_size - 1 - id : id - offset;
  }
  /// The lowest and highest id of raw codes [0, n).
  [[nodiscard]] constexpr std::int64_t first_id(std::int64_t n) const noexcept {
    return map == id_mapping::from_end ? vocab_size - n : offset;
  }
  [[nodiscard]] constexpr std::int64_t last_id(std::int64_t n) const noexcept {
    return map == id_mapping::from_end ? vocab_size - 1 : offset + n - 1;
  }
};

/// Writes "mapping", "offset" and "vocab_size" into a codec's JSON. (A template whose json depends on Tag: its
/// nlohmann conversions are compiled where it is used, not in every translation unit that includes it.)
template <class Tag = void>
inline void write_id_mapping(lazy_t<Tag, json>& j, id_mapping map, token_id offset, std::int64_t vocab_size) {
  j["mapping"] = map == id_mapping::from_end ? "from_end" : "offset";
  j["offset"] = offset;
  j["vocab_size"] = vocab_size;
}

/// Reads them back. @throws format_error naming `where` and the field
template <class Tag = void>
inline void read_id_mapping(const lazy_t<Tag, json>& j, std::string_view where, id_mapping& map, token_id& offset,
                            std::int64_t& vocab_size) {
  const auto name = get_field<std::string>(j, where, "mapping");
  if (name == "offset") map = id_mapping::offset;
  else if (name == "from_end") map = id_mapping::from_end;
  else raise<format_error>(where, ": field 'mapping' is '", name, "', expected 'offset' or 'from_end'");
  offset = get_field<token_id>(j, where, "offset");
  vocab_size = get_field<std::int64_t>(j, where, "vocab_size");
}

}  // namespace detail
}  // namespace acttok
