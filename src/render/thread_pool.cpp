/// \file thread_pool.cpp
#include "render/thread_pool.h"

namespace isc {

ThreadPool::~ThreadPool() { stopAll(); }

void ThreadPool::stopAll() {
  {
    std::lock_guard<std::mutex> lock(mMutex);
    mStop = true;
  }
  mWake.notify_all();
  for (auto& t : mWorkers) t.join();
  mWorkers.clear();
  mStop = false;
}

void ThreadPool::resize(int threads) {
  if (threads < 1) threads = 1;
  if (threads == size()) return;
  stopAll();
  mWorkers.reserve(size_t(threads - 1));
  // New workers must wait for the next run(), not replay the last one.
  const unsigned long generation = mGeneration;
  try {
    for (int i = 1; i < threads; ++i)
      mWorkers.emplace_back([this, i, generation] { workerLoop(i, generation); });
  } catch (...) {
    stopAll();
    throw;
  }
}

void ThreadPool::workerLoop(int index, unsigned long seen) {
  for (;;) {
    Task task;
    void* context;
    {
      std::unique_lock<std::mutex> lock(mMutex);
      mWake.wait(lock, [&] { return mStop || mGeneration != seen; });
      if (mStop) return;
      seen = mGeneration;
      task = mTask;
      context = mContext;
    }
    task(context, index);
    {
      std::lock_guard<std::mutex> lock(mMutex);
      if (--mPending == 0) mDone.notify_one();
    }
  }
}

void ThreadPool::run(Task task, void* context) noexcept {
  if (!mWorkers.empty()) {
    std::lock_guard<std::mutex> lock(mMutex);
    mTask = task;
    mContext = context;
    mPending = int(mWorkers.size());
    ++mGeneration;
  }
  mWake.notify_all();
  task(context, 0);
  if (!mWorkers.empty()) {
    std::unique_lock<std::mutex> lock(mMutex);
    mDone.wait(lock, [&] { return mPending == 0; });
  }
}

}  // namespace isc
