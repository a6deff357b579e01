// SPDX-License-Identifier: Apache-2.0
// acttok: a paradigm's options set by name from JSON (the tool's flags, Python keyword arguments, config files).
#pragma once

#include "acttok/core/error.hpp"
#include "acttok/core/serialize.hpp"

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace acttok {

/// The names of an enumeration's values, for options given as text. Specialize it for an enumeration used in
/// a paradigm's options: `static constexpr std::pair<std::string_view, E> values[] = {{"name", E::x}, …};`.
template <class E>
struct enum_names;

namespace detail {

template <class E>
concept named_enum = std::is_enum_v<E> && requires { enum_names<E>::values; };

/// Reads one option value from JSON into `value`, checking its type and range.
/// @throws invalid_input naming `where`, the option and the value
template <class T>
void read_option(const json& j, T& value, std::string_view where, std::string_view name) {
  const auto bad = [&](std::string_view expected) {
    raise<invalid_input>(where, ": option '", name, "' is ", j.dump(), ", expected ", expected);
  };
  if constexpr (std::same_as<T, bool>) {
    if (!j.is_boolean()) bad("true or false");
    value = j.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!j.is_number_integer()) bad("an integer");
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
        bad("an integer at most " + std::to_string(std::numeric_limits<T>::max()));
      value = static_cast<T>(v);
    } else {
      const auto v = j.get<std::int64_t>();
      if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
          (std::is_signed_v<T> && v > static_cast<std::int64_t>(std::numeric_limits<T>::max())))
        bad("an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
            std::to_string(std::numeric_limits<T>::max()) + "]");
      value = static_cast<T>(v);
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!j.is_number()) bad("a number");
    value = j.get<T>();
  } else if constexpr (named_enum<T>) {
    std::string known;
    for (const auto& [text, e] : enum_names<T>::values) {
      if (j.is_string() && j.get_ref<const std::string&>() == text) {
        value = e;
        return;
      }
      known += (known.empty() ? "" : ", ") + std::string(text);
    }
    bad("one of " + known);
  } else if constexpr (requires { typename T::value_type; requires std::same_as<T, std::optional<typename T::value_type>>; }) {
    if (j.is_null()) {
      value.reset();
      return;
    }
    typename T::value_type v{};
    read_option(j, v, where, name);
    value = v;
  } else {
    static_assert(sizeof(T) == 0, "read_option: an option of this type cannot be set by name");
  }
}

/// One option's value as JSON (enumerations as their names, unset optionals as null).
template <class T>
[[nodiscard]] json option_to_json(const T& value) {
  if constexpr (named_enum<T>) {
    for (const auto& [text, e] : enum_names<T>::values)
      if (e == value) return std::string(text);
    return nullptr;
  } else if constexpr (requires { value.has_value(); }) {
    return value ? option_to_json(*value) : json(nullptr);
  } else {
    return value;
  }
}

}  // namespace detail

/// What a paradigm's options look like by name: each paradigm's descriptor lists its fields once
/// (`P::fields(options, visit)` calls `visit(name, member, doc)` for each), and these read and write them.
template <class P>
struct paradigm_option_set {
  using options_type = typename P::options_type;

  /// The options in `j` (a JSON object; absent keys keep their defaults).
  /// @throws invalid_input if `j` is not an object, names an option the paradigm does not have, or a value is
  ///         of the wrong type or range (naming the option, the value and what was expected)
  [[nodiscard]] static options_type from_json(const json& j, std::string_view where) {
    options_type o{};
    if (j.is_null()) return o;
    if (!j.is_object())
      detail::raise<invalid_input>(where, ": the options of ", P::name, " must be a JSON object, found ", j.type_name());
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& key = it.key();  // not a structured binding: lambdas below capture it (clang 14)
      const json& value = it.value();
      bool found = false;
      P::fields(o, [&](std::string_view name, auto& member, std::string_view) {
        if (!found && name == key) {
          detail::read_option(value, member, where, name);
          found = true;
        }
      });
      if (!found)
        detail::raise<invalid_input>(where, ": ", P::name, " has no option '", key, "'; its options are ",
                                     joined_names());
    }
    return o;
  }

  /// Every option with its value in `o`.
  [[nodiscard]] static json to_json(const options_type& o) {
    json j = json::object();
    auto copy = o;
    P::fields(copy, [&](std::string_view name, auto& member, std::string_view) {
      j[std::string(name)] = detail::option_to_json(member);
    });
    return j;
  }

  /// The option names, in the descriptor's order.
  [[nodiscard]] static std::vector<std::string> names() {
    std::vector<std::string> out;
    options_type o{};
    P::fields(o, [&](std::string_view name, auto&, std::string_view) { out.emplace_back(name); });
    return out;
  }

  /// The option names with one line of documentation each.
  [[nodiscard]] static std::vector<std::pair<std::string, std::string>> documented() {
    std::vector<std::pair<std::string, std::string>> out;
    options_type o{};
    P::fields(o, [&](std::string_view name, auto&, std::string_view doc) { out.emplace_back(name, doc); });
    return out;
  }

 private:
  [[nodiscard]] static std::string joined_names() {
    std::string s;
    for (const auto& n : names()) s += (s.empty() ? "" : ", ") + n;
    return s;
  }
};

}  // namespace acttok
