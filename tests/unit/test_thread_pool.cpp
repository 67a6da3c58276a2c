/// \file test_thread_pool.cpp
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <set>
#include <vector>
#include <mutex>

#include "render/thread_pool.h"

#if defined(__linux__)
#include <sched.h>
#endif

namespace isc {
namespace {

struct Ctx {
  std::atomic<int> calls{0};
  std::mutex m;
  std::set<int> indices;
};

void task(void* p, int index) {
  Ctx& c = *static_cast<Ctx*>(p);
  ++c.calls;
  std::lock_guard<std::mutex> lock(c.m);
  c.indices.insert(index);
}

TEST(ThreadPool, RunsOnEveryThreadOncePerRun) {
  ThreadPool pool;
  for (int n : {1, 3, 2, 1}) {
    pool.resize(n);
    EXPECT_EQ(pool.size(), n);
    for (int rep = 0; rep < 50; ++rep) {
      Ctx c;
      pool.run(&task, &c);
      EXPECT_EQ(c.calls.load(), n);
      EXPECT_EQ(int(c.indices.size()), n);
    }
  }
}

TEST(ThreadPool, ResizedPoolDoesNotReplayThePreviousRun) {
  // Regression: workers started by resize() once replayed the last task
  // with its (dead) context.
  ThreadPool pool;
  pool.resize(2);
  Ctx first;
  pool.run(&task, &first);
  pool.resize(3);
  Ctx second;
  pool.run(&task, &second);
  EXPECT_EQ(first.calls.load(), 2);
  EXPECT_EQ(second.calls.load(), 3);
  pool.resize(1);
  pool.resize(2);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(first.calls.load(), 2);
  EXPECT_EQ(second.calls.load(), 3);
}

// resize() starts only the workers past the old count and joins only
// those past the new one (so that a failure can leave the old ones): after
// any sequence of sizes each run reaches threads 0..n-1 exactly once.
TEST(ThreadPool, GrowingAndShrinkingKeepsTheOtherWorkers) {
  ThreadPool pool;
  for (int n : {4, 2, 5, 3, 1, 4, 4, 6, 2}) {
    SCOPED_TRACE(n);
    pool.resize(n);
    ASSERT_EQ(pool.size(), n);
    for (int rep = 0; rep < 3; ++rep) {
      Ctx c;
      pool.run(&task, &c);
      EXPECT_EQ(c.calls.load(), n);
      EXPECT_EQ(int(c.indices.size()), n);
      EXPECT_EQ(c.indices.empty() ? -1 : *c.indices.rbegin(), n - 1);
    }
  }
}

// Back-to-back runs meet spinning workers and a spinning caller; runs
// further apart than kSpin meet blocked ones; a pool larger than the
// machine never spins. Each run must reach every thread exactly once
// (TSan checks the hand-over too: make tsan-test).
TEST(ThreadPool, EveryRunReachesEveryThreadWhetherSpinningOrBlocked) {
  const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
  for (int n : {2, cores, cores + 2}) {
    ThreadPool pool;
    pool.resize(n);
    for (int rep = 0; rep < 500; ++rep) {
      Ctx c;
      pool.run(&task, &c);
      ASSERT_EQ(c.calls.load(), n) << "back to back, run " << rep;
      ASSERT_EQ(int(c.indices.size()), n);
    }
    for (int rep = 0; rep < 5; ++rep) {
      std::this_thread::sleep_for(ThreadPool::kSpin * 4);
      Ctx c;
      pool.run(&task, &c);
      ASSERT_EQ(c.calls.load(), n) << "after a pause, run " << rep;
      ASSERT_EQ(int(c.indices.size()), n);
    }
  }
}

// runSplit covers [0, n) exactly once with at most one non-empty range
// per thread, for n below, at and above the thread count.
TEST(ThreadPool, RunSplitCoversTheRangeOnce) {
  for (int threads : {1, 2, 3, 4}) {
    ThreadPool pool;
    pool.resize(threads);
    for (int n : {0, 1, 2, 3, 5, 100}) {
      std::vector<std::atomic<int>> hits(size_t(n) + 1);
      std::atomic<int> calls{0};
      pool.runSplit(n, [&](int b, int e) {
        ++calls;
        EXPECT_LT(b, e);
        for (int i = b; i < e; ++i) ++hits[size_t(i)];
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(hits[size_t(i)].load(), 1) << threads << " " << n << " " << i;
      EXPECT_EQ(calls.load(), std::min(threads, n)) << threads << " threads, n " << n;
    }
  }
}

// The cores available follow the affinity mask, not the host's count.
TEST(ThreadPool, AvailableCoresFollowsTheAffinityMask) {
  const int n = ThreadPool::availableCores();
  EXPECT_GE(n, 1);
  EXPECT_LE(n, int(std::max(1u, std::thread::hardware_concurrency())));
#if defined(__linux__) && defined(CPU_COUNT)
  cpu_set_t saved;
  ASSERT_EQ(sched_getaffinity(0, sizeof saved, &saved), 0);
  EXPECT_EQ(n, CPU_COUNT(&saved));
  if (CPU_COUNT(&saved) > 1) {
    // One CPU only, on this thread (sched_getaffinity(0) reads the
    // calling thread's mask): availableCores() says 1.
    cpu_set_t one;
    CPU_ZERO(&one);
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &saved)) {
        CPU_SET(c, &one);
        break;
      }
    ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
    EXPECT_EQ(ThreadPool::availableCores(), 1);
    ASSERT_EQ(sched_setaffinity(0, sizeof saved, &saved), 0);
  }
#endif
}

// The caller's wait covers a worker that finishes long after it (past
// kSpin, so the caller blocks), and the context stays valid until then.
void slowOnWorkers(void* p, int index) {
  if (index > 0) std::this_thread::sleep_for(ThreadPool::kSpin * 4);
  ++static_cast<Ctx*>(p)->calls;
}

TEST(ThreadPool, RunWaitsForASlowWorker) {
  ThreadPool pool;
  pool.resize(2);
  for (int rep = 0; rep < 3; ++rep) {
    Ctx c;
    pool.run(&slowOnWorkers, &c);
    EXPECT_EQ(c.calls.load(), 2);
  }
}

}  // namespace
}  // namespace isc
