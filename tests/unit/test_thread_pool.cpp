/// \file test_thread_pool.cpp
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <set>
#include <mutex>

#include "render/thread_pool.h"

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

}  // namespace
}  // namespace isc
