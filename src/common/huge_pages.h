/// \file huge_pages.h
/// \brief Advice that a large buffer be backed by transparent huge pages.
///
/// A volume-sized buffer (the bricked copy, the library's copy of the
/// voxels) is written once, right after it is allocated, and every 4 KiB
/// page of it then faults in on its own: on this project's 2-core VM that
/// took 240 ms for 100 MB against 6 to 30 ms with 2 MiB pages. Linux only
/// (elsewhere nothing happens); the advice may be ignored, which changes
/// nothing but the time.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace isc {

/// Advises huge pages for the 2 MiB-aligned part of [p, p + bytes).
inline void adviseHugePages(void* p, size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  if (bytes < 2 * kHuge) return;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

}  // namespace isc
