// SPDX-License-Identifier: Apache-2.0
// acttok: the Serializable requirement every policy meets, and checked field access for loading files.
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/file.hpp"
#include "acttok/core/limits.hpp"

#include <nlohmann/json.hpp>

#include <concepts>
#include <cstdint>
#include <filesystem>
#include <algorithm>
#include <limits>
#include <new>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace acttok {

using json = nlohmann::json;

/// A policy that saves its fitted state. `kind` names it in saved files so a file of another paradigm is refused.
template <class P>
concept Serializable = requires(const P p, const json& j) {
  { P::kind } -> std::convertible_to<std::string_view>;  // e.g. "dct2": identifies the policy in a file
  { p.to_json() } -> std::same_as<json>;                 // fitted state, self-describing
  { P::from_json(j) } -> std::same_as<P>;                // inverse of to_json; throws format_error
};

namespace detail {

/// Reads `object[field]` as T. Missing fields and wrong types are format_errors naming `where.field`. An integer
/// field must hold a JSON integer in T's range: nlohmann would truncate 2.5 to 2 and convert 1e300 with undefined
/// behaviour.
template <class T>
[[nodiscard]] T get_field(const json& object, std::string_view where, std::string_view field) {
  if (!object.is_object()) raise<format_error>(where, ": expected a JSON object, found ", object.type_name());
  const auto it = object.find(field);
  if (it == object.end()) raise<format_error>(where, ": field '", field, "' is missing");
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (it->is_number()) {
      const bool in_range = it->is_number_unsigned()  ? std::in_range<T>(it->template get<std::uint64_t>())
                            : it->is_number_integer() ? std::in_range<T>(it->template get<std::int64_t>())
                                                      : false;
      if (!in_range)
        raise<format_error>(where, ": field '", field, "' is ", it->dump(), ", expected an integer in [",
                            +std::numeric_limits<T>::min(), ", ", +std::numeric_limits<T>::max(), "]");
      return it->template get<T>();
    }
  }
  try {
    return it->template get<T>();
  } catch (const json::exception& e) {
    raise<format_error>(where, ": field '", field, "' has the wrong type (", it->type_name(), "): ", e.what());
  }
}

/// The deepest nesting of arrays and objects in JSON text, found by one scan that skips strings and builds nothing
/// (`[[1]]` is 2, a scalar 0). For invalid text it is what the brackets say; the parser rejects the text later.
[[nodiscard]] inline std::size_t json_nesting_depth(std::string_view text) noexcept {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;  // the escaped character cannot end the string
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

/// Parses untrusted JSON text. Nesting deeper than `max_depth` is refused before any value is built: nlohmann
/// copies, compares and dumps values recursively, so a 100,000-deep array would overflow the stack.
/// @throws E "<where>: JSON nesting depth <d> is more than the limit of <max_depth> (acttok::limits::json_depth)";
///         json::exception (parse_error, out_of_range for numbers beyond double's range) for invalid text, for the
///         caller to word
template <class E = format_error>
[[nodiscard]] json parse_json(std::string_view text, std::string_view where,
                              std::size_t max_depth = limits{}.json_depth) {
  if (const std::size_t depth = json_nesting_depth(text); depth > max_depth)
    raise<E>(where, ": JSON nesting depth ", depth, " is more than the limit of ", max_depth,
             " (acttok::limits::json_depth)");
  return json::parse(text.begin(), text.end());
}

/// Reads and parses a whole JSON file (at most `lim.json_bytes`, nested at most `lim.json_depth` deep).
/// @throws format_error naming `where` and the file if it cannot be read, is too large or too deep, or is not valid
///         JSON (including numbers beyond double's range, which nlohmann reports as out_of_range)
template <class = void>
[[nodiscard]] inline json read_json_file(const std::filesystem::path& path, std::string_view where,
                                         const limits& lim = {}) {
  const std::string text = read_file(path, where, lim.json_bytes);
  const std::string subject = concat(where, ": '", path.string(), "'");
  try {
    return parse_json(text, subject, lim.json_depth);
  } catch (const json::exception& e) {
    raise<format_error>(subject, " is not valid JSON (", e.what(), ")");
  } catch (const std::bad_alloc&) {
    raise<format_error>(subject, ": out of memory parsing ", text.size(), " bytes of JSON");
  }
}

/// Runs `parse` (building an object from a file's JSON) so that every failure is a format_error naming the file:
/// policies' format_errors get the file appended; a json::exception a parser let through becomes one too.
template <class F>
[[nodiscard]] auto naming_file(const std::filesystem::path& path, std::string_view where, F&& parse) -> decltype(parse()) {
  try {
    return std::forward<F>(parse)();
  } catch (const format_error& e) {
    raise<format_error>(e.what(), " [file '", path.string(), "']");
  } catch (const json::exception& e) {
    raise<format_error>(where, ": malformed content (", e.what(), ") [file '", path.string(), "']");
  } catch (const std::bad_alloc&) {
    raise<format_error>(where, ": out of memory building the content of '", path.string(), "'");
  }
}

/// Reads a policy section `object[field]` and checks that its "kind" is `expected`.
template <class = void>
[[nodiscard]] inline const json& get_section(const json& object, std::string_view where, std::string_view field,
                                             std::string_view expected_kind) {
  if (!object.is_object()) raise<format_error>(where, ": expected a JSON object, found ", object.type_name());
  const auto it = object.find(field);
  if (it == object.end()) raise<format_error>(where, ": field '", field, "' is missing");
  const auto kind = get_field<std::string>(*it, where, "kind");
  if (kind != expected_kind)
    raise<format_error>(where, ": ", field, " is '", kind, "' but this tokenizer type expects '", expected_kind, "'");
  return *it;
}

}  // namespace detail
}  // namespace acttok
