/**
 * \file test_renderer_memory.cpp
 * \brief isc_renderer_memory_bytes() (since v0.4): NULL gives 0, a fresh
 * renderer holds little, the first frames of a viewport grow it by at
 * least the buffers the header names (saved depth, host depth copy, the
 * GL colour buffer), it grows with the viewport and does not grow when
 * the viewport shrinks, and frames after the first of a viewport and
 * method leave it unchanged (they allocate nothing).
 */
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "capi_util.h"
#include "isocast.h"

using namespace isct;

namespace {

const Vec3 kLo(0, 0, 0), kHi(254, 254, 232);  // the CT sample's world box

/** A renderer on two threads looking at the CT sample's skin. */
RendererPtr skinRenderer(uint32_t w, uint32_t h, int method) {
  RendererPtr r(isc_renderer_create(w, h));
  if (!r) return r;
  isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2);
  isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method);
  setSurface(r.get(), -500.0);
  return r;
}

/** Sets an orbit camera at azimuth az for a w x h viewport. */
void aim(isc_renderer *r, uint32_t w, uint32_t h, double az) {
  const isc_camera cam = orbitCamera(kLo, kHi, az, 20, 30, double(w) / h, 3.0);
  ASSERT_EQ(isc_renderer_set_camera(r, &cam), ISC_OK);
}

/** Two frames 5 degrees apart: the second of an ISC_METHOD_ISBS* renderer
 *  starts from the bounding surface. Returns the second frame. */
Frame twoFrames(isc_renderer *r, const isc_volume *vol, uint32_t w, uint32_t h) {
  aim(r, w, h, 30);
  Frame f = renderFrame(r, vol, w, h);
  if (f.status != ISC_OK) return f;
  aim(r, w, h, 35);
  return renderFrame(r, vol, w, h);
}

TEST(RendererMemory, NullIsZero) { EXPECT_EQ(isc_renderer_memory_bytes(nullptr), 0u); }

TEST(RendererMemory, FreshRendererHoldsLittle) {
  RendererPtr r(isc_renderer_create(256, 256));
  ASSERT_TRUE(r);
  const uint64_t m = isc_renderer_memory_bytes(r.get());
  EXPECT_GT(m, 0u);
  // No frame yet: nothing sized by the viewport's pixels.
  EXPECT_LT(m, 256u * 256u) << m;
  EXPECT_EQ(isc_renderer_memory_bytes(r.get()), m) << "a query changes nothing";
}

TEST(RendererMemory, IsbsFullFramesHoldTheSavedDepthAndGrowWithTheViewport) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint64_t volumeBefore = isc_volume_memory_bytes(vol.get());

  RendererPtr r = skinRenderer(256, 256, ISC_METHOD_ISBS_FULL);
  ASSERT_TRUE(r);
  const uint64_t fresh = isc_renderer_memory_bytes(r.get());
  Frame f = twoFrames(r.get(), vol.get(), 256, 256);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  ASSERT_EQ(f.stats.full_frame, 0u) << "the second frame must use the bounding surface";
  EXPECT_GT(f.stats.rays_hit, 1000u);
  const uint64_t m256 = isc_renderer_memory_bytes(r.get());
  EXPECT_EQ(isc_renderer_memory_bytes(r.get()), m256) << "a query changes nothing";
  // Two saved frames' depth (4 bytes a pixel) at the least.
  EXPECT_GE(m256, fresh + 2u * 256u * 256u * 4u) << "fresh " << fresh << ", after " << m256;
  // The volume's bricked copy and min-max map, built by these frames, are
  // the volume's: a second renderer on the built volume holds the same.
  ASSERT_GE(isc_volume_memory_bytes(vol.get()), volumeBefore + ct.voxels.size() * 2)
      << "isbs-full bricks the volume";
  RendererPtr again = skinRenderer(256, 256, ISC_METHOD_ISBS_FULL);
  ASSERT_TRUE(again);
  f = twoFrames(again.get(), vol.get(), 256, 256);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_EQ(isc_renderer_memory_bytes(again.get()), m256);

  // A larger viewport: more.
  RendererPtr big = skinRenderer(512, 512, ISC_METHOD_ISBS_FULL);
  ASSERT_TRUE(big);
  f = twoFrames(big.get(), vol.get(), 512, 512);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const uint64_t m512 = isc_renderer_memory_bytes(big.get());
  EXPECT_GE(m512, m256 + 2u * (512u * 512u - 256u * 256u) * 4u)
      << "256: " << m256 << ", 512: " << m512;

  // Shrinking to 64x64: the figure does not grow (some buffers keep their
  // capacity, as documented), and it still covers what a renderer created
  // at 64x64 holds after the same frames.
  ASSERT_EQ(isc_renderer_set_viewport(r.get(), 64, 64), ISC_OK);
  EXPECT_LE(isc_renderer_memory_bytes(r.get()), m256) << "set_viewport allocates no more";
  f = twoFrames(r.get(), vol.get(), 64, 64);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  ASSERT_EQ(f.stats.full_frame, 0u);
  const uint64_t shrunk = isc_renderer_memory_bytes(r.get());
  RendererPtr small = skinRenderer(64, 64, ISC_METHOD_ISBS_FULL);
  ASSERT_TRUE(small);
  f = twoFrames(small.get(), vol.get(), 64, 64);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const uint64_t m64 = isc_renderer_memory_bytes(small.get());
  EXPECT_LE(shrunk, m256) << "64x64 after 256x256";
  EXPECT_GE(shrunk, m64) << "a renderer created at 64x64 holds " << m64;
  EXPECT_LT(m64, m256);
}

TEST(RendererMemory, EntryLevelsOnlyWhereRaysEnterInsideTheBox) {
  // A bounding-surface frame saves its rays' entry levels only where they
  // enter inside the box (a clip plane here): two saved frames' levels and
  // hole depths and the entry depths, 16 bytes a pixel, held only from the
  // first clipped frame on (every isbs renderer held them).
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 128, h = 96;
  RendererPtr r = skinRenderer(w, h, ISC_METHOD_ISBS);
  ASSERT_TRUE(r);
  Frame f = twoFrames(r.get(), vol.get(), w, h);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const uint64_t plain = isc_renderer_memory_bytes(r.get());
  const double plane[4] = {1, 0, 0, -100};  // keeps x > 100 of the CT's 254
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
  f = twoFrames(r.get(), vol.get(), w, h);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  ASSERT_EQ(f.stats.full_frame, 0u);
  const uint64_t clipped = isc_renderer_memory_bytes(r.get());
  EXPECT_GE(clipped, plain + 16u * w * h) << "plain " << plain;
  // Unclipped again: they are kept (no allocation either way).
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), nullptr, 0), ISC_OK);
  f = twoFrames(r.get(), vol.get(), w, h);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_GE(isc_renderer_memory_bytes(r.get()), plain + 16u * w * h);
}

TEST(RendererMemory, UnchangedAcrossFramesOfOneViewport) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 160, h = 120;
  for (int method : {int(ISC_METHOD_BRUTE), int(ISC_METHOD_MINMAX), int(ISC_METHOD_PARC),
                     int(ISC_METHOD_ISBS), int(ISC_METHOD_ISBS_FULL)}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr r = skinRenderer(w, h, method);
    ASSERT_TRUE(r);
    Frame f = twoFrames(r.get(), vol.get(), w, h);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    const uint64_t m = isc_renderer_memory_bytes(r.get());
    for (int i = 0; i < 4; ++i) {
      aim(r.get(), w, h, 35 + 4 * (i + 1));
      f = renderFrame(r.get(), vol.get(), w, h);
      ASSERT_EQ(f.status, ISC_OK) << f.message;
      if (method >= ISC_METHOD_ISBS) {
        EXPECT_EQ(f.stats.full_frame, 0u) << "frame " << i;
      }
      EXPECT_EQ(isc_renderer_memory_bytes(r.get()), m) << "frame " << i;
    }
  }
}

TEST(RendererMemory, CountsTheHostDepthCopyKeptForPicking) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 128, h = 96;
  RendererPtr r = skinRenderer(w, h, ISC_METHOD_MINMAX);
  ASSERT_TRUE(r);
  aim(r.get(), w, h, 30);
  Frame f = renderFrame(r.get(), vol.get(), w, h);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const uint64_t without = isc_renderer_memory_bytes(r.get());
  const std::vector<float> host(size_t(w) * h, 0.5f);
  f = renderFrameWithHost(r.get(), vol.get(), w, h, host, ISC_DEPTH_WINDOW_Z);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const uint64_t with = isc_renderer_memory_bytes(r.get());
  EXPECT_GE(with, without + uint64_t(w) * h * sizeof(float)) << without << " -> " << with;
  // Kept (for isc_renderer_pick) and not grown by later frames.
  f = renderFrame(r.get(), vol.get(), w, h);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  f = renderFrameWithHost(r.get(), vol.get(), w, h, host, ISC_DEPTH_WINDOW_Z);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_EQ(isc_renderer_memory_bytes(r.get()), with);
}

TEST(RendererMemory, GlBackendCountsTheBuffersWeHandToOsmesa) {
  if (!isc_has_feature(ISC_FEATURE_OSMESA)) GTEST_SKIP() << "built without OSMesa";
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 128, h = 128;
  uint64_t figure[2] = {0, 0};
  for (int backend : {int(ISC_POLY_CPU), int(ISC_POLY_GL)}) {
    RendererPtr r = skinRenderer(w, h, ISC_METHOD_ISBS_FULL);
    ASSERT_TRUE(r);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, backend), ISC_OK);
    Frame f = twoFrames(r.get(), vol.get(), w, h);
    if (backend == ISC_POLY_GL && f.status == ISC_ERROR_UNSUPPORTED)
      GTEST_SKIP() << "OSMesa cannot make a context: " << f.message;
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    ASSERT_EQ(f.stats.full_frame, 0u);
    figure[backend] = isc_renderer_memory_bytes(r.get());
    aim(r.get(), w, h, 40);
    f = renderFrame(r.get(), vol.get(), w, h);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    EXPECT_EQ(isc_renderer_memory_bytes(r.get()), figure[backend]) << "backend " << backend;
  }
  // The RGBA colour buffer given to OSMesaMakeCurrent, at the least.
  EXPECT_GE(figure[ISC_POLY_GL], figure[ISC_POLY_CPU] + uint64_t(w) * h * 4)
      << "cpu " << figure[ISC_POLY_CPU] << ", gl " << figure[ISC_POLY_GL];
}

}  // namespace
