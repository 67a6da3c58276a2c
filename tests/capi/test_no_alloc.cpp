/**
 * \file test_no_alloc.cpp
 * \brief After the first frame of a viewport, a render performs no heap
 *        allocation ("a render call allocates nothing").
 *
 * This executable counts every allocation made while armed, on any thread:
 * all forms of the global operator new (which interpose on the shared
 * library's), and malloc/calloc/realloc/aligned allocations (wrappers over
 * glibc's __libc_* entry points, so they also see the library's and
 * libstdc++'s direct malloc calls). Not in sanitizer builds, whose runtimes
 * own malloc: there only operator new is counted.
 *
 * Only the render calls are armed: setters (camera, method, intersect
 * mode, threads, isovalue) run unarmed between frames, as a host would call
 * them. The min-max map is prebuilt (ISC_VOLUME_PREBUILD) or built by the
 * first frame, since building it "on first use" is documented to happen in
 * a render.
 */
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

#include "capi_util.h"
#include "isocast.h"
#include "volumes.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define ISC_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define ISC_COUNT_MALLOC 0
#endif
#endif
#ifndef ISC_COUNT_MALLOC
#if defined(__GLIBC__)
#define ISC_COUNT_MALLOC 1
#else
#define ISC_COUNT_MALLOC 0
#endif
#endif

namespace {
std::atomic<bool> gArmed{false};
std::atomic<long> gCount{0};
inline void note() {
  if (gArmed.load(std::memory_order_relaxed)) gCount.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if ISC_COUNT_MALLOC
extern "C" {
void *__libc_malloc(size_t);
void *__libc_calloc(size_t, size_t);
void *__libc_realloc(void *, size_t);
void __libc_free(void *);
void *__libc_memalign(size_t, size_t);

void *malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void *calloc(size_t a, size_t b) {
  note();
  return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
void free(void *p) { __libc_free(p); }
void *memalign(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
void *aligned_alloc(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void **out, size_t a, size_t n) {
  note();
  if (a < sizeof(void *) || (a & (a - 1)) != 0) return 22;  // EINVAL
  void *p = __libc_memalign(a, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
// operator new goes through the counted malloc above.
#define ISC_RAW_MALLOC(n) __libc_malloc(n)
#define ISC_RAW_MEMALIGN(a, n) __libc_memalign(a, n)
#define ISC_RAW_FREE(p) __libc_free(p)
#else
#define ISC_RAW_MALLOC(n) std::malloc(n)
#define ISC_RAW_MEMALIGN(a, n) std::aligned_alloc(a, ((n) + (a)-1) / (a) * (a))
#define ISC_RAW_FREE(p) std::free(p)
#endif

namespace {
void *countedNew(std::size_t n) {
  note();
  void *p = ISC_RAW_MALLOC(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
void *countedNewAligned(std::size_t n, std::align_val_t al) {
  note();
  std::size_t a = static_cast<std::size_t>(al);
  if (a < sizeof(void *)) a = sizeof(void *);
  void *p = ISC_RAW_MEMALIGN(a, n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void *operator new(std::size_t n) { return countedNew(n); }
void *operator new[](std::size_t n) { return countedNew(n); }
void *operator new(std::size_t n, const std::nothrow_t &) noexcept {
  note();
  return ISC_RAW_MALLOC(n ? n : 1);
}
void *operator new[](std::size_t n, const std::nothrow_t &) noexcept {
  note();
  return ISC_RAW_MALLOC(n ? n : 1);
}
void *operator new(std::size_t n, std::align_val_t a) { return countedNewAligned(n, a); }
void *operator new[](std::size_t n, std::align_val_t a) { return countedNewAligned(n, a); }
void *operator new(std::size_t n, std::align_val_t a, const std::nothrow_t &) noexcept {
  note();
  std::size_t al = static_cast<std::size_t>(a) < sizeof(void *) ? sizeof(void *) : static_cast<std::size_t>(a);
  return ISC_RAW_MEMALIGN(al, n ? n : 1);
}
void *operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t &t) noexcept {
  return operator new(n, a, t);
}
void operator delete(void *p) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p) noexcept { ISC_RAW_FREE(p); }
void operator delete(void *p, std::size_t) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p, std::size_t) noexcept { ISC_RAW_FREE(p); }
void operator delete(void *p, const std::nothrow_t &) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p, const std::nothrow_t &) noexcept { ISC_RAW_FREE(p); }
void operator delete(void *p, std::align_val_t) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p, std::align_val_t) noexcept { ISC_RAW_FREE(p); }
void operator delete(void *p, std::size_t, std::align_val_t) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p, std::size_t, std::align_val_t) noexcept { ISC_RAW_FREE(p); }
void operator delete(void *p, std::align_val_t, const std::nothrow_t &) noexcept { ISC_RAW_FREE(p); }
void operator delete[](void *p, std::align_val_t, const std::nothrow_t &) noexcept { ISC_RAW_FREE(p); }

using namespace isct;

namespace {

constexpr uint32_t kW = 64, kH = 48;

// Buffers allocated once, outside the armed region.
struct Outputs {
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  isc_frame_buffers fb;
  isc_frame_stats stats;
  Outputs(uint32_t w, uint32_t h) : rgba(size_t(w) * h * 4), depth(size_t(w) * h) {
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = size_t(w) * 4;
    fb.depth = depth.data();
    fb.depth_pitch = size_t(w) * 4;
    fb.depth_mode = ISC_DEPTH_EYE;
    isc_frame_stats_init(&stats);
  }
  int hits() const {
    int n = 0;
    for (float d : depth) n += std::isfinite(d);
    return n;
  }
};

// One armed render: returns the allocations it made.
long armedRender(isc_renderer *r, const isc_volume *v, Outputs *o, isc_status *st) {
  gCount = 0;
  gArmed = true;
  *st = isc_renderer_render(r, v, &o->fb, &o->stats);
  gArmed = false;
  return gCount.load();
}

TEST(NoAlloc, CounterSeesTheAllocationsItShould) {
  gCount = 0;
  gArmed = true;
  int *p = new int(3);
  std::vector<double> *vec = new std::vector<double>(100);
  gArmed = false;
  long n = gCount.load();
  delete vec;
  delete p;
  EXPECT_GE(n, 3) << "the counting operator new is not in effect";
#if ISC_COUNT_MALLOC
  gCount = 0;
  gArmed = true;
  void *m = std::malloc(64);
  gArmed = false;
  std::free(m);
  EXPECT_EQ(gCount.load(), 1) << "the counting malloc is not in effect";
#endif
  // ... and in the library: creating a renderer allocates.
  gCount = 0;
  gArmed = true;
  isc_renderer *r = isc_renderer_create(16, 16);
  gArmed = false;
  isc_renderer_destroy(r);
  EXPECT_GT(gCount.load(), 0) << "the library's allocations are not seen";
}

struct Scene {
  AnalyticVolume ml = marschnerLobb(48);
  VolumePtr vol;
  RendererPtr r;
  std::vector<isc_camera> cams;
  void init(uint32_t volFlags, int threads) {
    vol = makeVolume(ml, volFlags);
    ASSERT_TRUE(vol) << isc_last_error_message();
    r.reset(isc_renderer_create(kW, kH));
    ASSERT_TRUE(r);
    Vec3 lo, hi;
    ml.worldBounds(&lo, &hi);
    cams = {orbitCamera(lo, hi, 30, 20, 30, double(kW) / kH, 3.0),
            orbitCamera(lo, hi, 75, -10, 40, double(kW) / kH, 2.0),
            orbitCamera(lo, hi, 160, 50, 0, double(kW) / kH, 3.0)};
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &cams[0]), ISC_OK);
    ASSERT_EQ(setSurface(r.get(), ml.iso), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, threads), ISC_OK);
  }
};

TEST(NoAlloc, RendersAfterTheFirstFrameAllocateNothing) {
  Scene s;
  ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, 1));
  Outputs out(kW, kH);
  isc_status st;
  long first = armedRender(s.r.get(), s.vol.get(), &out, &st);
  ASSERT_EQ(st, ISC_OK);
  std::printf("[no-alloc] first frame: %ld allocations (allowed)\n", first);

  const int methods[] = {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE};
  const int modes[] = {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT, ISC_INTERSECT_EXACT};
  const float isos[] = {0.5f, 0.3f, 0.62f};
  int frames = 0, bad = 0;
  for (int threads : {1, 2}) {
    ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_THREADS, threads), ISC_OK);
    for (int method : methods)
      for (int mode : modes)
        for (size_t c = 0; c < s.cams.size(); ++c) {
          ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
          ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_INTERSECT, mode), ISC_OK);
          ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &s.cams[c]), ISC_OK);
          ASSERT_EQ(setSurface(s.r.get(), isos[(frames / 3) % 3]), ISC_OK);
          out.fb.depth_mode = (frames & 1) ? ISC_DEPTH_WINDOW_Z : ISC_DEPTH_EYE;
          out.fb.flags = (frames & 2) ? ISC_FRAME_BOTTOM_UP : 0;
          long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
          ++frames;
          ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
          if (n != 0) {
            ++bad;
            ADD_FAILURE() << n << " heap allocation(s) in a render after the first frame: threads "
                          << threads << ", " << methodName(method) << ", " << intersectName(mode)
                          << ", camera " << c << ", iso " << isos[(frames - 1) / 3 % 3];
          }
        }
  }
  std::printf("[no-alloc] %d later frames, %d allocated\n", frames, bad);
  // A frame with the same settings twice in a row, and with NULL stats.
  long n1 = armedRender(s.r.get(), s.vol.get(), &out, &st);
  gArmed = true;
  gCount = 0;
  st = isc_renderer_render(s.r.get(), s.vol.get(), &out.fb, nullptr);
  gArmed = false;
  EXPECT_EQ(n1, 0);
  EXPECT_EQ(gCount.load(), 0);
}

// The polygon methods (CPU backend): their first frame of a viewport
// allocates their buffers (and, for PARC, its macrocells and faces of the
// isovalue); turning frames with the bounding surface then allocate nothing.
TEST(NoAlloc, SeveralSurfacesClippingAndHostDepthAfterTheFirstFrame) {
  // Issue 4's state: three surfaces, two clip planes, a clip box (each
  // mode), caps and the host's depth; every method. The first frame of a
  // method may allocate (the host depth's copy for pick, the saved frames);
  // later ones, with the state changing between them, must not.
  Scene s;
  ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, 1));
  Outputs out(kW, kH);
  std::vector<float> host(size_t(kW) * kH, 1e9f);
  for (size_t i = 0; i < host.size(); i += 3) host[i] = 0.6f;  // window z
  out.fb.host_depth = host.data();
  out.fb.host_depth_pitch = size_t(kW) * 4;
  out.fb.host_depth_mode = ISC_DEPTH_WINDOW_Z;
  const isc_isosurface surfs[3] = {{0.62f, {1, 1, 1, 1}}, {0.3f, {1, 0, 0, 0.3f}}, {0.5f, {0, 1, 0, 0.5f}}};
  ASSERT_EQ(isc_renderer_set_isosurfaces(s.r.get(), surfs, 3), ISC_OK);
  const double planes[8] = {1, 0.2, 0, -3, 0, -1, 0.1, 40};
  ASSERT_EQ(isc_renderer_set_clip_planes(s.r.get(), planes, 2), ISC_OK);
  isc_clip_box box;
  isc_clip_box_init(&box);
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = 4;
    box.hi[a] = 12;
  }
  int bad = 0;
  for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE, ISC_METHOD_PARC, ISC_METHOD_ISBS,
                     ISC_METHOD_ISBS_FULL}) {
    ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
    isc_status st;
    armedRender(s.r.get(), s.vol.get(), &out, &st);
    ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
    for (int i = 0; i < 8; ++i) {
      box.mode = i % 3 == 0 ? ISC_CLIP_BOX_OFF : i % 3 == 1 ? ISC_CLIP_BOX_INSIDE : ISC_CLIP_BOX_OUTSIDE;
      ASSERT_EQ(isc_renderer_set_clip_box(s.r.get(), &box), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_INTERSECT, i % 4), ISC_OK);
      ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &s.cams[size_t(i) % s.cams.size()]), ISC_OK);
      out.fb.host_depth = (i & 1) ? nullptr : host.data();
      const long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
      ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
      if (n != 0) {
        ++bad;
        ADD_FAILURE() << n << " allocation(s): " << methodName(method) << ", frame " << i;
      }
    }
  }
  EXPECT_EQ(bad, 0);
}

TEST(NoAlloc, BoundingSurfaceFramesAfterTheFirstClippedOne) {
  // The entry levels a bounding-surface frame saves where rays enter
  // inside the box are allocated by the first frame that clips (the
  // header's exception); frames turning clipping on and off after it
  // allocate nothing.
  for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
    SCOPED_TRACE(methodName(method));
    Scene s;
    ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, 2));
    ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
    ASSERT_EQ(isc_renderer_set_float(s.r.get(), ISC_PARAM_BSURF_MAX_ANGLE, 180.0f), ISC_OK);
    Outputs out(kW, kH);
    isc_status st;
    armedRender(s.r.get(), s.vol.get(), &out, &st);
    ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
    const double plane[4] = {1, 0.2, 0, -3};
    ASSERT_EQ(isc_renderer_set_clip_planes(s.r.get(), plane, 1), ISC_OK);
    armedRender(s.r.get(), s.vol.get(), &out, &st);
    ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
    for (int i = 0; i < 8; ++i) {
      ASSERT_EQ(isc_renderer_set_clip_planes(s.r.get(), (i & 1) ? plane : nullptr, (i & 1) ? 1 : 0),
                ISC_OK);
      ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &s.cams[size_t(i) % s.cams.size()]), ISC_OK);
      const long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
      ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
      EXPECT_EQ(n, 0) << "frame " << i << ((i & 1) ? ", clipped" : "");
    }
  }
}

TEST(NoAlloc, PolygonMethodsAfterTheirFirstFrame) {
  for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL, ISC_METHOD_PARC})
    for (int threads : {1, 2}) {
      SCOPED_TRACE(testing::Message() << methodName(method) << ", threads " << threads);
      Scene s;
      ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, threads));
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_BRICK, ISC_BRICK_OFF), ISC_OK);
      Outputs out(kW, kH);
      isc_status st;
      long first = armedRender(s.r.get(), s.vol.get(), &out, &st);
      ASSERT_EQ(st, ISC_OK);
      std::printf("[no-alloc] %s first frame: %ld allocations (allowed)\n", methodName(method), first);
      Vec3 lo, hi;
      s.ml.worldBounds(&lo, &hi);
      int surfaceFrames = 0;
      for (int f = 1; f <= 8; ++f) {
        const isc_camera cam = orbitCamera(lo, hi, 30 + 5 * f, 20, 30, double(kW) / kH, 3.0);
        ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &cam), ISC_OK);
        const long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
        ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
        EXPECT_EQ(n, 0) << "frame " << f;
        surfaceFrames += out.stats.full_frame == 0;
      }
      if (method != ISC_METHOD_PARC) {
        EXPECT_EQ(surfaceFrames, 8) << "frames used the bounding surface";
      }
    }
}

TEST(NoAlloc, LazilyBuiltMapThenNothing) {
  // No PREBUILD: the first (minmax) frame builds the map; none after.
  for (int node : {8, 4, 13}) {
    SCOPED_TRACE(node);
    Scene s;
    ASSERT_NO_FATAL_FAILURE(s.init(0, 2));
    ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_MINMAX_NODE, node), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
    Outputs out(kW, kH);
    isc_status st;
    long first = armedRender(s.r.get(), s.vol.get(), &out, &st);
    ASSERT_EQ(st, ISC_OK);
    EXPECT_GT(out.hits(), 100);
    // Building the map allocates: this also shows the counter sees
    // allocations made inside a render.
    EXPECT_GT(first, 0) << "the first frame should build the min-max map";
    std::printf("[no-alloc] node %d: first frame %ld allocations (builds the map)\n", node, first);
    for (int i = 0; i < 6; ++i) {
      ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &s.cams[i % 3]), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_INTERSECT, i % 4), ISC_OK);
      long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
      ASSERT_EQ(st, ISC_OK);
      EXPECT_EQ(n, 0) << "frame " << i + 1 << " (" << intersectName(i % 4) << ") allocated";
    }
  }
}

TEST(NoAlloc, ResizedViewportFirstFrameThenNothing) {
  Scene s;
  ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, 2));
  Outputs out(kW, kH);
  isc_status st;
  armedRender(s.r.get(), s.vol.get(), &out, &st);
  ASSERT_EQ(st, ISC_OK);
  const uint32_t sizes[][2] = {{100, 30}, {17, 91}, {kW, kH}};
  for (const auto &sz : sizes) {
    SCOPED_TRACE(std::to_string(sz[0]) + "x" + std::to_string(sz[1]));
    ASSERT_EQ(isc_renderer_set_viewport(s.r.get(), sz[0], sz[1]), ISC_OK);
    Outputs o(sz[0], sz[1]);
    long first = armedRender(s.r.get(), s.vol.get(), &o, &st);
    ASSERT_EQ(st, ISC_OK);
    std::printf("[no-alloc] first frame at %ux%u: %ld allocations (allowed)\n", sz[0], sz[1], first);
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &s.cams[i % 3]), ISC_OK);
      long n = armedRender(s.r.get(), s.vol.get(), &o, &st);
      ASSERT_EQ(st, ISC_OK);
      EXPECT_EQ(n, 0) << "frame " << i + 1 << " after the resize allocated";
    }
  }
}

// Every method (issue 6): after its first frame, no frame allocates, on a
// turntable (small steps, so the bounding-surface methods reuse the last
// frame), with isovalue, mode and output-convention changes in between.
// Methods this build reserves (ISC_ERROR_UNSUPPORTED) are reported and
// skipped, so the test covers them as soon as they land.
TEST(NoAlloc, EveryMethodAfterItsFirstFrameAllocatesNothing) {
  int covered = 0;
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX, ISC_METHOD_PARC, ISC_METHOD_ISBS,
                     ISC_METHOD_ISBS_FULL}) {
    SCOPED_TRACE(methodName(method));
    Scene s;
    ASSERT_NO_FATAL_FAILURE(s.init(0, 2));
    const isc_status set = isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method);
    if (set == ISC_ERROR_UNSUPPORTED) {
      std::printf("[no-alloc] %s: not in this build (UNSUPPORTED), skipped\n", methodName(method));
      continue;
    }
    ASSERT_EQ(set, ISC_OK) << isc_renderer_error_message(s.r.get());
    ++covered;
    Vec3 lo, hi;
    s.ml.worldBounds(&lo, &hi);
    Outputs out(kW, kH);
    isc_status st;
    const long first = armedRender(s.r.get(), s.vol.get(), &out, &st);
    ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
    std::printf("[no-alloc] %s: first frame %ld allocations (allowed)\n", methodName(method), first);
    for (int i = 1; i <= 12; ++i) {
      const isc_camera cam = orbitCamera(lo, hi, 30 + 2.0 * i, 20 + 0.5 * i, 30, double(kW) / kH, 3.0);
      ASSERT_EQ(isc_renderer_set_camera(s.r.get(), &cam), ISC_OK);
      if (i % 4 == 0) {
        ASSERT_EQ(setSurface(s.r.get(), i % 8 ? 0.45 : 0.55), ISC_OK);
      }
      if (i % 3 == 0) {
        ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_INTERSECT, (i / 3) % 4), ISC_OK);
      }
      out.fb.depth_mode = (i & 1) ? ISC_DEPTH_WINDOW_Z : ISC_DEPTH_EYE;
      const long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
      ASSERT_EQ(st, ISC_OK) << isc_renderer_error_message(s.r.get());
      EXPECT_EQ(n, 0) << methodName(method) << ", turntable frame " << i << " allocated";
    }
  }
  EXPECT_GE(covered, 2) << "brute and minmax at least";
}

// Measured only: what a failed render allocates (building its message).
TEST(NoAlloc, FailedRenderAllocationsAreMeasured) {
  Scene s;
  ASSERT_NO_FATAL_FAILURE(s.init(ISC_VOLUME_PREBUILD, 1));
  Outputs out(kW, kH);
  isc_status st;
  armedRender(s.r.get(), s.vol.get(), &out, &st);
  ASSERT_EQ(st, ISC_OK);
  out.fb.rgba_pitch = 3;
  long n = armedRender(s.r.get(), s.vol.get(), &out, &st);
  EXPECT_EQ(st, ISC_ERROR_INVALID_ARGUMENT);
  // Building the error message may allocate; print rather than require.
  std::printf("[no-alloc] a failed render (bad pitch): %ld allocations\n", n);
}

}  // namespace
