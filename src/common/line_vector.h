/// \file line_vector.h
/// \brief std::vector whose data starts on a cache line.
///
/// Per-pixel buffers that the frame's threads write tile by tile: a tile
/// row that starts on a line shares no line with its neighbours, which the
/// other thread is usually writing at the same time (the saved frame's
/// one-byte kinds; malloc's 16-byte alignment put every tile edge inside
/// a line).
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace isc {

constexpr size_t kCacheLine = 64;

template <class T>
struct LineAllocator {
  using value_type = T;
  LineAllocator() noexcept = default;
  template <class U>
  LineAllocator(const LineAllocator<U>&) noexcept {}
  T* allocate(size_t n) {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(kCacheLine)));
  }
  void deallocate(T* p, size_t) noexcept { ::operator delete(p, std::align_val_t(kCacheLine)); }
  template <class U>
  bool operator==(const LineAllocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const LineAllocator<U>&) const noexcept { return false; }
};

template <class T>
using LineVector = std::vector<T, LineAllocator<T>>;

}  // namespace isc
