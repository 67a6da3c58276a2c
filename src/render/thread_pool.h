/// \file thread_pool.h
/// \brief A renderer's worker threads: started once (when the thread count
/// is set), woken per frame, never created per frame. run() allocates
/// nothing.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace isc {

class ThreadPool {
 public:
  using Task = void (*)(void* context, int threadIndex);

  ThreadPool() = default;
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Total threads including the caller's (>= 1). Joins or starts workers.
  void resize(int threads);
  int size() const noexcept { return int(mWorkers.size()) + 1; }
  /// Heap bytes of the worker handles (not the threads' stacks, which the
  /// system maps for each thread).
  uint64_t memoryBytes() const noexcept {
    return mWorkers.capacity() * sizeof(std::thread);
  }

  /// Runs task on every thread (the caller is thread 0); returns when all
  /// have finished. The task must not throw.
  void run(Task task, void* context) noexcept;

 private:
  void workerLoop(int index, unsigned long seen);
  void stopAll();

  std::vector<std::thread> mWorkers;
  std::mutex mMutex;
  std::condition_variable mWake, mDone;
  Task mTask = nullptr;
  void* mContext = nullptr;
  unsigned long mGeneration = 0;
  int mPending = 0;
  bool mStop = false;
};

}  // namespace isc
