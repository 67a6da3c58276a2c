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

template <class F>
void parallelFor(int count, int threads, const F& body) {
  threads = std::max(1, std::min(threads, count));
  const int chunk = (count + threads - 1) / threads;
  std::vector<std::thread> pool;
  int next = 1;  // the first range no thread took
  if (threads > 1) {
    try {
      pool.reserve(size_t(threads - 1));
      for (; next < threads; ++next) {
        const int b = next * chunk, e = std::min(count, b + chunk);
        if (b < e) pool.emplace_back([&body, b, e] { body(b, e); });
      }
    } catch (...) {
    }
  }
  body(0, std::min(count, chunk));
  for (int t = next; t < threads; ++t) {
    const int b = t * chunk, e = std::min(count, b + chunk);
    if (b < e) body(b, e);
  }
  for (std::thread& th : pool) th.join();
}

}  // namespace isc
