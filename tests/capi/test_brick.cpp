/**
 * \file test_brick.cpp
 * \brief ISC_PARAM_BRICK through the C API: the same bytes with bricking on
 * and off (brute force and min-max, sampled and exact, on the shipped CT
 * sample), and the bricked copy counted by isc_volume_memory_bytes().
 */
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "capi_util.h"
#include "isocast.h"

using namespace isct;

namespace {

TEST(Brick, OnAndOffRenderTheSameBytesOnTheCtSample) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint64_t voxelBytes = ct.voxels.size() * 2;
  const uint32_t w = 96, h = 80;
  RendererPtr r(isc_renderer_create(w, h));
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2), ISC_OK);
  const Vec3 lo(0, 0, 0), hi(254, 254, 232);

  // Every brick mode renders the same image (AUTO bricks minmax, not brute).
  const uint64_t m0 = isc_volume_memory_bytes(vol.get());
  int checked = 0;
  for (double iso : {-500.0, 400.0})
    for (int method : {int(ISC_METHOD_BRUTE), int(ISC_METHOD_MINMAX)})
      for (int isect : {int(ISC_INTERSECT_LINEAR), int(ISC_INTERSECT_EXACT)})
        for (double az : {30.0, 117.0}) {
          SCOPED_TRACE(std::string(methodName(method)) + " " + intersectName(isect) +
                       " iso " + std::to_string(iso) + " azimuth " + std::to_string(az));
          isc_camera cam = orbitCamera(lo, hi, az, 20, 30, double(w) / h, 3.0);
          ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
          ASSERT_EQ(setSurface(r.get(), iso), ISC_OK);
          ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
          ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, isect), ISC_OK);
          Frame f[3];
          const int modes[3] = {ISC_BRICK_AUTO, ISC_BRICK_OFF, ISC_BRICK_ON};
          for (int m = 0; m < 3; ++m) {
            ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, modes[m]), ISC_OK);
            f[m] = renderFrame(r.get(), vol.get(), w, h);
            ASSERT_EQ(f[m].status, ISC_OK) << f[m].message;
          }
          EXPECT_GT(f[1].stats.rays_hit, 100u);
          for (int m : {0, 2}) {
            EXPECT_TRUE(f[m].rgba == f[1].rgba) << "brick mode " << modes[m];
            EXPECT_EQ(0, std::memcmp(f[m].depth.data(), f[1].depth.data(),
                                     f[1].depth.size() * sizeof(float)))
                << "brick mode " << modes[m];
            EXPECT_EQ(f[m].stats.samples, f[1].stats.samples);
            EXPECT_EQ(f[m].stats.cells_tested, f[1].stats.cells_tested);
          }
          ++checked;
        }
  EXPECT_EQ(checked, 16);

  // Memory grew by the bricked copy (at least the voxels' bytes: bricks
  // repeat and pad some voxels) and the min-max map.
  const uint64_t m1 = isc_volume_memory_bytes(vol.get());
  EXPECT_GE(m1 - m0, voxelBytes) << "grew by " << (m1 - m0);
  EXPECT_LT(m1 - m0, 2 * voxelBytes + (1u << 20));
}

TEST(Brick, MemoryGrowsByTheBrickedCopyOnlyWhenBricking) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol);
  const uint64_t voxelBytes = ct.voxels.size() * 2;
  RendererPtr r(isc_renderer_create(32, 32));
  ASSERT_TRUE(r);
  isc_camera cam = orbitCamera(Vec3(0, 0, 0), Vec3(254, 254, 232), 30, 20, 30, 1.0, 3.0);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r.get(), -500.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_BRUTE), ISC_OK);
  const uint64_t m0 = isc_volume_memory_bytes(vol.get());
  for (int brick : {int(ISC_BRICK_AUTO), int(ISC_BRICK_OFF)}) {
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, brick), ISC_OK);
    ASSERT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_OK);
    EXPECT_EQ(isc_volume_memory_bytes(vol.get()), m0) << "brick mode " << brick;
  }
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_ON), ISC_OK);
  ASSERT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_OK);
  const uint64_t m1 = isc_volume_memory_bytes(vol.get());
  EXPECT_GE(m1 - m0, voxelBytes);
  EXPECT_LT(m1 - m0, 2 * voxelBytes);
  // Built once: more frames (and other renderers) share it.
  ASSERT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_OK);
  RendererPtr r2(isc_renderer_create(16, 16));
  ASSERT_EQ(isc_renderer_set_camera(r2.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r2.get(), -500.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r2.get(), ISC_PARAM_BRICK, ISC_BRICK_ON), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r2.get(), ISC_PARAM_METHOD, ISC_METHOD_BRUTE), ISC_OK);
  ASSERT_EQ(renderFrame(r2.get(), vol.get(), 16, 16).status, ISC_OK);
  EXPECT_EQ(isc_volume_memory_bytes(vol.get()), m1);
}

TEST(Brick, AutoBricksMinmaxWhenTheCopyFitsTheLimit) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  const uint64_t voxelBytes = ct.voxels.size() * 2;
  isc_camera cam = orbitCamera(Vec3(0, 0, 0), Vec3(254, 254, 232), 30, 20, 30, 1.0, 3.0);
  auto minmaxRenderer = [&](int brick) {
    RendererPtr r(isc_renderer_create(32, 32));
    EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
    EXPECT_EQ(setSurface(r.get(), -500.0), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, brick), ISC_OK);
    return r;
  };
  // Under the default limit AUTO builds the copy for minmax.
  {
    VolumePtr vol = ctVolume(ct);
    ASSERT_TRUE(vol);
    RendererPtr r = minmaxRenderer(ISC_BRICK_AUTO);
    const uint64_t m0 = isc_volume_memory_bytes(vol.get());
    ASSERT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_OK);
    EXPECT_GE(isc_volume_memory_bytes(vol.get()) - m0, voxelBytes);
  }
  // A limit with room for the map but not the copy: ON fails with
  // ISC_ERROR_LIMIT, AUTO renders the same image from the caller's voxels.
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol);
  RendererPtr off = minmaxRenderer(ISC_BRICK_OFF);
  Frame plain = renderFrame(off.get(), vol.get(), 32, 32);
  ASSERT_EQ(plain.status, ISC_OK) << plain.message;
  const uint64_t withMap = isc_volume_memory_bytes(vol.get());
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, withMap + voxelBytes / 2),
            ISC_OK);
  RendererPtr on = minmaxRenderer(ISC_BRICK_ON);
  EXPECT_EQ(renderFrame(on.get(), vol.get(), 32, 32).status, ISC_ERROR_LIMIT);
  RendererPtr automatic = minmaxRenderer(ISC_BRICK_AUTO);
  Frame f = renderFrame(automatic.get(), vol.get(), 32, 32);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_EQ(isc_volume_memory_bytes(vol.get()), withMap) << "AUTO built a copy past the limit";
  EXPECT_TRUE(f.rgba == plain.rgba);
  EXPECT_GT(f.stats.rays_hit, 20u);
}

}  // namespace
