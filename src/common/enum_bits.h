/// \file enum_bits.h
/// \brief Reading a C enum that came from the caller as plain bits: C lets
/// any int through an enum-typed parameter or field, while in C++ loading an
/// out-of-range enumerator is undefined (UBSan's -fsanitize=enum), so every
/// caller-supplied enum is read as its integer before it is validated.
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace isc {

template <class E>
inline int64_t enumBits(const E& e) noexcept {
  static_assert(std::is_enum_v<E>, "enumBits reads enums");
  std::underlying_type_t<E> v;
  std::memcpy(&v, &e, sizeof v);
  return int64_t(v);
}

}  // namespace isc
