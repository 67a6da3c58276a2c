/**
 * \file test_oom.cpp
 * \brief ISC_ERROR_OUT_OF_MEMORY and ISC_ERROR_UNKNOWN, provoked.
 *
 * This executable replaces the global operator new/new[] (every form). The
 * library is a shared object, so its allocations resolve to these. Armed
 * with a countdown n, the n-th allocation from then on fails once: by
 * throwing std::bad_alloc (the library must answer ISC_ERROR_OUT_OF_MEMORY)
 * or an exception of a type not derived from std::exception (the library's
 * catch-all must answer ISC_ERROR_UNKNOWN); nothrow forms return NULL.
 * Each call is swept over n = 1, 2, ... until it no longer reaches the n-th
 * allocation, so every allocation point in it fails once. After each
 * failure the objects must be as before and usable. (malloc-only paths are
 * not covered.)
 */
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <new>
#include <string>

#include "capi_util.h"
#include "isocast.h"
#include "volumes.h"

namespace {

std::atomic<long> gCountdown{0};
std::atomic<int> gKind{1};  // 1: std::bad_alloc, 2: a foreign exception
std::atomic<long> gInjected{0};

struct ForeignException {  // deliberately not a std::exception
  int code = 42;
};

bool shouldFail() {
  if (gCountdown.load(std::memory_order_relaxed) <= 0) return false;
  if (gCountdown.fetch_sub(1) == 1) {
    gInjected.fetch_add(1);
    return true;
  }
  return false;
}

void *allocate(std::size_t n) {
  if (shouldFail()) {
    if (gKind.load() == 2) throw ForeignException{};
    throw std::bad_alloc();
  }
  void *p = std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}

void *allocateAligned(std::size_t n, std::align_val_t al) {
  if (shouldFail()) {
    if (gKind.load() == 2) throw ForeignException{};
    throw std::bad_alloc();
  }
  std::size_t a = static_cast<std::size_t>(al);
  if (a < sizeof(void *)) a = sizeof(void *);
  void *p = nullptr;
  if (posix_memalign(&p, a, n ? n : 1) != 0) throw std::bad_alloc();
  return p;
}

}  // namespace

void *operator new(std::size_t n) { return allocate(n); }
void *operator new[](std::size_t n) { return allocate(n); }
void *operator new(std::size_t n, const std::nothrow_t &) noexcept {
  if (shouldFail()) return nullptr;
  return std::malloc(n ? n : 1);
}
void *operator new[](std::size_t n, const std::nothrow_t &) noexcept {
  if (shouldFail()) return nullptr;
  return std::malloc(n ? n : 1);
}
void *operator new(std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void *operator new[](std::size_t n, std::align_val_t a) { return allocateAligned(n, a); }
void *operator new(std::size_t n, std::align_val_t a, const std::nothrow_t &) noexcept {
  try {
    return allocateAligned(n, a);
  } catch (...) {
    return nullptr;
  }
}
void *operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t &) noexcept {
  try {
    return allocateAligned(n, a);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void *p) noexcept { std::free(p); }
void operator delete[](void *p) noexcept { std::free(p); }
void operator delete(void *p, std::size_t) noexcept { std::free(p); }
void operator delete[](void *p, std::size_t) noexcept { std::free(p); }
void operator delete(void *p, const std::nothrow_t &) noexcept { std::free(p); }
void operator delete[](void *p, const std::nothrow_t &) noexcept { std::free(p); }
void operator delete(void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void *p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void *p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void *p, std::align_val_t, const std::nothrow_t &) noexcept { std::free(p); }
void operator delete[](void *p, std::align_val_t, const std::nothrow_t &) noexcept { std::free(p); }

using namespace isct;

namespace {

struct Armed {
  Armed(long n, int kind) {
    gInjected = 0;
    gKind = kind;
    gCountdown = n;
  }
  ~Armed() { gCountdown = 0; }
};

struct SweepResult {
  int reported = 0;   // failures mapped to a status
  int absorbed = 0;   // the call succeeded although an allocation failed
  long allocations = 0;
};

// Runs call(n) for n = 1, 2, ...: call arms the n-th allocation, makes the
// library call and returns its status; check(n, st) then verifies the state
// (unarmed). Stops when the call did not reach the n-th allocation.
SweepResult sweep(const std::string &what, int kind, isc_status expected,
                  const std::function<isc_status(long)> &call,
                  const std::function<void(long, isc_status)> &check) {
  SweepResult r;
  for (long n = 1; n <= 5000; ++n) {
    isc_status st = call(n);
    bool injected = gInjected.load() > 0;
    gInjected = 0;
    if (!injected) {
      EXPECT_EQ(st, ISC_OK) << what << ": fails with no allocation failure";
      r.allocations = n - 1;
      break;
    }
    if (st == ISC_OK) {
      ++r.absorbed;
    } else {
      ++r.reported;
      EXPECT_EQ(st, expected) << what << " with allocation #" << n << " failing ("
                              << (kind == 1 ? "std::bad_alloc" : "a foreign exception") << ")";
    }
    check(n, st);
    if (::testing::Test::HasFatalFailure()) break;
  }
  std::printf("[oom] %s, %s: %ld allocations, %d failures reported, %d absorbed\n", what.c_str(),
              kind == 1 ? "bad_alloc" : "foreign exception", r.allocations, r.reported, r.absorbed);
  return r;
}

::testing::AssertionResult goodMessage(const char *m, int kind) {
  if (!m || !*m) return ::testing::AssertionFailure() << "empty message";
  std::string s(m);
  for (char &c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (kind == 1 && s.find("memory") == std::string::npos && s.find("alloc") == std::string::npos)
    return ::testing::AssertionFailure() << "message \"" << m << "\" does not say memory ran out";
  return ::testing::AssertionSuccess();
}

AnalyticVolume &sphere() {
  static AnalyticVolume s = sphereField(20, 18, 16, {1, 1, 1}, {9.4, 8.6, 7.5}, 6.5);
  return s;
}

// A sphere of radius 28 in 64^3 voxels, whose macrocell faces outgrow
// sphere()'s.
const AnalyticVolume &bigSphere() {
  static const AnalyticVolume s = sphereField(64, 64, 64, {1, 1, 1}, {31.5, 31.5, 31.5}, 28.0);
  return s;
}

isc_volume_desc floatDesc(const AnalyticVolume &v, uint32_t flags) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_FLOAT32;
  d.data = v.data.data();
  d.data_bytes = v.data.size() * 4;
  for (int k = 0; k < 3; ++k) d.dims[k] = uint64_t(v.dims[k]);
  d.flags = flags;
  return d;
}

isc_volume_desc sphereDesc(uint32_t flags) { return floatDesc(sphere(), flags); }

void setupRenderer(isc_renderer *r) {
  Vec3 lo, hi;
  sphere().worldBounds(&lo, &hi);
  isc_camera cam = orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0);
  ASSERT_EQ(isc_renderer_set_camera(r, &cam), ISC_OK);
  ASSERT_EQ(setSurface(r, 0.0), ISC_OK);
}

class Oom : public ::testing::TestWithParam<int> {};

TEST_P(Oom, VolumeCreateCopy) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  for (uint32_t flags : {uint32_t(ISC_VOLUME_COPY), uint32_t(ISC_VOLUME_COPY | ISC_VOLUME_PREBUILD)}) {
    isc_volume_desc d = sphereDesc(flags);
    SweepResult r = sweep(std::string("isc_volume_create(COPY") + (flags & ISC_VOLUME_PREBUILD ? "|PREBUILD)" : ")"),
                          kind, expected,
                          [&](long n) {
                            isc_volume *v;
                            {
                              Armed a(n, kind);
                              v = isc_volume_create(&d);
                            }
                            isc_status st = v ? ISC_OK : isc_last_status();
                            if (!v) {
                              EXPECT_TRUE(goodMessage(isc_last_error_message(), kind));
                            }
                            isc_volume_destroy(v);
                            return st;
                          },
                          [](long, isc_status) {});
    EXPECT_GT(r.reported, 0) << "no allocation failure in isc_volume_create was reported";
  }
}

TEST_P(Oom, RendererCreate) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  SweepResult r = sweep("isc_renderer_create(64, 48)", kind, expected,
                        [&](long n) {
                          isc_renderer *ren;
                          {
                            Armed a(n, kind);
                            ren = isc_renderer_create(64, 48);
                          }
                          isc_status st = ren ? ISC_OK : isc_last_status();
                          if (!ren) {
                            EXPECT_TRUE(goodMessage(isc_last_error_message(), kind));
                          }
                          isc_renderer_destroy(ren);
                          return st;
                        },
                        [](long, isc_status) {});
  EXPECT_GT(r.reported, 0);
}

TEST_P(Oom, SetViewportKeepsTheOldViewport) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const isc_volume_desc desc0 = sphereDesc(0);
  VolumePtr vol(isc_volume_create(&desc0));
  ASSERT_TRUE(vol);
  RendererPtr ren(isc_renderer_create(32, 24));
  ASSERT_TRUE(ren);
  ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  Frame before = renderFrame(ren.get(), vol.get(), 32, 24);
  ASSERT_EQ(before.status, ISC_OK);
  SweepResult r = sweep("isc_renderer_set_viewport(300, 200)", kind, expected,
                        [&](long n) {
                          Armed a(n, kind);
                          return isc_renderer_set_viewport(ren.get(), 300, 200);
                        },
                        [&](long n, isc_status st) {
                          if (st != ISC_OK) {
                            EXPECT_TRUE(goodMessage(isc_renderer_error_message(ren.get()), kind));
                            Frame f = renderFrame(ren.get(), vol.get(), 32, 24);
                            ASSERT_EQ(f.status, ISC_OK) << "after failure #" << n << ": " << f.message;
                            EXPECT_EQ(f.stats.rays_cast + f.stats.rays_ruled_out, 32u * 24u)
                                << "the viewport changed although set_viewport failed (#" << n << ")";
                            EXPECT_EQ(f.rgba, before.rgba) << "after failure #" << n;
                          } else {
                            ASSERT_EQ(isc_renderer_set_viewport(ren.get(), 32, 24), ISC_OK);
                          }
                        });
  // This version keeps no per-frame buffers, so set_viewport may allocate
  // nothing; when it does, every failure must have been reported above.
  std::printf("[oom] set_viewport: %ld allocations, %d failures reported\n", r.allocations,
              r.reported);
}

TEST_P(Oom, SetThreadsKeepsTheOldCount) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const isc_volume_desc desc0 = sphereDesc(0);
  VolumePtr vol(isc_volume_create(&desc0));
  ASSERT_TRUE(vol);
  // The default method, and isbs, whose polygon pass keeps a depth buffer
  // per thread (a failure kept them grown for the new count).
  for (int method : {int(ISC_METHOD_MINMAX), int(ISC_METHOD_ISBS)}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr ren(isc_renderer_create(32, 24));
    ASSERT_TRUE(ren);
    ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, method), ISC_OK);
    // From 2 threads to 3: a failure must leave the pool's threads, not only
    // the value get_int reports (the pool used to stop its workers first).
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, 2), ISC_OK);
    Frame before = renderFrame(ren.get(), vol.get(), 32, 24);
    ASSERT_EQ(before.status, ISC_OK);
    ASSERT_EQ(before.stats.threads, 2u);
    uint64_t held = 0;
    SweepResult r = sweep("isc_renderer_set_int(THREADS, 3)", kind, expected,
                          [&](long n) {
                            held = isc_renderer_memory_bytes(ren.get());
                            Armed a(n, kind);
                            return isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, 3);
                          },
                          [&](long n, isc_status st) {
                            int32_t t = -1;
                            ASSERT_EQ(isc_renderer_get_int(ren.get(), ISC_PARAM_THREADS, &t), ISC_OK);
                            if (st != ISC_OK) {
                              // 256: the handle's copy of the error message.
                              EXPECT_LE(isc_renderer_memory_bytes(ren.get()), held + 256)
                                  << "a failed set_int must keep no new buffers (#" << n << ")";
                            }
                            Frame f = renderFrame(ren.get(), vol.get(), 32, 24);
                            ASSERT_EQ(f.status, ISC_OK) << f.message;
                            if (st != ISC_OK) {
                              EXPECT_EQ(t, 2) << "a failed set_int must keep the old value (#" << n << ")";
                              EXPECT_EQ(f.stats.threads, 2u) << "and the old threads (#" << n << ")";
                              EXPECT_EQ(f.rgba, before.rgba);
                            } else {
                              EXPECT_EQ(t, 3);
                              EXPECT_EQ(f.stats.threads, 3u);
                            }
                            ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, 2), ISC_OK);
                          });
    // Starting threads may allocate with malloc only; then nothing is reported.
    std::printf("[oom] set_int(THREADS): %d failures reported\n", r.reported);
  }
}

// The first frame builds the min-max map lazily (and may size per-frame
// scratch): every allocation in it may fail, and no pixel is then written.
void renderSweep(int kind, int threads, int method, int brick = ISC_BRICK_AUTO) {
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const uint32_t w = 32, h = 24;
  std::string what = std::string("first render, ") + methodName(method) + ", threads " + std::to_string(threads) +
                     (brick == ISC_BRICK_ON ? ", bricked" : "");
  VolumePtr vol;
  RendererPtr ren;
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  isc_frame_buffers fb;
  auto fresh = [&]() {
    // A new volume and renderer each time, so the render is a first frame.
    ren.reset();
    const isc_volume_desc desc0 = sphereDesc(0);
    vol.reset(isc_volume_create(&desc0));
    ASSERT_TRUE(vol);
    ren.reset(isc_renderer_create(w, h));
    ASSERT_TRUE(ren);
    ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, threads), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, method), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_BRICK, brick), ISC_OK);
    rgba.assign(size_t(w) * h * 4, 0xA5);
    depth.assign(size_t(w) * h, -777.0f);
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = w * 4;
    fb.depth = depth.data();
    fb.depth_pitch = w * 4;
    fb.depth_mode = ISC_DEPTH_EYE;
  };
  SweepResult r = sweep(what, kind, expected,
                        [&](long n) {
                          fresh();
                          if (::testing::Test::HasFatalFailure()) return ISC_OK;
                          Armed a(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          if (st == ISC_OK) return;
                          EXPECT_TRUE(goodMessage(isc_renderer_error_message(ren.get()), kind));
                          bool untouched =
                              std::all_of(rgba.begin(), rgba.end(), [](uint8_t b) { return b == 0xA5; }) &&
                              std::all_of(depth.begin(), depth.end(), [](float d) { return d == -777.0f; });
                          EXPECT_TRUE(untouched) << "a failed render (#" << n << ") wrote pixels";
                          // The same objects render fine afterwards.
                          Frame f = renderFrame(ren.get(), vol.get(), w, h);
                          EXPECT_EQ(f.status, ISC_OK) << "render after failure #" << n << ": " << f.message;
                          int hits = 0;
                          for (float d : f.depth) hits += std::isfinite(d);
                          EXPECT_GT(hits, 10) << "after failure #" << n;
                        });
  if (method == ISC_METHOD_MINMAX || brick == ISC_BRICK_ON) {
    EXPECT_GT(r.reported, 0) << "building the min-max map must allocate, and its failure be reported";
  }
}

TEST_P(Oom, FirstRenderMinmaxOneThread) { renderSweep(GetParam(), 1, ISC_METHOD_MINMAX); }
TEST_P(Oom, FirstRenderBruteOneThread) { renderSweep(GetParam(), 1, ISC_METHOD_BRUTE); }
TEST_P(Oom, FirstRenderMinmaxTwoThreads) { renderSweep(GetParam(), 2, ISC_METHOD_MINMAX); }
// The bricked copy is built on the first bricked frame.
TEST_P(Oom, FirstRenderBrickedBruteOneThread) {
  renderSweep(GetParam(), 1, ISC_METHOD_BRUTE, ISC_BRICK_ON);
}
TEST_P(Oom, FirstRenderBrickedMinmaxTwoThreads) {
  renderSweep(GetParam(), 2, ISC_METHOD_MINMAX, ISC_BRICK_ON);
}

// Output buffers made before a call is armed, so only the library's own
// allocations can fail.
struct Buffers {
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  isc_frame_buffers fb;
  Buffers(uint32_t w, uint32_t h, const float *host = nullptr)
      : rgba(size_t(w) * h * 4), depth(size_t(w) * h) {
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = w * 4;
    fb.depth = depth.data();
    fb.depth_pitch = w * 4;
    fb.host_depth = host;
    fb.host_depth_pitch = host ? w * 4 : 0;
  }
};

// PARC keeps its macrocells' faces per isovalue: a render for another
// isovalue that fails while it rebuilds them must not leave a half-written
// set for the first isovalue's next frame (found by review: 44 of its
// pixels were lost).
TEST_P(Oom, FailedParcRenderKeepsTheOtherIsovaluesFaces) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const uint32_t w = 48, h = 40;
  // A sphere of radius 8 first (iso 20), then one of 28 (iso 0), whose
  // macrocell faces outgrow the buffer the first one's fitted in.
  const AnalyticVolume &big = bigSphere();
  const isc_volume_desc d = floatDesc(big, 0);
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol);
  RendererPtr ren(isc_renderer_create(w, h));
  ASSERT_TRUE(ren);
  Vec3 lo, hi;
  big.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0);
  ASSERT_EQ(isc_renderer_set_camera(ren.get(), &cam), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, ISC_METHOD_PARC), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_PARC_CELL, 2), ISC_OK);
  ASSERT_EQ(setSurface(ren.get(), 20.0), ISC_OK);
  const Frame a = renderFrame(ren.get(), vol.get(), w, h);
  ASSERT_EQ(a.status, ISC_OK) << a.message;
  ASSERT_GT(a.stats.rays_hit, 10u);
  SweepResult r = sweep("PARC render of another isovalue", kind, expected,
                        [&](long n) {
                          EXPECT_EQ(setSurface(ren.get(), 0.0), ISC_OK);
                          Buffers b(w, h);
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &b.fb, nullptr);
                        },
                        [&](long n, isc_status) {
                          ASSERT_EQ(setSurface(ren.get(), 20.0), ISC_OK);
                          const Frame f = renderFrame(ren.get(), vol.get(), w, h);
                          ASSERT_EQ(f.status, ISC_OK) << f.message;
                          EXPECT_EQ(f.rgba, a.rgba) << "after allocation #" << n << " failed";
                        });
  EXPECT_GT(r.reported, 0) << "the faces of the new isovalue must allocate";
}

TEST_P(Oom, FailedSetIsosurfacesKeepsTheSurfaces) {
  // set_isosurfaces failing for memory changes nothing: the surfaces were
  // replaced before the sorted copy's allocation failed, so the next frame
  // showed the new ones (and isbs reused the old ones' saved frame).
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const isc_volume_desc d = sphereDesc(ISC_VOLUME_PREBUILD);
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol);
  for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_ISBS}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr ren(isc_renderer_create(32, 32));
    ASSERT_TRUE(ren);
    ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
    ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, method), ISC_OK);
    const Frame want = renderFrame(ren.get(), vol.get(), 32, 32);
    ASSERT_EQ(want.status, ISC_OK) << want.message;
    const isc_isosurface others[3] = {{3.0f, {1, 0, 0, 1}}, {-2.0f, {0, 1, 0, 1}}, {1.0f, {0, 0, 1, 1}}};
    SweepResult r = sweep("set_isosurfaces", kind, expected,
                          [&](long n) {
                            Armed armed(n, kind);
                            return isc_renderer_set_isosurfaces(ren.get(), others, 3);
                          },
                          [&](long n, isc_status st) {
                            if (st == ISC_OK) {
                              ASSERT_EQ(setSurface(ren.get(), 0.0), ISC_OK);
                            }
                            const Frame f = renderFrame(ren.get(), vol.get(), 32, 32);
                            ASSERT_EQ(f.status, ISC_OK) << f.message;
                            EXPECT_EQ(f.rgba, want.rgba) << "after allocation #" << n << " failed";
                          });
    EXPECT_GT(r.reported, 0) << "set_isosurfaces must allocate";
  }
}

TEST_P(Oom, FailedParcFrameOfAnotherVolumeKeepsTheCache) {
  // A PARC frame of another volume that fails for memory keeps the
  // macrocells and faces of the volume before: they were replaced first,
  // so frames of the old volume built them again (and held the new one's).
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const isc_volume_desc da = sphereDesc(0);
  VolumePtr a(isc_volume_create(&da));
  ASSERT_TRUE(a);
  const isc_volume_desc db = floatDesc(bigSphere(), 0);
  VolumePtr b(isc_volume_create(&db));
  ASSERT_TRUE(b);
  RendererPtr ren(isc_renderer_create(32, 32));
  ASSERT_TRUE(ren);
  ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, ISC_METHOD_PARC), ISC_OK);
  const Frame want = renderFrame(ren.get(), a.get(), 32, 32);
  ASSERT_EQ(want.status, ISC_OK) << want.message;
  const uint64_t held = isc_renderer_memory_bytes(ren.get());
  SweepResult r = sweep("PARC frame of another volume", kind, expected,
                        [&](long n) {
                          Buffers buf(32, 32);
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), b.get(), &buf.fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          if (st == ISC_OK) return;
                          // 256: the handle's copy of the error message.
                          EXPECT_LE(isc_renderer_memory_bytes(ren.get()), held + 256)
                              << "after allocation #" << n << " failed";
                          EXPECT_GE(isc_renderer_memory_bytes(ren.get()), held)
                              << "after allocation #" << n << " failed";
                          const Frame f = renderFrame(ren.get(), a.get(), 32, 32);
                          ASSERT_EQ(f.status, ISC_OK) << f.message;
                          EXPECT_EQ(f.rgba, want.rgba);
                        });
  EXPECT_GT(r.reported, 0) << "the other volume's macrocells must allocate";
}

TEST_P(Oom, FailedFirstFrameOfALargerViewportKeepsNoBuffers) {
  // The first isbs frame of a larger viewport sizes a dozen per-pixel
  // buffers; one failing keeps none of the others grown (at 8192 x 8192 a
  // failed frame kept 2.7 GB, and later smaller frames failed too), and
  // the saved frame of the viewport before survives.
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const isc_volume_desc desc0 = sphereDesc(ISC_VOLUME_PREBUILD);
  VolumePtr vol(isc_volume_create(&desc0));
  ASSERT_TRUE(vol);
  RendererPtr ren(isc_renderer_create(32, 24));
  ASSERT_TRUE(ren);
  ASSERT_NO_FATAL_FAILURE(setupRenderer(ren.get()));
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS), ISC_OK);
  ASSERT_EQ(renderFrame(ren.get(), vol.get(), 32, 24).status, ISC_OK);
  uint64_t held = 0;  // after set_viewport, which sizes its own per-row state
  SweepResult r = sweep("first isbs frame at 160 x 120", kind, expected,
                        [&](long n) {
                          EXPECT_EQ(isc_renderer_set_viewport(ren.get(), 160, 120), ISC_OK);
                          held = isc_renderer_memory_bytes(ren.get());
                          Buffers b(160, 120);
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &b.fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          if (st != ISC_OK) {
                            // 256: the handle's copy of the error message.
                            EXPECT_LE(isc_renderer_memory_bytes(ren.get()), held + 256)
                                << "after allocation #" << n << " failed";
                            // Nor is anything it held given back: buffers
                            // reserved ahead (the block grid) were shrunk to
                            // their size, so the next frame grew them again.
                            EXPECT_GE(isc_renderer_memory_bytes(ren.get()), held)
                                << "after allocation #" << n << " failed";
                          }
                          ASSERT_EQ(isc_renderer_set_viewport(ren.get(), 32, 24), ISC_OK);
                          const Frame f = renderFrame(ren.get(), vol.get(), 32, 24);
                          ASSERT_EQ(f.status, ISC_OK) << f.message;
                        });
  EXPECT_GT(r.reported, 0) << "the larger viewport's buffers must allocate";
}

TEST_P(Oom, FailedParcRenderKeepsTheSavedFrame) {
  // A PARC frame that fails between two isbs frames keeps the saved frame
  // (it was dropped before PARC built its faces, so the next isbs frame was
  // a full one).
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const uint32_t w = 32, h = 28;
  const isc_volume_desc d = sphereDesc(0);
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol);
  RendererPtr ren(isc_renderer_create(w, h));
  ASSERT_TRUE(ren);
  Vec3 lo, hi;
  sphere().worldBounds(&lo, &hi);
  const isc_camera cams[2] = {orbitCamera(lo, hi, 30, 20, 30, 1.0),
                              orbitCamera(lo, hi, 33, 22, 30, 1.0)};
  ASSERT_EQ(setSurface(ren.get(), 0.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS), ISC_OK);
  ASSERT_EQ(isc_renderer_set_camera(ren.get(), &cams[0]), ISC_OK);
  ASSERT_EQ(renderFrame(ren.get(), vol.get(), w, h).status, ISC_OK);
  SweepResult r = sweep("PARC render between isbs frames", kind, expected,
                        [&](long n) {
                          EXPECT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD,
                                                         ISC_METHOD_PARC),
                                    ISC_OK);
                          Buffers b(w, h);
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &b.fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          ASSERT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD,
                                                         ISC_METHOD_ISBS),
                                    ISC_OK);
                          ASSERT_EQ(isc_renderer_set_camera(ren.get(), &cams[n % 2]), ISC_OK);
                          const Frame f = renderFrame(ren.get(), vol.get(), w, h);
                          ASSERT_EQ(f.status, ISC_OK) << f.message;
                          if (st != ISC_OK) {
                            EXPECT_EQ(f.stats.full_frame, 0u)
                                << "after allocation #" << n << " failed";
                          }
                        });
  EXPECT_GT(r.reported, 0) << "PARC's first frame must allocate";
}

TEST_P(Oom, FailedFrameOfASmallerViewportKeepsTheSavedFrame) {
  // A failed isbs frame at a smaller viewport keeps the saved frame of the
  // larger one: back at that size the next frame starts from it, as if the
  // failure had not happened. The frame shrank the saved buffers to its
  // size before failing, so the kept frame lost its tail and the next one
  // cast far more rays (a review's program: 941 against 484).
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const uint32_t w = 40, h = 36;
  const isc_volume_desc d = sphereDesc(0);
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  sphere().worldBounds(&lo, &hi);
  const isc_camera cams[2] = {orbitCamera(lo, hi, 30, 20, 30, double(w) / h),
                              orbitCamera(lo, hi, 33, 22, 30, double(w) / h)};
  const double plane[4] = {1, 0.2, 0, -9};  // levels are saved too
  auto isbs = [&]() {
    RendererPtr r(isc_renderer_create(w, h));
    EXPECT_TRUE(r);
    EXPECT_EQ(setSurface(r.get(), 0.0), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, ISC_POLY_CPU), ISC_OK);
    EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
    EXPECT_EQ(isc_renderer_set_camera(r.get(), &cams[0]), ISC_OK);
    EXPECT_EQ(renderFrame(r.get(), vol.get(), w, h).status, ISC_OK);
    EXPECT_EQ(isc_renderer_set_camera(r.get(), &cams[1]), ISC_OK);
    return r;
  };
  RendererPtr ref = isbs();
  const Frame want = renderFrame(ref.get(), vol.get(), w, h);
  ASSERT_EQ(want.status, ISC_OK) << want.message;
  ASSERT_EQ(want.stats.full_frame, 0u);
  RendererPtr ren;
  SweepResult r = sweep("isbs frame at a smaller viewport", kind, expected,
                        [&](long n) {
                          ren = isbs();
                          EXPECT_EQ(isc_renderer_set_viewport(ren.get(), w / 2, h / 2), ISC_OK);
                          Buffers b(w / 2, h / 2);
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &b.fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          if (st == ISC_OK) return;
                          ASSERT_EQ(isc_renderer_set_viewport(ren.get(), w, h), ISC_OK);
                          const Frame f = renderFrame(ren.get(), vol.get(), w, h);
                          ASSERT_EQ(f.status, ISC_OK) << f.message;
                          EXPECT_EQ(f.stats.full_frame, 0u) << "after allocation #" << n << " failed";
                          EXPECT_EQ(f.stats.rays_cast, want.stats.rays_cast)
                              << "after allocation #" << n << " failed";
                          EXPECT_EQ(f.rgba, want.rgba);
                        });
  EXPECT_GT(r.reported, 0) << "the smaller viewport's first frame must allocate";
}

TEST_P(Oom, FailedRenderKeepsTheHostDepthPickUses) {
  const int kind = GetParam();
  const isc_status expected = kind == 1 ? ISC_ERROR_OUT_OF_MEMORY : ISC_ERROR_UNKNOWN;
  const uint32_t w = 32, h = 24;
  const isc_volume_desc desc0 = sphereDesc(0);
  VolumePtr vol(isc_volume_create(&desc0));
  ASSERT_TRUE(vol);
  auto pickHits = [&](isc_renderer *r) {
    isc_pick_result p;
    isc_pick_result_init(&p);
    EXPECT_EQ(isc_renderer_pick(r, vol.get(), w / 2, h / 2, &p), ISC_OK);
    return p.hit != 0;
  };
  const std::vector<float> hides(size_t(w) * h, 0.0f), none(size_t(w) * h, NAN);  // window z
  RendererPtr ren;
  SweepResult r = sweep("a first ISBS render with a host depth", kind, expected,
                        [&](long n) {
                          ren.reset(isc_renderer_create(w, h));
                          EXPECT_TRUE(ren);
                          setupRenderer(ren.get());
                          const Frame f = renderFrameWithHost(ren.get(), vol.get(), w, h, hides,
                                                              ISC_DEPTH_WINDOW_Z);
                          EXPECT_EQ(f.status, ISC_OK) << f.message;
                          EXPECT_FALSE(pickHits(ren.get())) << "the host's geometry hides the volume";
                          EXPECT_EQ(isc_renderer_set_int(ren.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS),
                                    ISC_OK);
                          Buffers b(w, h, none.data());
                          Armed armed(n, kind);
                          return isc_renderer_render(ren.get(), vol.get(), &b.fb, nullptr);
                        },
                        [&](long n, isc_status st) {
                          EXPECT_EQ(pickHits(ren.get()), st == ISC_OK) << "after allocation #" << n;
                        });
  EXPECT_GT(r.reported, 0);
}

// A NULL handle is refused without memory: its message needs none.
TEST(OomNull, NullHandlesAreRefusedWithoutMemory) {
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  {
    Armed armed(1, 1);
    EXPECT_EQ(isc_renderer_set_int(nullptr, ISC_PARAM_THREADS, 1), ISC_ERROR_INVALID_ARGUMENT);
  }
  {
    Armed armed(1, 1);
    EXPECT_EQ(isc_renderer_render(nullptr, nullptr, &fb, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  }
  double lo = 0, hi = 0;
  {
    Armed armed(1, 1);
    EXPECT_EQ(isc_volume_value_range(nullptr, &lo, &hi), ISC_ERROR_INVALID_ARGUMENT);
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, Oom, ::testing::Values(1, 2),
                         [](const ::testing::TestParamInfo<int> &i) {
                           return std::string(i.param == 1 ? "BadAllocGivesOutOfMemory"
                                                           : "ForeignExceptionGivesUnknown");
                         });

}  // namespace
