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
}

extern "C" int pthread_create(pthread_t *thread, const pthread_attr_t *attr,
                              void *(*start)(void *), void *arg) {
  using Fn = int (*)(pthread_t *, const pthread_attr_t *, void *(*)(void *), void *);
  static const Fn real = reinterpret_cast<Fn>(dlsym(RTLD_NEXT, "pthread_create"));
  if (gCountdown.load() > 0 && gCountdown.fetch_sub(1) == 1) return EAGAIN;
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
