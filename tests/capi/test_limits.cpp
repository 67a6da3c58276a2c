/**
 * \file test_limits.cpp
 * \brief ISC_LIMIT_MAX_MEMORY (isc_volume_set_limit / get_limit): defaults,
 *        bad arguments, and a min-max map that would pass the limit giving
 *        ISC_ERROR_LIMIT from the render that needs it, with nothing
 *        written, while methods that need no map still render.
 */
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

// A renderer of the sphere volume v, its camera framing it.
RendererPtr sphereRenderer(const AnalyticVolume &v) {
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 30, 20, 30, 1.0);
  RendererPtr r(isc_renderer_create(32, 32));
  EXPECT_TRUE(r);
  EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  EXPECT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  return r;
}

TEST(Limits, DefaultsAndBadArguments) {
  AnalyticVolume v =
      sphereField(12, 12, 12, Vec3(1, 1, 1), Vec3(5.5, 5.5, 5.5), 4.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  uint64_t value = 0;
  ASSERT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, &value),
            ISC_OK);
  EXPECT_EQ(value, ISC_DEFAULT_MAX_MEMORY);
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, 12345),
            ISC_OK);
  ASSERT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, &value),
            ISC_OK);
  EXPECT_EQ(value, 12345u);
  // Unknown limits: INVALID_ARGUMENT, a message, nothing changed.
  for (int bad : {0, 2, 77, 511}) {
    EXPECT_EQ(isc_volume_set_limit(vol.get(), static_cast<isc_limit>(bad), 1),
              ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_NE(std::string(isc_volume_error_message(vol.get())).find("limit"),
              std::string::npos);
    value = 99;
    EXPECT_EQ(
        isc_volume_get_limit(vol.get(), static_cast<isc_limit>(bad), &value),
        ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(value, 99u);
  }
  ASSERT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, &value),
            ISC_OK);
  EXPECT_EQ(value, 12345u);
  // 0 restores the default.
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, 0), ISC_OK);
  ASSERT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, &value),
            ISC_OK);
  EXPECT_EQ(value, ISC_DEFAULT_MAX_MEMORY);
  // NULL pointers.
  EXPECT_EQ(isc_volume_set_limit(nullptr, ISC_LIMIT_MAX_MEMORY, 1),
            ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_volume_get_limit(nullptr, ISC_LIMIT_MAX_MEMORY, &value),
            ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, nullptr),
            ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(isc_volume_error_message(vol.get())), "");
}

TEST(Limits, MapPastTheMemoryLimitIsLimitNotOutOfMemory) {
  AnalyticVolume v =
      sphereField(40, 36, 30, Vec3(1, 1, 1), Vec3(19.5, 17.2, 14.6), 12.0);
  VolumePtr vol = makeVolume(v);  // no PREBUILD: the map is built by a render
  ASSERT_TRUE(vol);
  const uint64_t before = isc_volume_memory_bytes(vol.get());
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, before + 100),
            ISC_OK);
  RendererPtr r = sphereRenderer(v);
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX),
            ISC_OK);

  std::vector<uint8_t> rgba(32 * 32 * 4, 0x5a);
  std::vector<float> depth(32 * 32, -7.0f);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba.data();
  fb.rgba_pitch = 32 * 4;
  fb.depth = depth.data();
  fb.depth_pitch = 32 * 4;
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr),
            ISC_ERROR_LIMIT);
  const std::string msg = isc_renderer_error_message(r.get());
  EXPECT_NE(msg.find("ISC_LIMIT_MAX_MEMORY"), std::string::npos) << msg;
  for (uint8_t b : rgba)
    ASSERT_EQ(b, 0x5a) << "a failed render wrote the image";
  for (float d : depth)
    ASSERT_EQ(d, -7.0f) << "a failed render wrote the depth";
  EXPECT_EQ(isc_volume_memory_bytes(vol.get()), before)
      << "nothing may be kept";

  // Brute force needs no map: it renders under the same limit.
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_BRUTE),
            ISC_OK);
  Frame brute = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(brute.status, ISC_OK) << brute.message;
  EXPECT_GT(brute.stats.rays_hit, 50u);

  // A limit that fits the map: minmax renders, the same image, within it.
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY,
                                 before + (1u << 20)),
            ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX),
            ISC_OK);
  Frame mm = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(mm.status, ISC_OK) << mm.message;
  EXPECT_EQ(mm.rgba, brute.rgba);
  EXPECT_EQ(
      std::memcmp(mm.depth.data(), brute.depth.data(), mm.depth.size() * 4), 0);
  const uint64_t after = isc_volume_memory_bytes(vol.get());
  EXPECT_GT(after, before);
  EXPECT_LE(after, before + (1u << 20));
  // Lowering the limit keeps what was built.
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, 1), ISC_OK);
  Frame again = renderFrame(r.get(), vol.get(), 32, 32);
  EXPECT_EQ(again.status, ISC_OK) << again.message;
  // ... but a map for another node size than the default 4 is refused.
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_MINMAX_NODE, 8), ISC_OK);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_ERROR_LIMIT);
}

TEST(Limits, PrebuildAtCreateUsesTheDefaultLimit) {
  AnalyticVolume v =
      sphereField(20, 20, 20, Vec3(1, 1, 1), Vec3(9.5, 9.5, 9.5), 6.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol) << isc_last_error_message();
  VolumePtr plain = makeVolume(v);
  ASSERT_TRUE(plain);
  EXPECT_GT(isc_volume_memory_bytes(vol.get()),
            isc_volume_memory_bytes(plain.get()))
      << "PREBUILD builds the map at create";
  uint64_t value = 0;
  ASSERT_EQ(isc_volume_get_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, &value),
            ISC_OK);
  EXPECT_EQ(value, ISC_DEFAULT_MAX_MEMORY);
}

}  // namespace

TEST(Limits, ABuildTheLimitAdmitsNeverEndsAboveIt) {
  // The bricked copy's estimate holds its tables and alignment too: for
  // every limit from the voxels' padded bytes up, a render either builds
  // the copy within the limit or is refused with ISC_ERROR_LIMIT (it
  // counted the voxels alone and ended up to 12.5 kB above the limit).
  const AnalyticVolume v = sphereField(40, 36, 30, Vec3(1, 1, 1), Vec3(19.5, 17.2, 14.6), 12.0);
  for (uint64_t extra : {0ull, 600ull, 2000ull, 3000ull, 5000ull, 20000ull}) {
    SCOPED_TRACE(extra);
    VolumePtr vol = makeVolume(v);
    ASSERT_TRUE(vol);
    const uint64_t padded = uint64_t(40) * 40 * 32 * sizeof(float);  // bricks of 8
    const uint64_t limit = isc_volume_memory_bytes(vol.get()) + padded + extra;
    ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, limit), ISC_OK);
    RendererPtr r = sphereRenderer(v);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_BRUTE), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_ON), ISC_OK);
    const Frame f = renderFrame(r.get(), vol.get(), 32, 32);
    EXPECT_TRUE(f.status == ISC_OK || f.status == ISC_ERROR_LIMIT) << f.message;
    EXPECT_LE(isc_volume_memory_bytes(vol.get()), limit) << "status " << f.status;
  }
}

TEST(Limits, AThinVolumesBrickedCopyIsEstimatedAtItsOwnSize) {
  // Bricks are min(8, n) voxels along an axis of n, so a slab 2 voxels
  // thick is not padded to 8: a limit with room for twice the voxels
  // admits its copy (the estimate padded every axis to 8 and refused it,
  // 4 to 14 times the real copy on thin volumes).
  const AnalyticVolume v = sphereField(96, 80, 2, Vec3(1, 1, 1), Vec3(47.5, 39.5, 0.5), 30.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  const uint64_t voxels = uint64_t(96) * 80 * 2 * sizeof(float);
  const uint64_t limit = isc_volume_memory_bytes(vol.get()) + 2 * voxels;
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, limit), ISC_OK);
  RendererPtr r = sphereRenderer(v);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_BRUTE), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_ON), ISC_OK);
  const Frame f = renderFrame(r.get(), vol.get(), 32, 32);
  EXPECT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_GT(isc_volume_memory_bytes(vol.get()), limit - 2 * voxels + voxels / 2);  // the copy
  EXPECT_LE(isc_volume_memory_bytes(vol.get()), limit);
}

TEST(Limits, ExactModeBuildsOneMapWhateverTheStep) {
  // ISC_PARAM_STEP is unused in exact mode: a step of 16 renders what a
  // step of 1 does with the same map (it built a second one with wider
  // aprons, which a limit could refuse).
  const AnalyticVolume v = sphereField(40, 36, 30, Vec3(1, 1, 1), Vec3(19.5, 17.2, 14.6), 12.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  const uint64_t held = isc_volume_memory_bytes(vol.get());
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, held), ISC_OK);
  RendererPtr r = sphereRenderer(v);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_OFF), ISC_OK);
  const Frame one = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(one.status, ISC_OK) << one.message;
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, 16.0f), ISC_OK);
  const Frame sixteen = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(sixteen.status, ISC_OK) << sixteen.message;
  EXPECT_EQ(sixteen.rgba, one.rgba);
  EXPECT_EQ(isc_volume_memory_bytes(vol.get()), held);
}

TEST(Limits, ParcMacrocellsAndFacesAreBoundedByTheVolumesLimit) {
  // PARC's macrocell ranges and faces are the renderer's but built for the
  // volume: a limit that holds only the volume's map refuses them with
  // ISC_ERROR_LIMIT (they were built whatever the limit: hundreds of MB of
  // faces with macrocells of 2 on a noisy CT), and one with room for them
  // admits them.
  const AnalyticVolume v = sphereField(40, 36, 30, Vec3(1, 1, 1), Vec3(19.5, 17.2, 14.6), 12.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  const uint64_t held = isc_volume_memory_bytes(vol.get());
  RendererPtr r = sphereRenderer(v);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_PARC), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_PARC_CELL, 2), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, ISC_POLY_CPU), ISC_OK);

  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, held), ISC_OK);
  const uint64_t emptyRenderer = isc_renderer_memory_bytes(r.get());
  const Frame refused = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(refused.status, ISC_ERROR_LIMIT) << refused.message;
  EXPECT_NE(refused.message.find("PARC"), std::string::npos) << refused.message;
  EXPECT_NE(refused.message.find("ISC_LIMIT_MAX_MEMORY"), std::string::npos) << refused.message;
  // The ranges alone are 20 x 18 x 15 macrocells of two floats, 43200
  // bytes; none may be kept (the frame's row scratch may).
  EXPECT_LT(isc_renderer_memory_bytes(r.get()), emptyRenderer + 43200);
  EXPECT_EQ(isc_volume_memory_bytes(vol.get()), held);

  // Without a limit it renders; its PARC structures are then known to fit
  // in what the renderer holds, and a limit with room for that admits them
  // on a fresh renderer, the same image.
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, 0), ISC_OK);
  const Frame free = renderFrame(r.get(), vol.get(), 32, 32);
  ASSERT_EQ(free.status, ISC_OK) << free.message;
  EXPECT_GT(free.stats.rays_hit, 50u);
  const uint64_t renderer = isc_renderer_memory_bytes(r.get());
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, held + renderer), ISC_OK);
  RendererPtr fresh = sphereRenderer(v);
  ASSERT_EQ(isc_renderer_set_int(fresh.get(), ISC_PARAM_METHOD, ISC_METHOD_PARC), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(fresh.get(), ISC_PARAM_PARC_CELL, 2), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(fresh.get(), ISC_PARAM_POLY_BACKEND, ISC_POLY_CPU), ISC_OK);
  const Frame fits = renderFrame(fresh.get(), vol.get(), 32, 32);
  ASSERT_EQ(fits.status, ISC_OK) << fits.message;
  EXPECT_EQ(fits.rgba, free.rgba);

  // Faces built are kept under a lower limit; another isovalue's are not
  // built past it.
  ASSERT_EQ(isc_volume_set_limit(vol.get(), ISC_LIMIT_MAX_MEMORY, held), ISC_OK);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_OK);
  ASSERT_EQ(setSurface(r.get(), 0.5), ISC_OK);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), 32, 32).status, ISC_ERROR_LIMIT);
}
