/// \file test_thread_pool.cpp
#include <gtest/gtest.h>

#include <atomic>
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

}  // namespace
}  // namespace isc
