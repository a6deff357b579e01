// SPDX-License-Identifier: Apache-2.0
// acttok: the Serializable requirement every policy meets, and checked field access for loading files.
#pragma once

#include "acttok/core/error.hpp"

#include <nlohmann/json.hpp>

#include <concepts>
#include <string>
#include <string_view>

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

/// Reads `object[field]` as T. Missing fields and wrong types are format_errors naming `where.field`.
template <class T>
[[nodiscard]] T get_field(const json& object, std::string_view where, std::string_view field) {
  if (!object.is_object()) raise<format_error>(where, ": expected a JSON object, found ", object.type_name());
  const auto it = object.find(field);
  if (it == object.end()) raise<format_error>(where, ": field '", field, "' is missing");
  try {
    return it->template get<T>();
  } catch (const json::exception& e) {
    raise<format_error>(where, ": field '", field, "' has the wrong type (", it->type_name(), "): ", e.what());
  }
}

/// Reads a policy section `object[field]` and checks that its "kind" is `expected`.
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
