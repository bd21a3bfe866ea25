/// @file
/// One name table per choice: an enum's names, written once, for printing it, for parsing it
/// (with an error that lists the allowed names) and for the lists that help texts and
/// command-line checks show.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "hlmpc/core/exceptions.hpp"

namespace hlmpc {

/// The names of an enum's values. An enum opts in with a function found by argument-dependent
/// lookup, `constexpr auto name_table(std::type_identity<E>)`, that returns one:
///
///     enum class Road { straight, ring };
///     constexpr NameTable<Road, 2> name_table(std::type_identity<Road>) {
///       return {{{{Road::straight, "straight"}, {Road::ring, "ring"}}}};
///     }
///     Road r = from_string<Road>("ring", "--road");   // throws, listing the names, on "rings"
///     std::string_view n = name_of(r);                 // "ring"
template <class E, std::size_t N>
struct NameTable {
  std::array<std::pair<E, std::string_view>, N> entries;  ///< each value and its one name

  /// The name of `value` ("?" for a value the table lacks).
  constexpr std::string_view name(E value) const {
    for (const auto& [v, n] : entries) {
      if (v == value) return n;
    }
    return "?";
  }
  /// Whether `text` names a value; if it does, the value is stored in `value`.
  constexpr bool find(std::string_view text, E& value) const {
    for (const auto& [v, n] : entries) {
      if (n == text) {
        value = v;
        return true;
      }
    }
    return false;
  }
  /// The names, in the table's order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& entry : entries) out.emplace_back(entry.second);
    return out;
  }
  /// The names as a sentence, "a, b or c", with `also` as a last name when it is not empty.
  std::string allowed(std::string_view also = {}) const {
    std::vector<std::string> all = names();
    if (!also.empty()) all.emplace_back(also);
    std::string out;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (i > 0) out += i + 1 == all.size() ? " or " : ", ";
      out += all[i];
    }
    return out;
  }
};

/// An enum with a name table (see NameTable).
template <class E>
concept NamedEnum = std::is_enum_v<E> && requires {
  name_table(std::type_identity<E>{});
};

/// The table of E.
template <NamedEnum E>
constexpr auto names_of() {
  return name_table(std::type_identity<E>{});
}

/// The name of `value`.
template <NamedEnum E>
constexpr std::string_view name_of(E value) {
  return names_of<E>().name(value);
}

/// The value of E named `text`; throws hlmpc::invalid_argument
/// `<field> = "<text>": expected a, b or c` for any other text.
template <NamedEnum E>
E from_string(std::string_view text, std::string_view field) {
  E value{};
  if (names_of<E>().find(text, value)) return value;
  throw invalid_argument(std::string(field) + " = \"" + std::string(text) + "\": expected " +
                         names_of<E>().allowed());
}

}  // namespace hlmpc
