#pragma once
// The one way to map an enum to a value per enumerator (its name for humans, the matching IDL
// enumerator, ...): a table in declaration order instead of a switch with a case per enumerator.
#include <cstddef>
#include <type_traits>

namespace toro::core {

/// table[value] for an enum whose enumerators run 0, 1, ..., Last; `fallback` for a value outside them
/// (an integer cast to the enum). A table with more or fewer entries than enumerators does not compile.
/// E.g. `return core::enumEntry<Color::kBlue>(c, {"red", "green", "blue"}, "unknown");`.
/// Real-time safe: constant time, no allocation, no exceptions.
template <auto Last, class T, std::size_t N>
constexpr T enumEntry(decltype(Last) value, const T (&table)[N], T fallback) noexcept {
  using Enum = decltype(Last);
  static_assert(std::is_enum_v<Enum>, "enumEntry: Last must be an enumerator");
  static_assert(N == static_cast<std::size_t>(Last) + 1, "enumEntry: one entry per enumerator 0..Last");
  // A negative value of a signed underlying type wraps to a large index: also the fallback.
  const auto index = static_cast<std::size_t>(static_cast<std::underlying_type_t<Enum>>(value));
  return index < N ? table[index] : fallback;
}

}  // namespace toro::core
