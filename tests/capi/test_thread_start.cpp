/**
 * \file test_thread_start.cpp
 * \brief Worker threads that cannot be started: ISC_ERROR_OUT_OF_MEMORY,
 *        and the renderer keeps the threads it had.
 *
 * This executable interposes pthread_create (the library starts its
 * workers through std::thread, which calls it): armed with a countdown n,
 * the n-th thread creation from then on fails with EAGAIN, what glibc
 * returns at RLIMIT_NPROC. Not built with sanitizers, which interpose
 * pthread_create themselves.
 */
#include <dlfcn.h>
#include <pthread.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <string>

#include "capi_util.h"
#include "volumes.h"

namespace {
std::atomic<int> gCountdown{0};
std::atomic<int> gStarted{0};  // threads started
}

extern "C" int pthread_create(pthread_t *thread, const pthread_attr_t *attr,
                              void *(*start)(void *), void *arg) {
  using Fn = int (*)(pthread_t *, const pthread_attr_t *, void *(*)(void *), void *);
  static const Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pthread_create"));
  if (gCountdown.load() > 0 && gCountdown.fetch_sub(1) == 1) return EAGAIN;
  ++gStarted;
  return real(thread, attr, start, arg);
}

using namespace isct;

namespace {

struct Armed {
  explicit Armed(int n) { gCountdown = n; }
  ~Armed() { gCountdown = 0; }
};

TEST(ThreadStart, SetThreadsKeepsTheThreadsItHad) {
  const AnalyticVolume v = sphereField(20, 18, 16, {1, 1, 1}, {9.4, 8.6, 7.5}, 6.5);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r(isc_renderer_create(32, 24));
  ASSERT_TRUE(r);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2), ISC_OK);
  const Frame before = renderFrame(r.get(), vol.get(), 32, 24);
  ASSERT_EQ(before.status, ISC_OK) << before.message;
  ASSERT_EQ(before.stats.threads, 2u);
  // Growing to 5: the first, second or third new worker cannot start.
  for (int n = 1; n <= 3; ++n) {
    SCOPED_TRACE(n);
    isc_status st;
    {
      Armed armed(n);
      st = isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 5);
    }
    EXPECT_EQ(st, ISC_ERROR_OUT_OF_MEMORY);
    EXPECT_NE(std::string(isc_renderer_error_message(r.get())).find("thread"), std::string::npos)
        << isc_renderer_error_message(r.get());
    int32_t t = -1;
    ASSERT_EQ(isc_renderer_get_int(r.get(), ISC_PARAM_THREADS, &t), ISC_OK);
    EXPECT_EQ(t, 2);
    const Frame f = renderFrame(r.get(), vol.get(), 32, 24);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    EXPECT_EQ(f.stats.threads, 2u) << "the pool must keep its workers";
    EXPECT_EQ(f.rgba, before.rgba);
  }
  // Unarmed it grows, and shrinks back (shrinking starts no thread).
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 5), ISC_OK);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), 32, 24).stats.threads, 5u);
  {
    Armed armed(1);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 3), ISC_OK);
  }
  const Frame f = renderFrame(r.get(), vol.get(), 32, 24);
  EXPECT_EQ(f.stats.threads, 3u);
  EXPECT_EQ(f.rgba, before.rgba);
}

// A volume's min-max map and bricked copy are built on the rendering
// renderer's thread count; a helper thread that cannot start leaves its
// part to the calling thread, so the build still succeeds (it used to
// return ISC_ERROR_UNKNOWN, or abort with a joinable thread unwound).
TEST(ThreadStart, VolumeBuildsUseTheRenderersThreadsAndNeedNone) {
  const AnalyticVolume v = sphereField(40, 36, 32, {1, 1, 1}, {19.5, 17.5, 15.5}, 12.0);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0);
  auto frame = [&](int threads, int failAt, int *started) {
    VolumePtr vol = makeVolume(v);  // a new volume: its map and copy are built
    EXPECT_TRUE(vol);
    RendererPtr r(isc_renderer_create(32, 24));
    EXPECT_TRUE(r);
    EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
    EXPECT_EQ(setSurface(r.get(), 0.0), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, threads), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_ON), ISC_OK);
    const int before = gStarted.load();
    Frame f;
    {
      Armed armed(failAt);
      f = renderFrame(r.get(), vol.get(), 32, 24);
    }
    *started = gStarted.load() - before;
    return f;
  };
  int started = -1;
  const Frame one = frame(1, 0, &started);
  ASSERT_EQ(one.status, ISC_OK) << one.message;
  EXPECT_EQ(started, 0) << "ISC_PARAM_THREADS 1: the calling thread only";
  const Frame two = frame(2, 0, &started);
  ASSERT_EQ(two.status, ISC_OK) << two.message;
  EXPECT_GT(started, 0) << "two threads build in parallel";
  EXPECT_EQ(two.rgba, one.rgba);
  for (int n = 1; n <= 2; ++n) {  // the map's first helper, then a later one
    SCOPED_TRACE(n);
    const Frame f = frame(2, n, &started);
    EXPECT_EQ(f.status, ISC_OK) << f.message;
    EXPECT_EQ(f.rgba, one.rgba);
  }
}

TEST(ThreadStart, CreateFailsWithOutOfMemory) {
  // The default thread count is every core: with two or more, create starts
  // a worker, and the first that cannot start fails it.
  isc_renderer *r;
  {
    Armed armed(1);
    r = isc_renderer_create(16, 16);
  }
  if (r) {  // one core: no worker to start
    RendererPtr keep(r);
    int32_t t = -1;
    ASSERT_EQ(isc_renderer_get_int(r, ISC_PARAM_THREADS, &t), ISC_OK);
    EXPECT_EQ(t, 0);
    const AnalyticVolume v = sphereField(12, 12, 12, {1, 1, 1}, {5.5, 5.5, 5.5}, 4.0);
    VolumePtr vol = makeVolume(v);
    ASSERT_EQ(setSurface(r, 0.0), ISC_OK);
    EXPECT_EQ(renderFrame(r, vol.get(), 16, 16).stats.threads, 1u);
    return;
  }
  EXPECT_EQ(isc_last_status(), ISC_ERROR_OUT_OF_MEMORY);
  EXPECT_NE(std::string(isc_last_error_message()).find("thread"), std::string::npos)
      << isc_last_error_message();
}

}  // namespace
