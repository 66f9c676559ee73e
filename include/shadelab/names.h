// The names of the enumerations the user meets — in the scene format, on the command line, in
// --stats and in the sweep — one table each, in the enumeration's order.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "shadelab/options.h"

namespace shadelab {

template <class E>
struct EnumNames;  // static constexpr const char* names[]: names[int(e)] is e's name

template <>
struct EnumNames<Core> {
  static constexpr const char* names[] = {"raycast", "scanline", "reference"};
};
template <>
struct EnumNames<ShadingMode> {
  static constexpr const char* names[] = {"flat", "gouraud", "phong"};
};
template <>
struct EnumNames<SpecularModel> {
  static constexpr const char* names[] = {"phong", "blinn"};
};
template <>
struct EnumNames<Interp> {
  static constexpr const char* names[] = {"perspective", "screen"};
};
template <>
struct EnumNames<BvhQuality> {
  static constexpr const char* names[] = {"auto", "low", "medium", "high"};
};

template <>
struct EnumNames<ShadowFilter> {
  static constexpr const char* names[] = {"none", "pcf"};
};
template <>
struct EnumNames<Ease> {
  static constexpr const char* names[] = {"linear", "smoothstep"};
};

template <class E>
const char* name_of(E e) {
  return EnumNames<E>::names[std::size_t(e)];
}

// Every name of E, in order (for CLI11's IsMember and the scene parser's choices).
template <class E>
std::vector<std::string> names_of() {
  return {std::begin(EnumNames<E>::names), std::end(EnumNames<E>::names)};
}

// The value named `name`, if there is one.
template <class E>
std::optional<E> from_name(std::string_view name) {
  std::size_t i = 0;
  for (const char* n : EnumNames<E>::names) {
    if (name == n) return E(i);
    ++i;
  }
  return std::nullopt;
}

}  // namespace shadelab
