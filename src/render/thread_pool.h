/// \file thread_pool.h
/// \brief A renderer's worker threads: started once (when the thread count
/// is set), woken per frame, never created per frame. run() allocates
/// nothing.
///
/// Waking a blocked thread costs tens of microseconds here (a futex and,
/// on a virtual machine, an idle vCPU to wake), twice per run: the worker
/// starts late and the caller learns late that it finished. A frame of
/// a few milliseconds makes one or two runs back to back, so both sides
/// spin for a while (kSpin) before blocking, unless the pool has more
/// threads than the machine has cores (a spinning thread would then take
/// a core from one with work).
#pragma once

#include <algorithm>
#include <atomic>
#include <climits>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace isc {

class ThreadPool {
 public:
  using Task = void (*)(void* context, int threadIndex);

  ThreadPool() = default;
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Total threads including the caller's (>= 1). Joins or starts workers;
  /// if one cannot be started the pool keeps its old size and this throws
  /// isc::Error (ISC_ERROR_OUT_OF_MEMORY) or std::bad_alloc.
  void resize(int threads);
  /// The cores the calling thread may run on (its CPU affinity mask on
  /// Linux, normally the process's; else std::thread::hardware_concurrency()),
  /// at least 1. A container pinned to 2 CPUs of a 64-core host gets 2.
  static int availableCores() noexcept;
  int size() const noexcept { return int(mWorkers.size()) + 1; }
  /// Heap bytes of the worker handles (not the threads' stacks, which the
  /// system maps for each thread).
  uint64_t memoryBytes() const noexcept {
    return mWorkers.capacity() * sizeof(std::thread);
  }

  /// Runs task on every thread (the caller is thread 0); returns when all
  /// have finished. The task must not throw.
  void run(Task task, void* context) noexcept;

  /// Calls f(begin, end) on [0, n) split evenly between the threads (a
  /// range per thread, none empty; serially with one thread), as run().
  template <class F>
  void runSplit(int n, F&& f) noexcept {
    const int parts = std::min(size(), n);
    if (parts <= 1) {
      if (n > 0) f(0, n);
      return;
    }
    struct Job {
      std::remove_reference_t<F>* f;
      int n, parts;
    } job{&f, n, parts};
    run(
        [](void* p, int t) {
          const Job& j = *static_cast<const Job*>(p);
          if (t >= j.parts) return;
          (*j.f)(int(int64_t(j.n) * t / j.parts), int(int64_t(j.n) * (t + 1) / j.parts));
        },
        &job);
  }

  /// How long a thread spins for the next run (a worker) or for the
  /// workers to finish (the caller) before it blocks.
  static constexpr std::chrono::microseconds kSpin{500};

 private:
  void workerLoop(int index, unsigned long seen);
  /// Joins the workers of index `keep` and above (thread 0 is the caller).
  void stopFrom(int keep) noexcept;
  /// Spins until done() or kSpin has passed (at once if !mSpin); done().
  template <class Done>
  bool spinFor(Done done) const noexcept;

  std::vector<std::thread> mWorkers;
  std::mutex mMutex;
  std::condition_variable mWake, mDone;
  // Written by run() before it publishes mGeneration (release), read by
  // the workers after they see it (acquire).
  Task mTask = nullptr;
  void* mContext = nullptr;
  std::atomic<unsigned long> mGeneration{0};
  std::atomic<int> mPending{0};
  // Workers of this index and above return (stopFrom); INT_MAX otherwise.
  std::atomic<int> mKeep{INT_MAX};
  std::atomic<bool> mSpin{false};  // set by resize() while workers run
};

}  // namespace isc
