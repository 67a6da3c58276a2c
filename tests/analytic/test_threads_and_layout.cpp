/**
 * \file test_threads_and_layout.cpp
 * \brief The image does not depend on the thread count (1, 2, 0 = all
 *        cores), and the output layout options (bottom-up rows, padded
 *        pitches, either output alone, both depth conventions) describe the
 *        same frame.
 */
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "capi_util.h"
#include "test_io.h"
#include "volumes.h"

using namespace isct;

namespace {

bool sameBits(const Frame &a, const Frame &b) {
  return a.rgba == b.rgba && a.depth.size() == b.depth.size() &&
         std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

int countDiff(const Frame &a, const Frame &b) {
  int n = 0;
  for (size_t i = 0; i < a.depth.size(); ++i)
    n += std::memcmp(&a.depth[i], &b.depth[i], 4) != 0 || std::memcmp(&a.rgba[4 * i], &b.rgba[4 * i], 4) != 0;
  return n;
}

void checkThreads(const isc_volume *vol, const isc_camera &cam, double iso, uint32_t w,
                  uint32_t h, const std::string &what) {
  RendererPtr r(isc_renderer_create(w, h));
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r.get(), iso), ISC_OK);
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX})
    for (int mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT,
                     ISC_INTERSECT_EXACT}) {
      ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, mode), ISC_OK);
      Frame ref;
      bool first = true;
      for (int threads : {1, 2, 0, 1, 2}) {
        ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, threads), ISC_OK);
        Frame f = renderFrame(r.get(), vol, w, h, ISC_DEPTH_EYE);
        ASSERT_EQ(f.status, ISC_OK) << f.message;
        if (threads == 1) {
          EXPECT_EQ(f.stats.threads, 1u) << "threads 1 = the caller's thread only";
        }
        if (first) {
          ref = f;
          first = false;
          uint64_t hits = 0;
          for (float d : f.depth) hits += std::isfinite(d);
          EXPECT_GT(hits, uint64_t(w) * h / 20) << what << ": the surface should be in view";
          continue;
        }
        EXPECT_TRUE(sameBits(ref, f))
            << what << ", " << methodName(method) << "/" << intersectName(mode) << ": threads "
            << threads << " differs from threads 1 in " << countDiff(ref, f) << " pixels";
      }
    }
}

TEST(Threads, SameImageForAnyThreadCountMarschnerLobb) {
  AnalyticVolume ml = marschnerLobb(64);
  VolumePtr vol = makeVolume(ml);
  ASSERT_TRUE(vol) << isc_last_error_message();
  Vec3 lo, hi;
  ml.worldBounds(&lo, &hi);
  checkThreads(vol.get(), orbitCamera(lo, hi, 30, 25, 30, 4.0 / 3.0, 2.6), ml.iso, 160, 120,
               "Marschner-Lobb");
}

TEST(Threads, SameImageForAnyThreadCountCtSample) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err;
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  Vec3 lo(0, 0, 0), hi(254, 254, 232);
  checkThreads(vol.get(), orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0), -500, 97, 131,
               "CT sample skin");
}

// Output layout: the same frame through every buffer option.
TEST(Layout, BottomUpPitchesAndSingleOutputsDescribeTheSameFrame) {
  AnalyticVolume s = sphereField(32, 30, 28, {1, 1, 1}, {15.3, 14.6, 13.2}, 12.5);
  VolumePtr vol = makeVolume(s);
  ASSERT_TRUE(vol);
  const uint32_t w = 41, h = 37;
  RendererPtr r(isc_renderer_create(w, h));
  ASSERT_TRUE(r);
  Vec3 lo, hi;
  s.worldBounds(&lo, &hi);
  isc_camera cam = orbitCamera(lo, hi, 20, 30, 30, double(w) / h, 1.8);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2), ISC_OK);
  const float bg[4] = {0.2f, 0.4f, 0.6f, 1.0f};
  ASSERT_EQ(isc_renderer_set_background(r.get(), bg), ISC_OK);

  Frame top = renderFrame(r.get(), vol.get(), w, h, ISC_DEPTH_EYE);
  ASSERT_EQ(top.status, ISC_OK) << top.message;
  Frame wz = renderFrame(r.get(), vol.get(), w, h, ISC_DEPTH_WINDOW_Z);
  ASSERT_EQ(wz.status, ISC_OK);
  Frame bottom = renderFrame(r.get(), vol.get(), w, h, ISC_DEPTH_EYE, ISC_FRAME_BOTTOM_UP);
  ASSERT_EQ(bottom.status, ISC_OK);

  int hits = 0;
  for (uint32_t row = 0; row < h; ++row)
    for (uint32_t x = 0; x < w; ++x) {
      float d = top.depthAt(x, row);
      float dw = wz.depthAt(x, row);
      bool hit = std::isfinite(d);
      hits += hit;
      // Misses: +inf eye depth, window z 1.0, the background colour.
      if (!hit) {
        EXPECT_TRUE(std::isinf(d) && d > 0) << "miss at (" << x << "," << row << "): " << d;
        EXPECT_EQ(dw, 1.0f) << "miss at (" << x << "," << row << ")";
        const uint8_t *p = top.pixel(x, row);
        EXPECT_NEAR(p[0], 51, 1);
        EXPECT_NEAR(p[1], 102, 1);
        EXPECT_NEAR(p[2], 153, 1);
        EXPECT_EQ(p[3], 255);
      } else {
        EXPECT_GT(dw, 0.0f);
        EXPECT_LT(dw, 1.0f);
        EXPECT_EQ(top.pixel(x, row)[3], 255) << "opaque surface over an opaque background";
      }
      // Bottom-up: row 0 is the bottom row.
      uint32_t brow = h - 1 - row;
      EXPECT_EQ(std::memcmp(&d, &bottom.depth[size_t(brow) * w + x], 4), 0)
          << "bottom-up depth at (" << x << "," << row << ")";
      EXPECT_EQ(std::memcmp(top.pixel(x, row), bottom.pixel(x, brow), 4), 0)
          << "bottom-up rgba at (" << x << "," << row << ")";
    }
  EXPECT_GT(hits, 50) << "the sphere should be in view";

  // Padded pitches: the padding stays untouched, the pixels are the same.
  const size_t rp = w * 4 + 13, dp = w * 4 + 20;
  std::vector<uint8_t> rgba(rp * h, 0xCD);
  std::vector<uint8_t> depthBytes(dp * h, 0xCD);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba.data();
  fb.rgba_pitch = rp;
  fb.depth = reinterpret_cast<float *>(depthBytes.data());
  fb.depth_pitch = dp;
  fb.depth_mode = ISC_DEPTH_EYE;
  ASSERT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_OK);
  int padTouched = 0, pixDiff = 0;
  for (uint32_t row = 0; row < h; ++row) {
    for (size_t b = w * 4; b < rp; ++b) padTouched += rgba[row * rp + b] != 0xCD;
    for (size_t b = w * 4; b < dp; ++b) padTouched += depthBytes[row * dp + b] != 0xCD;
    pixDiff += std::memcmp(&rgba[row * rp], top.pixel(0, row), w * 4) != 0;
    pixDiff += std::memcmp(&depthBytes[row * dp], &top.depth[size_t(row) * w], w * 4) != 0;
  }
  EXPECT_EQ(padTouched, 0) << "bytes between rows were written";
  EXPECT_EQ(pixDiff, 0) << "rows differ from the packed render";

  // Either output alone.
  std::vector<uint8_t> onlyRgba(size_t(w) * h * 4, 0);
  isc_frame_buffers_init(&fb);
  fb.rgba = onlyRgba.data();
  fb.rgba_pitch = w * 4;
  ASSERT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_OK);
  EXPECT_EQ(onlyRgba, top.rgba);
  std::vector<float> onlyDepth(size_t(w) * h, 0);
  isc_frame_buffers_init(&fb);
  fb.depth = onlyDepth.data();
  fb.depth_pitch = w * 4;
  fb.depth_mode = ISC_DEPTH_EYE;
  ASSERT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_OK);
  EXPECT_EQ(std::memcmp(onlyDepth.data(), top.depth.data(), onlyDepth.size() * 4), 0);
  // Neither: a valid no-op frame.
  isc_frame_buffers_init(&fb);
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_OK);
}

}  // namespace
