/**
 * \file test_thread_rules.cpp
 * \brief The thread rules of include/isocast.h, exercised: one volume
 *        shared by several renderers rendering at once on different
 *        threads (each renderer with its own worker threads), the lazily
 *        built min-max maps requested concurrently, handle-free functions
 *        called from every thread, and per-thread creation errors.
 *
 * Every frame rendered concurrently must equal, bit for bit, the same frame
 * rendered alone beforehand. `make tsan-test` runs this file (label
 * threads) under ThreadSanitizer, where it must produce no report.
 */
#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#ifdef ISC_TEST_OSMESA
#include <GL/osmesa.h>
#include <GL/gl.h>
#endif

#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

constexpr uint32_t kW = 40, kH = 32;
constexpr int kThreads = 4;

struct Job {
  isc_camera cam;
  int method, mode, node, workers;
  float iso;
};

bool sameBits(const Frame &a, const Frame &b) {
  return a.status == b.status && a.rgba == b.rgba &&
         std::memcmp(a.depth.data(), b.depth.data(),
                     a.depth.size() * sizeof(float)) == 0;
}

Frame renderJob(isc_renderer *r, const isc_volume *vol, const Job &j) {
  Frame f;
  if (isc_renderer_set_camera(r, &j.cam) != ISC_OK ||
      setSurface(r, j.iso) != ISC_OK ||
      isc_renderer_set_int(r, ISC_PARAM_METHOD, j.method) != ISC_OK ||
      isc_renderer_set_int(r, ISC_PARAM_INTERSECT, j.mode) != ISC_OK ||
      isc_renderer_set_int(r, ISC_PARAM_MINMAX_NODE, j.node) != ISC_OK ||
      isc_renderer_set_int(r, ISC_PARAM_THREADS, j.workers) != ISC_OK) {
    f.status = ISC_ERROR_UNKNOWN;
    f.message = isc_renderer_error_message(r);
    return f;
  }
  return renderFrame(r, vol, kW, kH, ISC_DEPTH_EYE);
}

std::vector<Job> makeJobs(const AnalyticVolume &v) {
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  std::vector<Job> jobs;
  const int nodes[] = {8, 4, 6, 8};  // several maps, built lazily, concurrently
  for (int i = 0; i < 16; ++i) {
    Job j;
    j.cam = orbitCamera(lo, hi, 23.0 * i, -30 + 7.0 * i, (i % 3) ? 30 : 0,
                        double(kW) / kH);
    j.method = (i % 4 == 3) ? ISC_METHOD_BRUTE : ISC_METHOD_MINMAX;
    j.mode = i % 4;
    j.node = nodes[i % 4];
    j.workers = 1 + i % 2;
    j.iso = float(v.iso + 0.05 * ((i % 5) - 2));
    jobs.push_back(j);
  }
  return jobs;
}

TEST(ThreadRules, RenderersSharingOneVolumeOnDifferentThreads) {
  const AnalyticVolume ml = marschnerLobb(40);
  // The frames rendered alone, each by a fresh renderer on this thread,
  // from a volume of its own (so its maps are built here, not shared).
  const std::vector<Job> jobs = makeJobs(ml);
  std::vector<Frame> expected;
  {
    VolumePtr alone = makeVolume(ml);
    ASSERT_TRUE(alone);
    for (const Job &j : jobs) {
      RendererPtr r(isc_renderer_create(kW, kH));
      ASSERT_TRUE(r);
      expected.push_back(renderJob(r.get(), alone.get(), j));
      ASSERT_EQ(expected.back().status, ISC_OK) << expected.back().message;
      EXPECT_GT(expected.back().stats.rays_hit, 20u)
          << "the surface should be in view";
    }
  }
  // The shared volume: no map built yet, so the first frames of several
  // threads ask for the same and for different maps at once.
  VolumePtr vol = makeVolume(ml);
  ASSERT_TRUE(vol);
  std::atomic<int> mismatches{0}, failures{0};
  std::atomic<bool> go{false};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      RendererPtr r(isc_renderer_create(kW, kH));  // one renderer per thread
      if (!r) {
        ++failures;
        return;
      }
      while (!go.load()) std::this_thread::yield();
      for (int round = 0; round < 2; ++round)
        for (size_t k = 0; k < jobs.size(); ++k) {
          const size_t i =
              (k + size_t(t) * 5) % jobs.size();  // different orders
          const Frame f = renderJob(r.get(), vol.get(), jobs[i]);
          if (f.status != ISC_OK)
            ++failures;
          else if (!sameBits(f, expected[i]))
            ++mismatches;
          // Read-only volume queries and handle-free calls, concurrently.
          double lo, hi;
          if (isc_volume_value_range(vol.get(), &lo, &hi) != ISC_OK) ++failures;
          if (isc_volume_memory_bytes(vol.get()) == 0) ++failures;
          if (std::strlen(isc_status_string(ISC_ERROR_LIMIT)) == 0) ++failures;
          double mn, mx, def;
          int isFloat;
          if (isc_param_bounds(ISC_PARAM_STEP, &mn, &mx, &def, &isFloat) !=
              ISC_OK)
            ++failures;
        }
    });
  go = true;
  for (std::thread &th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0)
      << "frames rendered concurrently differ from the same frames "
         "rendered alone";
}

TEST(ThreadRules, CreationErrorsArePerThread) {
  // A failing create on one thread leaves its status there only.
  std::atomic<bool> failed{false}, checked{false};
  isc_status other = ISC_ERROR_UNKNOWN;
  std::string otherMessage = "x";
  std::thread bad([&] {
    isc_renderer *r = isc_renderer_create(0, 0);
    EXPECT_EQ(r, nullptr);
    EXPECT_EQ(isc_last_status(), ISC_ERROR_INVALID_ARGUMENT);
    failed = true;
    while (!checked.load()) std::this_thread::yield();
    EXPECT_EQ(isc_last_status(), ISC_ERROR_INVALID_ARGUMENT)
        << "the other thread's success "
           "cleared this thread's error";
  });
  while (!failed.load()) std::this_thread::yield();
  std::thread good([&] {
    isc_renderer *r = isc_renderer_create(4, 4);
    other = isc_last_status();
    otherMessage = isc_last_error_message();
    isc_renderer_destroy(r);
  });
  good.join();
  checked = true;
  bad.join();
  EXPECT_EQ(other, ISC_OK);
  EXPECT_EQ(otherMessage, "");
}

TEST(ThreadRules, FailingCallsOnOneVolumeFromSeveralThreads) {
  // value_range and the limits may run on one volume from any number of
  // threads; failing ones each leave their own message on their thread
  // (the message used to be one string in the volume, written unlocked:
  // the heap broke in 3 of 3 runs of a review's program).
  const AnalyticVolume v = sphereField(8, 8, 8, Vec3(1, 1, 1), Vec3(3.5, 3.5, 3.5), 2.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  VolumePtr other = makeVolume(v);
  ASSERT_TRUE(other);
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      uint64_t value = 0;
      double lo = 0.0;
      for (int i = 0; i < 2000; ++i) {
        const bool limit = (i + t) % 2 == 0;
        const isc_status st = limit ? isc_volume_get_limit(vol.get(), isc_limit(77), &value)
                                    : isc_volume_value_range(vol.get(), &lo, nullptr);
        const std::string m = isc_volume_error_message(vol.get());
        const bool ok = st == ISC_ERROR_INVALID_ARGUMENT &&
                        m.find(limit ? "limit" : "NULL") != std::string::npos &&
                        std::string(isc_volume_error_message(other.get())).empty();
        if (!ok) ++wrong;
      }
    });
  for (std::thread &th : threads) th.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(ThreadRules, RenderersOnDifferentThreadsDestroyedWhileOthersRender) {
  // Creating and destroying renderers (joining their workers) on some
  // threads while others render the same volume.
  const AnalyticVolume v =
      sphereField(24, 24, 24, Vec3(1, 1, 1), Vec3(11.5, 11.7, 11.2), 8.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 40, 20, 30, 1.0);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 6; ++i) {
        RendererPtr r(isc_renderer_create(24, 24));
        if (!r || isc_renderer_set_camera(r.get(), &cam) != ISC_OK ||
            setSurface(r.get(), 0.0) != ISC_OK ||
            isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 1 + (t + i) % 2) !=
                ISC_OK) {
          ++failures;
          continue;
        }
        const Frame f = renderFrame(r.get(), vol.get(), 24, 24, ISC_DEPTH_EYE);
        if (f.status != ISC_OK || f.stats.rays_hit < 50) ++failures;
      }
    });
  for (std::thread &th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
}

/** A PARC renderer (it draws polygons from its first frame on) with the
 *  given polygon backend. */
RendererPtr glRenderer(const isc_camera &cam, isc_poly_backend backend) {
  RendererPtr r(isc_renderer_create(24, 24));
  if (!r || isc_renderer_set_camera(r.get(), &cam) != ISC_OK || setSurface(r.get(), 0.0) != ISC_OK ||
      isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_PARC) != ISC_OK ||
      isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, backend) != ISC_OK)
    return nullptr;
  return r;
}

TEST(ThreadRules, AGlRendererMovesBetweenThreads) {
  // The header lets a renderer be used from any thread, one at a time.
  // OSMesa binds a context to the thread that makes it current: a context
  // left bound on the threads that rendered with it was read after its
  // renderer had been destroyed on another (a segfault in
  // OSMesaMakeCurrent; 5 of 5 runs of renderers trading threads crashed).
  if (!isc_has_feature(ISC_FEATURE_OSMESA)) GTEST_SKIP() << "built without OSMesa";
  const AnalyticVolume v =
      sphereField(24, 24, 24, Vec3(1, 1, 1), Vec3(11.5, 11.7, 11.2), 8.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam0 = orbitCamera(lo, hi, 40, 20, 30, 1.0);
  const isc_camera cam1 = orbitCamera(lo, hi, 44, 22, 30, 1.0);
  RendererPtr cpu = glRenderer(cam0, ISC_POLY_CPU);
  ASSERT_TRUE(cpu);
  const Frame want0 = renderFrame(cpu.get(), vol.get(), 24, 24, ISC_DEPTH_EYE);
  ASSERT_EQ(isc_renderer_set_camera(cpu.get(), &cam1), ISC_OK);
  const Frame want1 = renderFrame(cpu.get(), vol.get(), 24, 24, ISC_DEPTH_EYE);
  ASSERT_EQ(want1.status, ISC_OK);
  ASSERT_GT(want1.stats.rays_hit, 50u);
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE(round);
    // Rendered here, then on a worker, which destroys it (round 0), or on
    // two workers in turn and destroyed here (rounds 1 and 2).
    isc_renderer *r = glRenderer(cam0, ISC_POLY_GL).release();
    ASSERT_TRUE(r);
    EXPECT_TRUE(sameBits(renderFrame(r, vol.get(), 24, 24, ISC_DEPTH_EYE), want0));
    Frame moved;
    std::thread([&] {
      isc_renderer_set_camera(r, &cam1);
      moved = renderFrame(r, vol.get(), 24, 24, ISC_DEPTH_EYE);
      if (round == 0) isc_renderer_destroy(r);
    }).join();
    EXPECT_TRUE(sameBits(moved, want1));
    if (round > 0) {
      Frame again;
      std::thread([&] { again = renderFrame(r, vol.get(), 24, 24, ISC_DEPTH_EYE); }).join();
      EXPECT_TRUE(sameBits(again, want1));
      isc_renderer_destroy(r);
    }
    // Another GL renderer on this thread, after the first one is gone.
    RendererPtr other = glRenderer(cam0, ISC_POLY_GL);
    ASSERT_TRUE(other);
    EXPECT_TRUE(sameBits(renderFrame(other.get(), vol.get(), 24, 24, ISC_DEPTH_EYE), want0));
  }
}

#ifdef ISC_TEST_OSMESA
TEST(ThreadRules, AGlFrameLeavesTheCallersOsmesaContextCurrent) {
  // A host drawing with its own OSMesa context on the rendering thread
  // gets it back after a frame (it was left with the library's, and with
  // none once the renderer was destroyed).
  std::vector<unsigned char> buffer(8 * 8 * 4);
  OSMesaContext host = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  ASSERT_TRUE(host);
  ASSERT_TRUE(OSMesaMakeCurrent(host, buffer.data(), GL_UNSIGNED_BYTE, 8, 8));
  const AnalyticVolume v =
      sphereField(24, 24, 24, Vec3(1, 1, 1), Vec3(11.5, 11.7, 11.2), 8.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  RendererPtr r = glRenderer(orbitCamera(lo, hi, 40, 20, 30, 1.0), ISC_POLY_GL);
  ASSERT_TRUE(r);
  for (int frame = 0; frame < 2; ++frame) {
    EXPECT_EQ(renderFrame(r.get(), vol.get(), 24, 24, ISC_DEPTH_EYE).status, ISC_OK);
    EXPECT_EQ(OSMesaGetCurrentContext(), host);
  }
  r.reset();
  EXPECT_EQ(OSMesaGetCurrentContext(), host);
  glClearColor(1, 0, 0, 1);
  glClear(GL_COLOR_BUFFER_BIT);
  glFinish();
  EXPECT_EQ(buffer[0], 255);
  EXPECT_EQ(buffer[3], 255);
  OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  OSMesaDestroyContext(host);
}
#endif

}  // namespace
