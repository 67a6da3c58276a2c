/// \file thread_pool.cpp
#include "render/thread_pool.h"

#include <algorithm>
#include <system_error>

#include "common/error.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif
#if defined(__linux__)
#include <sched.h>
#endif

namespace isc {

namespace {

void cpuRelax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

}  // namespace

ThreadPool::~ThreadPool() { stopFrom(1); }

int ThreadPool::availableCores() noexcept {
#if defined(__linux__) && defined(CPU_COUNT)
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
#endif
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

template <class Done>
bool ThreadPool::spinFor(Done done) const noexcept {
  if (!mSpin.load(std::memory_order_relaxed)) return done();
  const auto end = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      cpuRelax();
    }
    if (std::chrono::steady_clock::now() >= end) return done();
  }
}

void ThreadPool::stopFrom(int keep) noexcept {
  const size_t first = size_t(std::max(keep, 1) - 1);
  if (first >= mWorkers.size()) return;
  {
    std::lock_guard<std::mutex> lock(mMutex);
    mKeep.store(keep, std::memory_order_release);
  }
  mWake.notify_all();
  for (size_t w = first; w < mWorkers.size(); ++w) mWorkers[w].join();
  mWorkers.erase(mWorkers.begin() + long(first), mWorkers.end());
  mKeep.store(INT_MAX, std::memory_order_relaxed);
}

void ThreadPool::resize(int threads) {
  if (threads < 1) threads = 1;
  const int old = size();
  if (threads == old) return;
  if (threads < old) {
    stopFrom(threads);
  } else {
    mWorkers.reserve(size_t(threads - 1));  // may throw before anything changed
    // New workers must wait for the next run(), not replay the last one.
    const unsigned long generation = mGeneration.load(std::memory_order_relaxed);
    try {
      for (int i = old; i < threads; ++i)
        mWorkers.emplace_back([this, i, generation] { workerLoop(i, generation); });
    } catch (const std::system_error& e) {
      stopFrom(old);
      fail(ISC_ERROR_OUT_OF_MEMORY, "cannot start the worker threads (%d wanted): %s",
           threads - 1, e.what());
    } catch (...) {
      stopFrom(old);
      throw;
    }
  }
  mSpin.store(threads <= availableCores(), std::memory_order_relaxed);
}

void ThreadPool::workerLoop(int index, unsigned long seen) {
  auto woken = [&] {
    return index >= mKeep.load(std::memory_order_acquire) ||
           mGeneration.load(std::memory_order_acquire) != seen;
  };
  for (;;) {
    if (!spinFor(woken)) {
      // run() publishes under the mutex, so this check and the wait
      // cannot miss its notify.
      std::unique_lock<std::mutex> lock(mMutex);
      mWake.wait(lock, woken);
    }
    if (index >= mKeep.load(std::memory_order_acquire)) return;
    seen = mGeneration.load(std::memory_order_acquire);
    mTask(mContext, index);
    if (mPending.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      // The caller checks mPending under the mutex before it blocks.
      { std::lock_guard<std::mutex> lock(mMutex); }
      mDone.notify_one();
    }
  }
}

void ThreadPool::run(Task task, void* context) noexcept {
  if (mWorkers.empty()) {
    task(context, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mMutex);
    mTask = task;
    mContext = context;
    mPending.store(int(mWorkers.size()), std::memory_order_relaxed);
    mGeneration.fetch_add(1, std::memory_order_release);
  }
  mWake.notify_all();
  task(context, 0);
  auto finished = [&] { return mPending.load(std::memory_order_acquire) == 0; };
  if (!spinFor(finished)) {
    std::unique_lock<std::mutex> lock(mMutex);
    mDone.wait(lock, finished);
  }
}

}  // namespace isc
