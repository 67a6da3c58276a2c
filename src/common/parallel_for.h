/// \file parallel_for.h
/// \brief [0, count) split into up to `threads` ranges, each run as
/// body(begin, end) on a thread of its own, the first on the caller's: the
/// builds of a volume's structures, which belong to no renderer's pool. A
/// range whose thread cannot be started (the system's thread limit, no
/// memory for it) runs on the calling thread after its own, so a build
/// never fails for want of threads.
#pragma once

#include <algorithm>
#include <thread>
#include <vector>

namespace isc {

/// How many ranges parallelFor(count, threads, ...) makes, at most: a
/// caller sizes per-range scratch by it (allocated before, on its own
/// thread, since a throw on another thread would end the process).
inline int parallelParts(int count, int threads) {
  return std::max(1, std::min(threads, count));
}

/// As parallelFor, with the range's index in [0, parallelParts(count,
/// threads)): body(part, begin, end).
template <class F>
void parallelForParts(int count, int threads, const F& body) {
  threads = parallelParts(count, threads);
  const int chunk = std::max(1, (count + threads - 1) / threads);
  std::vector<std::thread> pool;
  int next = 1;  // the first range no thread took
  if (threads > 1) {
    try {
      pool.reserve(size_t(threads - 1));
      for (; next < threads; ++next) {
        const int b = next * chunk, e = std::min(count, b + chunk);
        if (b < e) pool.emplace_back([&body, next, b, e] { body(next, b, e); });
      }
    } catch (...) {
    }
  }
  body(0, 0, std::min(count, chunk));
  for (int t = next; t < threads; ++t) {
    const int b = t * chunk, e = std::min(count, b + chunk);
    if (b < e) body(t, b, e);
  }
  for (std::thread& th : pool) th.join();
}

template <class F>
void parallelFor(int count, int threads, const F& body) {
  parallelForParts(count, threads, [&body](int, int b, int e) { body(b, e); });
}

}  // namespace isc
