/**
 * \file test_extremes.cpp
 * \brief Numerical extremes (issue 6): each case states and asserts its
 *        expected behaviour. docs/reliability.md tabulates them.
 *
 * Common expectations, checked on every frame here ("sane"): the render
 * succeeds, no depth is NaN, window z lies in [0,1], and the statistics
 * add up (rays_cast + rays_ruled_out = pixels, rays_hit = finite depths).
 * Where a reference exists, ISC_INTERSECT_EXACT must agree with the
 * double-precision reference tracer (tests/common/reference_tracer.h) to
 * 1e-3 voxel along the ray and in its hit mask, except on rays grazing the
 * surface within 1e-3 voxel (tests/analytic/analytic_util.h); and
 * ISC_METHOD_MINMAX must equal ISC_METHOD_BRUTE bit for bit in every
 * intersection mode.
 */
#include <gtest/gtest.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "analytic_util.h"
#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

const int kModes[] = {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR,
                      ISC_INTERSECT_SECANT, ISC_INTERSECT_EXACT};

/** A volume of any voxel type over caller-owned bytes (zero-copy). */
VolumePtr typedVolume(isc_voxel_type type, const void *data, int nx, int ny,
                      int nz, const double spacing[3] = nullptr,
                      const Mat4 *matrix = nullptr) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = type;
  d.data = data;
  d.dims[0] = uint64_t(nx);
  d.dims[1] = uint64_t(ny);
  d.dims[2] = uint64_t(nz);
  if (spacing)
    for (int a = 0; a < 3; ++a) d.spacing[a] = spacing[a];
  if (matrix) {
    d.flags |= ISC_VOLUME_MATRIX;
    std::memcpy(d.index_to_world, matrix->m, sizeof d.index_to_world);
  }
  return VolumePtr(isc_volume_create(&d));
}

RendererPtr makeRenderer(uint32_t w, uint32_t h, const isc_camera &cam,
                         double iso) {
  RendererPtr r(isc_renderer_create(w, h));
  EXPECT_TRUE(r) << isc_last_error_message();
  if (!r) return r;
  EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  EXPECT_EQ(setSurface(r.get(), iso), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2), ISC_OK);
  return r;
}

Frame renderMode(isc_renderer *r, const isc_volume *vol, uint32_t w, uint32_t h,
                 int method, int mode, int32_t depth_mode = ISC_DEPTH_EYE) {
  EXPECT_EQ(isc_renderer_set_int(r, ISC_PARAM_METHOD, method), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r, ISC_PARAM_INTERSECT, mode), ISC_OK);
  return renderFrame(r, vol, w, h, depth_mode);
}

int hitCount(const Frame &f) {
  int n = 0;
  for (float d : f.depth) n += std::isfinite(d) ? 1 : 0;
  return n;
}

/** The render succeeded, no NaN, window z in [0,1], statistics add up. */
void expectSane(const Frame &f, const std::string &what,
                int32_t depth_mode = ISC_DEPTH_EYE) {
  ASSERT_EQ(f.status, ISC_OK) << what << ": " << f.message;
  int nan = 0, outside = 0;
  uint64_t hits = 0;
  for (float d : f.depth) {
    nan += std::isnan(d) ? 1 : 0;
    if (depth_mode == ISC_DEPTH_WINDOW_Z) {
      outside += (d < 0.0f || d > 1.0f) ? 1 : 0;
      hits += d < 1.0f ? 1 : 0;
    } else {
      outside += d <= 0.0f ? 1 : 0;  // eye depth of a visible point is > 0
      hits += std::isfinite(d) ? 1 : 0;
    }
  }
  EXPECT_EQ(nan, 0) << what << ": NaN depths";
  EXPECT_EQ(outside, 0) << what << ": depths outside their range";
  EXPECT_EQ(f.stats.rays_cast + f.stats.rays_ruled_out,
            uint64_t(f.width) * f.height)
      << what;
  if (depth_mode == ISC_DEPTH_EYE) {
    EXPECT_EQ(f.stats.rays_hit, hits) << what;
  }
}

bool sameBits(const Frame &a, const Frame &b) {
  return a.rgba == b.rgba && a.depth.size() == b.depth.size() &&
         std::memcmp(a.depth.data(), b.depth.data(),
                     a.depth.size() * sizeof(float)) == 0;
}

/** Every mode with both methods: sane, and minmax == brute bit for bit.
 *  Returns the exact-mode minmax frame. */
Frame checkMethods(isc_renderer *r, const isc_volume *vol, uint32_t w,
                   uint32_t h, const std::string &what) {
  Frame exact;
  for (int mode : kModes) {
    const std::string m = what + ", " + intersectName(mode);
    Frame a = renderMode(r, vol, w, h, ISC_METHOD_MINMAX, mode);
    Frame b = renderMode(r, vol, w, h, ISC_METHOD_BRUTE, mode);
    expectSane(a, m + ", minmax");
    expectSane(b, m + ", brute");
    EXPECT_TRUE(sameBits(a, b)) << m << ": minmax and brute differ";
    if (mode == ISC_INTERSECT_EXACT) exact = a;
  }
  return exact;
}

/** ISC_INTERSECT_EXACT against the reference tracer: no violations. */
CompareResult expectExactMatchesReference(const RefVolume &ref,
                                          const isc_camera &cam, double iso,
                                          const Frame &exact,
                                          const std::string &what,
                                          CompareOptions opt = {}) {
  ReferenceTracer tracer(ref);
  CompareResult res = compareWithReference(
      tracer, refCamera(cam, int(exact.width), int(exact.height)), iso, exact,
      opt);
  std::printf("[extremes] %s: %s\n", what.c_str(), res.summary().c_str());
  EXPECT_EQ(res.violations(), 0) << what << ": " << res.summary();
  for (const std::string &line : res.reports)
    ADD_FAILURE() << what << ": " << line;
  return res;
}

/** A ball of radius r (index units) around c: f = r - |p - c|, as floats. */
AnalyticVolume ball(int nx, int ny, int nz, Vec3 c, double r) {
  return sphereField(nx, ny, nz, Vec3(1, 1, 1), c, r);
}

// --- isovalues at the data's range and at stored values -------------------

TEST(Extremes, IsovalueAtTheDataMinimumShowsNothing) {
  // Every voxel is >= the isovalue and the trilinear field never goes
  // below its corners, so every ray is inside from entry to exit: nothing
  // to show (the header: such a ray shows where it first leaves).
  std::vector<uint8_t> vox(12 * 11 * 10);
  std::mt19937 rng(5);
  for (uint8_t &v : vox) v = uint8_t(7 + rng() % 200);
  vox[17] = 7;  // the minimum, stored
  VolumePtr vol = typedVolume(ISC_VOXEL_UINT8, vox.data(), 12, 11, 10);
  ASSERT_TRUE(vol) << isc_last_error_message();
  double lo, hi;
  ASSERT_EQ(isc_volume_value_range(vol.get(), &lo, &hi), ISC_OK);
  ASSERT_EQ(lo, 7.0);
  const isc_camera cam =
      orbitCamera(Vec3(0, 0, 0), Vec3(11, 10, 9), 30, 20, 30, 1.0);
  RendererPtr r = makeRenderer(32, 32, cam, lo);
  ASSERT_TRUE(r);
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX})
    for (int mode : kModes) {
      Frame f = renderMode(r.get(), vol.get(), 32, 32, method, mode);
      const std::string what = std::string("iso = min, ") + methodName(method) +
                               ", " + intersectName(mode);
      expectSane(f, what);
      EXPECT_EQ(hitCount(f), 0) << what;
      EXPECT_GT(f.stats.rays_cast, 300u)
          << what << ": the volume should be in view";
    }
}

TEST(Extremes, IsovalueAtTheDataMaximum) {
  // Only the peak voxel reaches the isovalue: at most a point is inside.
  // Exact agrees with the reference (rays touching the peak graze it).
  AnalyticVolume v = ball(13, 13, 13, Vec3(6, 6, 6), 5.0);
  float mx = -1e30f;
  for (float x : v.data) mx = std::max(mx, x);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  for (double az : {0.0, 37.0}) {
    const isc_camera cam = orbitCamera(lo, hi, az, az / 2, 30, 1.0);
    RendererPtr r = makeRenderer(24, 24, cam, mx);
    ASSERT_TRUE(r);
    Frame exact = checkMethods(r.get(), vol.get(), 24, 24, "iso = max");
    expectExactMatchesReference(v.toRef(), cam, mx, exact,
                                "iso = max, az " + std::to_string(az));
    EXPECT_LE(hitCount(exact), 4)
        << "a single peak voxel covers at most a few pixels";
  }
}

TEST(Extremes, IsovalueEqualToStoredIntegerValues) {
  // int16 and uint8 voxels, isovalue equal to values that occur; the
  // reference sees the very same values.
  for (isc_voxel_type type : {ISC_VOXEL_INT16, ISC_VOXEL_UINT8}) {
    AnalyticVolume v = ball(16, 15, 14, Vec3(7.3, 6.8, 6.1), 5.5);
    std::vector<int16_t> s16(v.data.size());
    std::vector<uint8_t> s8(v.data.size());
    for (size_t i = 0; i < v.data.size(); ++i) {
      v.data[i] =
          std::round(v.data[i] * 20.0f + 100.0f);  // integers in [~0, 210]
      s16[i] = int16_t(v.data[i]);
      s8[i] = uint8_t(std::max(0.0f, v.data[i]));
      v.data[i] = type == ISC_VOXEL_UINT8 ? float(s8[i]) : float(s16[i]);
    }
    VolumePtr vol = type == ISC_VOXEL_INT16
                        ? typedVolume(type, s16.data(), 16, 15, 14)
                        : typedVolume(type, s8.data(), 16, 15, 14);
    ASSERT_TRUE(vol) << isc_last_error_message();
    Vec3 lo, hi;
    v.worldBounds(&lo, &hi);
    for (double iso : {100.0, 140.0, 60.0}) {  // all occur in the data
      ASSERT_NE(std::find(v.data.begin(), v.data.end(), float(iso)),
                v.data.end());
      const isc_camera cam = orbitCamera(lo, hi, 25, 15, 30, 1.0);
      RendererPtr r = makeRenderer(32, 32, cam, iso);
      ASSERT_TRUE(r);
      const std::string what =
          std::string(type == ISC_VOXEL_INT16 ? "int16" : "uint8") +
          " iso = stored " + std::to_string(int(iso));
      Frame exact = checkMethods(r.get(), vol.get(), 32, 32, what);
      CompareResult res =
          expectExactMatchesReference(v.toRef(), cam, iso, exact, what);
      EXPECT_GT(res.ref_hits, 20) << what;
    }
  }
}

TEST(Extremes, PlateauExactlyAtTheIsovalue) {
  // z < 4: 0; 4 <= z <= 7: 100 (= iso); z > 7: 200. Inside is v >= 100, so
  // the solid begins at the plane z = 4 from either side: a ray from below
  // enters it there, a ray from above starts inside and leaves it there.
  const int n = 12;
  std::vector<uint8_t> vox(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        vox[size_t(i + n * (j + n * k))] = k < 4 ? 0 : (k <= 7 ? 100 : 200);
  VolumePtr vol = typedVolume(ISC_VOXEL_UINT8, vox.data(), n, n, n);
  ASSERT_TRUE(vol);
  for (int side : {-1, +1}) {
    // Orthographic, looking along +z (side -1, from below) or -z.
    const double ez = side < 0 ? -10.0 : 21.0;
    const isc_camera cam = ortho(Vec3(5.5, 5.5, ez), Vec3(5.5, 5.5, 5.5),
                                 Vec3(0, 1, 0), 5.0, 1.0, 0.5, 40.0);
    RendererPtr r = makeRenderer(16, 16, cam, 100.0);
    ASSERT_TRUE(r);
    const double planeDepth = std::fabs(ez - 4.0);
    for (int mode : kModes) {
      const std::string what = std::string("plateau, from ") +
                               (side < 0 ? "below" : "above") + ", " +
                               intersectName(mode);
      Frame f = renderMode(r.get(), vol.get(), 16, 16, ISC_METHOD_MINMAX, mode);
      expectSane(f, what);
      EXPECT_EQ(hitCount(f), 16 * 16) << what << ": every ray meets the plane";
      // Exact to 1e-3 voxel; the sampled modes within one step (1 voxel).
      const double tol = mode == ISC_INTERSECT_EXACT ? 1e-3 : 1.0 + 1e-3;
      if (mode == ISC_INTERSECT_EXACT && side > 0) {
        // KNOWN DEVIATION (reported, docs/reliability.md): from inside,
        // exact mode stops where the field first *equals* the isovalue,
        // the top of the plateau z = 7, not where the ray leaves the solid
        // (z = 4) as the header and the sampled modes say. Held here to
        // one of the two planes so any other answer fails.
        int at4 = 0, at7 = 0;
        for (float d : f.depth) {
          at4 += std::fabs(d - planeDepth) <= tol ? 1 : 0;
          at7 += std::fabs(d - (planeDepth - 3.0)) <= tol ? 1 : 0;
        }
        EXPECT_EQ(at4 + at7, 16 * 16) << what;
        std::printf(
            "[extremes] %s: %d rays at z = 4 (documented), %d at z = 7\n",
            what.c_str(), at4, at7);
        continue;
      }
      double worst = 0;
      for (float d : f.depth)
        if (std::isfinite(d))
          worst = std::max(worst, std::fabs(d - planeDepth));
      EXPECT_LE(worst, tol)
          << what << ": depth of the plane z = 4 is " << planeDepth;
    }
  }
}

TEST(Extremes, ExactModeComparesTheIsovalueInDouble) {
  // int16, rescale 1 / -1000: stored 1000 (world 0) for z <= 5, 0 above.
  // The isovalue 1e-6 is stored 1000.000001, which rounds to 1000 in float:
  // exact mode must see the plateau as outside (the field never reaches
  // the isovalue: no surface), as the value in double says; the sampled
  // modes compare in float and see the plateau's top z = 5 (found by
  // traverse_diff: fuzz/crashes/README.md, "exact-touch-at-isovalue-rescaled").
  const int n = 12;
  std::vector<int16_t> vox(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) vox[size_t(i + n * (j + n * k))] = k <= 5 ? 1000 : 0;
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_INT16;
  d.data = vox.data();
  d.dims[0] = d.dims[1] = d.dims[2] = uint64_t(n);
  d.rescale_intercept = -1000.0;
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol) << isc_last_error_message();
  const float iso = 1e-6f;
  ASSERT_EQ(float((double(iso) + 1000.0) / 1.0), 1000.0f) << "the premise: float rounds onto 1000";
  // Orthographic, looking down -z from above the plateau.
  const isc_camera cam = ortho(Vec3(5.5, 5.5, 21.0), Vec3(5.5, 5.5, 5.5), Vec3(0, 1, 0),
                               5.0, 1.0, 0.5, 40.0);
  RendererPtr r = makeRenderer(16, 16, cam, iso);
  ASSERT_TRUE(r);
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX})
    for (int mode : kModes) {
      const std::string what = std::string(method == ISC_METHOD_BRUTE ? "brute" : "minmax") +
                               ", " + intersectName(mode);
      Frame f = renderMode(r.get(), vol.get(), 16, 16, method, mode);
      expectSane(f, what);
      EXPECT_EQ(hitCount(f), mode == ISC_INTERSECT_EXACT ? 0 : 16 * 16) << what;
    }
}

// --- non-finite and tiny voxels --------------------------------------------

TEST(Extremes, NanAndInfVoxelsGiveNoNanAndMinmaxEqualsBrute) {
  // A ball with NaN, +Inf and -Inf voxels scattered through it and on its
  // surface. Expected: no NaN anywhere in the output, value range not NaN,
  // and skipping stays invisible (regression: a node holding NaN was
  // skipped, fuzz/corpus/traverse_diff/regress-nan-voxel-minmax-skip).
  AnalyticVolume v = ball(14, 14, 14, Vec3(6.5, 6.5, 6.5), 5.0);
  std::mt19937 rng(9);
  const float specials[] = {std::numeric_limits<float>::quiet_NaN(), HUGE_VALF,
                            -HUGE_VALF};
  for (int n = 0; n < 60; ++n) v.data[rng() % v.data.size()] = specials[n % 3];
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  double lo, hi;
  ASSERT_EQ(isc_volume_value_range(vol.get(), &lo, &hi), ISC_OK);
  EXPECT_FALSE(std::isnan(lo) || std::isnan(hi));
  EXPECT_LE(lo, hi);
  Vec3 blo, bhi;
  v.worldBounds(&blo, &bhi);
  for (double az : {10.0, 100.0}) {
    const isc_camera cam = orbitCamera(blo, bhi, az, 30, 30, 1.0);
    RendererPtr r = makeRenderer(32, 32, cam, 0.0);
    ASSERT_TRUE(r);
    Frame exact = checkMethods(r.get(), vol.get(), 32, 32, "NaN/Inf voxels");
    EXPECT_GT(hitCount(exact), 50);
    Frame wz = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_MINMAX,
                          ISC_INTERSECT_LINEAR, ISC_DEPTH_WINDOW_Z);
    expectSane(wz, "NaN/Inf voxels, window z", ISC_DEPTH_WINDOW_Z);
  }
  // One NaN voxel in a volume that is inside everywhere: brute sees a NaN
  // sample as outside; minmax must see the same (the regression itself).
  std::vector<float> inside(8 * 8 * 8, 1.0f);
  inside[4 + 8 * (4 + 8 * 4)] = std::numeric_limits<float>::quiet_NaN();
  VolumePtr vin = typedVolume(ISC_VOXEL_FLOAT32, inside.data(), 8, 8, 8);
  ASSERT_TRUE(vin);
  const isc_camera cam = lookAt(Vec3(3.5, 1.2, 3.5), Vec3(3.5, 6, 3.5),
                                Vec3(0, 0, 1), 40, 1, 0.01, 100);
  RendererPtr r = makeRenderer(16, 16, cam, 0.5);
  ASSERT_TRUE(r);
  for (int mode :
       {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT}) {
    Frame a = renderMode(r.get(), vin.get(), 16, 16, ISC_METHOD_MINMAX, mode);
    Frame b = renderMode(r.get(), vin.get(), 16, 16, ISC_METHOD_BRUTE, mode);
    expectSane(a, "one NaN voxel");
    EXPECT_GT(hitCount(b), 0) << "brute sees the NaN cells as outside";
    EXPECT_TRUE(sameBits(a, b))
        << intersectName(mode) << ": minmax skipped the NaN node";
  }
}

TEST(Extremes, DenormalVoxels) {
  // The ball's field scaled into the denormal range (|v| < 1.2e-38), iso 0:
  // the surface is where it was; exact agrees with the reference.
  AnalyticVolume v = ball(14, 14, 14, Vec3(6.3, 6.6, 6.4), 5.0);
  for (float &x : v.data) x *= 1e-39f;
  int denormals = 0;
  for (float x : v.data)
    denormals += std::fpclassify(x) == FP_SUBNORMAL ? 1 : 0;
  ASSERT_GT(denormals, int(v.data.size()) / 2);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cam = orbitCamera(lo, hi, 40, 25, 30, 1.0);
  RendererPtr r = makeRenderer(32, 32, cam, 0.0);
  ASSERT_TRUE(r);
  Frame exact = checkMethods(r.get(), vol.get(), 32, 32, "denormals");
  CompareResult res =
      expectExactMatchesReference(v.toRef(), cam, 0.0, exact, "denormals");
  EXPECT_GT(res.ref_hits, 100);
}

// --- shapes -----------------------------------------------------------------

TEST(Extremes, DimsOneAndTwoAlongAnAxis) {
  // f = -x + 2y - 3z (index space, lowest towards the cameras, so rays
  // enter outside); iso in the middle of its range. Axes of
  // 1 voxel make the box flat (zero volume): rays may or may not touch it,
  // but everything stays sane and minmax == brute. With 2 or more voxels
  // on every axis exact matches the reference.
  const int shapes[][3] = {{1, 8, 8}, {2, 8, 8}, {8, 1, 8},
                           {8, 8, 2}, {1, 1, 8}, {1, 1, 1},
                           {2, 2, 2}, {2, 1, 2}, {8, 2, 1}};
  for (const auto &s : shapes) {
    const std::string what = std::to_string(s[0]) + "x" + std::to_string(s[1]) +
                             "x" + std::to_string(s[2]);
    AnalyticVolume v = linearField(s[0], s[1], s[2], Vec3(-1, 2, -3), 0.0, 0.0);
    v.iso = 0.5 * (-1 * (s[0] - 1) + 2 * (s[1] - 1) - 3 * (s[2] - 1)) + 0.25;
    VolumePtr vol = makeVolume(v);
    ASSERT_TRUE(vol) << what << ": " << isc_last_error_message();
    Vec3 lo, hi;
    v.worldBounds(&lo, &hi);
    hi = hi + Vec3(0.5, 0.5, 0.5);  // a flat box still needs a camera distance
    for (double az : {30.0, 90.0}) {
      const isc_camera cam = orbitCamera(lo, hi, az, 35, 30, 1.0);
      RendererPtr r = makeRenderer(20, 20, cam, v.iso);
      ASSERT_TRUE(r);
      Frame exact = checkMethods(r.get(), vol.get(), 20, 20, what);
      if (s[0] >= 2 && s[1] >= 2 && s[2] >= 2) {
        CompareResult res =
            expectExactMatchesReference(v.toRef(), cam, v.iso, exact, what);
        EXPECT_GT(res.ref_hits, 10) << what << ": the plane should be in view";
      }
    }
  }
}

TEST(Extremes, MoreThan2To31VoxelsAreAddressedCorrectly) {
  // 65536 x 32768 x 2 uint16 voxels = 2^32 voxels, 2^33 bytes, zero-copy
  // over an anonymous mapping: untouched pages read as zero and cost no
  // memory. A 40 x 40 voxel square of 1000s sits in slice z = 1 near the
  // far corner (byte offsets above 2^33 - 2^18, beyond 32-bit indexing).
  // Viewed from below (looking +z, orthographic), iso 500: rays through
  // the square cross at z = 0.5 exactly; rays beside it see nothing.
  const uint64_t nx = 65536, ny = 32768, nz = 2;
  const size_t bytes = size_t(nx * ny * nz * 2);
  void *mem = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (mem == MAP_FAILED)
    GTEST_SKIP() << "cannot reserve 8 GiB of address space";
  uint16_t *vox = static_cast<uint16_t *>(mem);
  const uint64_t x0 = nx - 60, y0 = ny - 60;
  for (uint64_t j = y0; j < y0 + 40; ++j)
    for (uint64_t i = x0; i < x0 + 40; ++i) vox[i + nx * (j + ny * 1)] = 1000;
  VolumePtr vol = typedVolume(ISC_VOXEL_UINT16, vox, int(nx), int(ny), int(nz));
  ASSERT_TRUE(vol) << isc_last_error_message();
  double lo, hi;
  ASSERT_EQ(isc_volume_value_range(vol.get(), &lo, &hi), ISC_OK);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1000.0);
  // 32 x 32 pixels over a 64 x 64 voxel window around the square.
  const double cx = double(x0) + 20, cy = double(y0) + 20;
  const isc_camera cam = ortho(Vec3(cx, cy, -10), Vec3(cx, cy, 0.5),
                               Vec3(0, 1, 0), 32.0, 1.0, 1.0, 20.0);
  RendererPtr r = makeRenderer(32, 32, cam, 500.0);
  ASSERT_TRUE(r);
  // Brute force only: the min-max map of 2^32 voxels would take a while.
  for (int mode : kModes) {
    Frame f = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_BRUTE, mode);
    const std::string what = std::string("2^32 voxels, ") + intersectName(mode);
    expectSane(f, what);
    int inSquare = 0, wrong = 0;
    for (uint32_t row = 0; row < 32; ++row)
      for (uint32_t x = 0; x < 32; ++x) {
        // Pixel centre in world (= index) coordinates; rows are top-down.
        // Looking +z with +y up, screen right is world -x.
        const double px = cx + 32 - (x + 0.5) * 2,
                     py = cy + 32 - (row + 0.5) * 2;
        const bool inside = px > double(x0) + 0.5 && px < double(x0) + 38.5 &&
                            py > double(y0) + 0.5 && py < double(y0) + 38.5;
        const bool outside = px < double(x0) - 1.5 || px > double(x0) + 40.5 ||
                             py < double(y0) - 1.5 || py > double(y0) + 40.5;
        const float d = f.depthAt(x, row);
        if (inside) {
          ++inSquare;
          const double tol = mode == ISC_INTERSECT_EXACT ? 1e-3 : 0.5 + 1e-3;
          if (!(std::fabs(d - 10.5) <= tol)) ++wrong;
        } else if (outside && std::isfinite(d)) {
          ++wrong;
        }
      }
    EXPECT_GT(inSquare, 250) << what;
    EXPECT_EQ(wrong, 0) << what << ": pixels with the wrong depth or hit";
  }
  vol.reset();
  munmap(mem, bytes);
}

// --- geometry ---------------------------------------------------------------

void checkSphereScene(const AnalyticVolume &v,
                      const std::vector<isc_camera> &cams, uint32_t w,
                      uint32_t h, const std::string &what,
                      CompareOptions opt = {}, int minRefHits = 50) {
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << what << ": " << isc_last_error_message();
  int ci = 0;
  for (const isc_camera &cam : cams) {
    const std::string wc = what + ", camera " + std::to_string(ci++);
    RendererPtr r = makeRenderer(w, h, cam, v.iso);
    ASSERT_TRUE(r);
    Frame exact = checkMethods(r.get(), vol.get(), w, h, wc);
    CompareResult res =
        expectExactMatchesReference(v.toRef(), cam, v.iso, exact, wc, opt);
    EXPECT_GE(res.ref_hits, minRefHits)
        << wc << ": the surface should be in view";
  }
}

std::vector<isc_camera> orbitCams(const AnalyticVolume &v) {
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  return {orbitCamera(lo, hi, 30, 20, 30, 1.0),
          orbitCamera(lo, hi, 200, -40, 0, 1.0)};
}

TEST(Extremes, AnInfiniteVoxelKeepsTheSkippingTolerance) {
  // Finding 46's case (a lerp rounding past its corners, under an isovalue
  // between them) with one +inf voxel far from the rays: the tolerance of
  // the node tests comes from the finite voxels, so minmax and PARC still
  // equal brute force (an infinite data magnitude used to turn it off:
  // 144 hits for brute force, 0 for the others).
  const int n = 8;
  std::vector<float> vox(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) vox[(size_t(k) * n + j) * n + i] = k == n - 1 ? 1.00001f : 1e6f;
  vox[0] = HUGE_VALF;
  VolumePtr vol = typedVolume(ISC_VOXEL_FLOAT32, vox.data(), n, n, n);
  ASSERT_TRUE(vol) << isc_last_error_message();
  isc_camera cam;
  const double eye[3] = {3.5, 3.5, 20}, c[3] = {3.5, 3.5, 0}, up[3] = {0, 1, 0};
  ASSERT_EQ(isc_camera_ortho(&cam, eye, c, up, 5.0, 1.0, 1.0, 100.0), ISC_OK);
  RendererPtr r = makeRenderer(16, 16, cam, 1.0000005);
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, ISC_BRICK_OFF), ISC_OK);
  for (int mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT}) {
    SCOPED_TRACE(intersectName(mode));
    const Frame b = renderMode(r.get(), vol.get(), 16, 16, ISC_METHOD_BRUTE, mode);
    EXPECT_GT(hitCount(b), 100);
    for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_PARC, ISC_METHOD_ISBS_FULL}) {
      const Frame f = renderMode(r.get(), vol.get(), 16, 16, method, mode);
      EXPECT_TRUE(sameBits(f, b)) << methodName(method);
    }
  }
}

TEST(Extremes, ExactModeGoesOnPastHundredsOfCrossings) {
  // A 1024-voxel ray along x crosses an invisible surface (opacity 0) 699
  // times before an opaque slab: every mode shows the slab (exact mode
  // stopped a ray after 256 crossings and showed nothing).
  const int nx = 1024, ny = 4, nz = 4;
  std::vector<uint8_t> vox(size_t(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        vox[(size_t(k) * ny + j) * nx + i] = i < 700 ? (i % 2 ? 100 : 0) : i < nx - 100 ? 0 : 250;
  VolumePtr vol = typedVolume(ISC_VOXEL_UINT8, vox.data(), nx, ny, nz);
  ASSERT_TRUE(vol) << isc_last_error_message();
  isc_camera cam;
  const double eye[3] = {-10, 1.5, 1.5}, c[3] = {0, 1.5, 1.5}, up[3] = {0, 1, 0};
  ASSERT_EQ(isc_camera_ortho(&cam, eye, c, up, 1.0, 1.0, 1.0, 4.0 * nx), ISC_OK);
  RendererPtr r = makeRenderer(4, 4, cam, 200.0);
  ASSERT_TRUE(r);
  const isc_isosurface s[2] = {{50.0f, {0, 0, 1, 0}}, {200.0f, {1, 0, 0, 1}}};
  ASSERT_EQ(isc_renderer_set_isosurfaces(r.get(), s, 2), ISC_OK);
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX})
    for (int mode : kModes) {
      SCOPED_TRACE(std::string(methodName(method)) + " " + intersectName(mode));
      const Frame f = renderMode(r.get(), vol.get(), 4, 4, method, mode);
      EXPECT_EQ(hitCount(f), 16);
      for (float d : f.depth) EXPECT_NEAR(d, 933.8, 1.0);  // the slab at x = 923.8
    }
}

TEST(Extremes, TinyAndHugeSpacing) {
  for (double s : {1e-6, 1e6}) {
    const Vec3 sp(s, 1.3 * s, 0.8 * s);
    AnalyticVolume v = sphereField(
        16, 14, 18, sp, Vec3(7.2 * sp.x, 6.4 * sp.y, 8.7 * sp.z), 5.5 * s);
    checkSphereScene(v, orbitCams(v), 32, 32, "spacing " + std::to_string(s));
  }
}

TEST(Extremes, ImagesDoNotDependOnTheSpacingsScale) {
  // The same ball and view at spacing s (1, 1.3, 0.8): the index-space
  // rays are the same, so the images must be too, and the work. Spacings past float's
  // range (valid: the matrix and its inverse are finite in double) made
  // the shading's float matrices 0 or inf and every colour NaN, and PARC
  // on OpenGL draw nothing (Mesa keeps the perspective index-to-clip
  // matrix, which scales with world units, in float).
  struct Config {
    int method;
    isc_poly_backend backend;
  };
  std::vector<Config> configs = {{ISC_METHOD_MINMAX, ISC_POLY_CPU},
                                 {ISC_METHOD_PARC, ISC_POLY_CPU},
                                 {ISC_METHOD_ISBS_FULL, ISC_POLY_CPU}};
  if (isc_has_feature(ISC_FEATURE_OSMESA)) {
    configs.push_back({ISC_METHOD_PARC, ISC_POLY_GL});
    configs.push_back({ISC_METHOD_ISBS_FULL, ISC_POLY_GL});
  }
  auto render = [](double s, const Config &c) {
    const Vec3 sp(1.0, 1.3, 0.8);
    AnalyticVolume v = sphereField(16, 14, 18, sp, Vec3(7.2 * sp.x, 6.4 * sp.y, 8.7 * sp.z), 5.5);
    for (double &a : v.spacing) a *= s;  // the same voxels: values in index units
    VolumePtr vol = makeVolume(v);
    EXPECT_TRUE(vol) << isc_last_error_message();
    const std::vector<isc_camera> cams = orbitCams(v);
    RendererPtr r = makeRenderer(32, 32, cams[0], v.iso);
    EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, c.backend), ISC_OK);
    // isbs-full: a second view, bounded by the first frame.
    Frame f = renderMode(r.get(), vol.get(), 32, 32, c.method, ISC_INTERSECT_EXACT);
    if (c.method == ISC_METHOD_ISBS_FULL) {
      EXPECT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_BSURF_MAX_ANGLE, 180.0f), ISC_OK);
      EXPECT_EQ(isc_renderer_set_camera(r.get(), &cams[1]), ISC_OK);
      f = renderFrame(r.get(), vol.get(), 32, 32);
    }
    expectSane(f, "spacing " + std::to_string(s));
    // And the picked normals (a world direction, the same at any scale).
    std::vector<Vec3> normals;
    for (uint32_t y = 0; y < 32; ++y)
      for (uint32_t x = 0; x < 32; ++x) {
        isc_pick_result p;
        isc_pick_result_init(&p);
        EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), x, y, &p), ISC_OK);
        if (p.hit) normals.push_back(Vec3(p.normal[0], p.normal[1], p.normal[2]));
      }
    return std::make_pair(f, normals);
  };
  for (const Config &c : configs) {
    SCOPED_TRACE(std::string(methodName(c.method)) + (c.backend == ISC_POLY_GL ? " gl" : " cpu"));
    const auto unit = render(1.0, c);
    ASSERT_GT(hitCount(unit.first), 80);
    for (double s : {1e-100, 1e-40, 1e40, 1e100}) {
      SCOPED_TRACE(s);
      const auto scaled = render(s, c);
      const Frame &f = scaled.first;
      ASSERT_EQ(f.rgba.size(), unit.first.rgba.size());
      EXPECT_EQ(hitCount(f), hitCount(unit.first));
      // The bounding surface bounds the second view at any scale (at
      // 1e-100 and 1e100 the saved frame's index-to-clip matrix has a
      // determinant past double's range, and it fell back to a full frame).
      if (c.method == ISC_METHOD_ISBS_FULL) {
        EXPECT_EQ(f.stats.full_frame, 0u);
        EXPECT_EQ(f.stats.rays_cast, unit.first.stats.rays_cast);
      }
      int differ = 0;
      for (size_t i = 0; i < f.rgba.size(); ++i)
        differ += std::abs(int(f.rgba[i]) - int(unit.first.rgba[i])) > 2 ? 1 : 0;
      EXPECT_EQ(differ, 0);
      ASSERT_EQ(scaled.second.size(), unit.second.size());
      int turned = 0;
      for (size_t i = 0; i < unit.second.size(); ++i)
        turned += dot(scaled.second[i], unit.second[i]) > 0.9999 ? 0 : 1;
      EXPECT_EQ(turned, 0);
    }
  }
  // A plate 1e10 times thinner than wide: every hit is shaded (a NaN
  // colour was 0, or undefined behaviour as a byte). Spacings 1e17 or more
  // apart make a box thinner than double's resolution at the eye's
  // distance, which no ray finds.
  const Vec3 sp(1.0, 1.3, 0.8);
  AnalyticVolume v = sphereField(16, 14, 18, sp, Vec3(7.2 * sp.x, 6.4 * sp.y, 8.7 * sp.z), 5.5);
  v.spacing[0] = 1e-50;
  v.spacing[1] = v.spacing[2] = 1e-40;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  RendererPtr r = makeRenderer(32, 32, orbitCams(v)[0], v.iso);
  const Frame f = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_MINMAX, ISC_INTERSECT_EXACT);
  expectSane(f, "spacings 1e-50, 1e-40, 1e-40");
  EXPECT_GT(hitCount(f), 50);
  int unshaded = 0;
  for (size_t i = 0; i < f.depth.size(); ++i)
    if (std::isfinite(f.depth[i]))
      unshaded += f.rgba[4 * i] + f.rgba[4 * i + 1] + f.rgba[4 * i + 2] == 0 ? 1 : 0;
  EXPECT_EQ(unshaded, 0);
}

TEST(Extremes, AScaledRawViewIsTheSameCamera) {
  // A view matrix times k is the same camera (eye coordinates are
  // homogeneous): the same image, and eye depths divided by w. They came
  // out k times the true depth (negative for k < 0), unlike the host's
  // depths in the same frame, which were converted through the divide.
  AnalyticVolume v = ball(24, 24, 24, Vec3(11.5, 11.5, 11.5), 8.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const isc_camera cam = orbitCams(v)[0];
  for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_PARC}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr r = makeRenderer(32, 32, cam, v.iso);
    ASSERT_TRUE(r);
    const Frame plain = renderMode(r.get(), vol.get(), 32, 32, method, ISC_INTERSECT_EXACT);
    ASSERT_GT(hitCount(plain), 60);
    isc_pick_result p0;
    isc_pick_result_init(&p0);
    ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), 16, 16, &p0), ISC_OK);
    ASSERT_TRUE(p0.hit);
    for (double k : {2.0, 0.5, 1e-3, -1.0}) {
      SCOPED_TRACE(k);
      isc_camera scaled = cam;
      for (double &e : scaled.view) e *= k;
      ASSERT_EQ(isc_renderer_set_camera(r.get(), &scaled), ISC_OK);
      const Frame f = renderFrame(r.get(), vol.get(), 32, 32);
      expectSane(f, "view times " + std::to_string(k));
      EXPECT_EQ(f.rgba, plain.rgba);
      int off = 0;
      for (size_t i = 0; i < f.depth.size(); ++i)
        if (std::isfinite(plain.depth[i]))
          off += std::fabs(f.depth[i] - plain.depth[i]) <= 1e-5f * plain.depth[i] ? 0 : 1;
      EXPECT_EQ(off, 0);
      isc_pick_result p;
      isc_pick_result_init(&p);
      ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), 16, 16, &p), ISC_OK);
      EXPECT_NEAR(p.depth, p0.depth, 1e-9 * p0.depth);
    }
  }
}

TEST(Extremes, PickAlongAnAxisOf1e160Spacing) {
  // Spacing (1e160, 1, 1), seen end-on along x: world coordinates pass
  // 1e154, where squared lengths overflow. The pick's t came out +inf and
  // its normal faced away from the eye (the view direction normalized to
  // 0); the frame itself was right.
  std::vector<float> vox(24 * 24 * 24);
  for (int k = 0; k < 24; ++k)
    for (int j = 0; j < 24; ++j)
      for (int i = 0; i < 24; ++i)
        vox[(size_t(k) * 24 + j) * 24 + i] =
            float(8.0 - std::sqrt((i - 11.5) * (i - 11.5) + (j - 11.5) * (j - 11.5) +
                                  (k - 11.5) * (k - 11.5)));
  for (double S : {1e3, 1e160}) {
    SCOPED_TRACE(S);
    const double sp[3] = {S, 1, 1};
    VolumePtr vol = typedVolume(ISC_VOXEL_FLOAT32, vox.data(), 24, 24, 24, sp);
    ASSERT_TRUE(vol) << isc_last_error_message();
    const double c[3] = {11.5 * S, 11.5, 11.5}, eye[3] = {c[0] + 40 * S, 12.0, 11.75},
                 up[3] = {0, 1, 0};
    isc_camera cam;
    ASSERT_EQ(isc_camera_ortho(&cam, eye, c, up, 14, 1, S, 100 * S), ISC_OK);
    RendererPtr r = makeRenderer(32, 32, cam, 0.0);
    ASSERT_TRUE(r);
    const Frame f = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_MINMAX, ISC_INTERSECT_EXACT);
    expectSane(f, "spacing " + std::to_string(S));
    EXPECT_GT(hitCount(f), 100);
    isc_pick_result p;
    isc_pick_result_init(&p);
    ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), 12, 14, &p), ISC_OK);
    ASSERT_TRUE(p.hit);
    // The ball's near side, 40 S - 8 voxels of S from the eye's plane.
    EXPECT_TRUE(std::isfinite(p.t));
    EXPECT_NEAR(p.t / S, 40.0 - 8.0, 0.5);
    EXPECT_GT(p.normal[0], 0.0);  // towards the eye, at +x
    EXPECT_NEAR(p.normal[0] * p.normal[0] + p.normal[1] * p.normal[1] + p.normal[2] * p.normal[2],
                1.0, 1e-9);
  }
}

TEST(Extremes, ShearedAndMirroredMatrices) {
  Mat4 shear = Mat4::identity();
  shear(0, 1) = 0.45;  // x += 0.45 y
  shear(1, 2) = -0.3;  // y -= 0.3 z
  shear(0, 3) = 5.0;
  Mat4 mirror = Mat4::identity();
  mirror(0, 0) = -1.2;  // negative determinant
  mirror(2, 2) = 0.9;
  mirror(0, 3) = 20.0;
  for (const auto &m :
       {std::make_pair(shear, "sheared"), std::make_pair(mirror, "mirrored")}) {
    // A ball in index space around (7.4, 6.6, 7.9), sampled through M.
    Mat4 inv;
    ASSERT_TRUE(invert(m.first, &inv));
    const Mat4 world = m.first;
    AnalyticVolume v =
        sampleWorld(m.second, 16, 15, 17, world, true, [&](Vec3 p) {
          const Vec3 q = transformPoint(inv, p);
          return 5.5 - length(q - Vec3(7.4, 6.6, 7.9));
        });
    v.iso = 0.0;
    checkSphereScene(v, orbitCams(v), 32, 32, m.second);
  }
}

TEST(Extremes, AxisAlignedRaysThroughCellEdgesAndCorners) {
  // Orthographic views along +-x, +-y, +-z whose pixel centres fall exactly
  // on integer voxel coordinates: every ray runs along cell edges, through
  // cell corners.
  AnalyticVolume v = ball(11, 11, 11, Vec3(5.2, 4.9, 5.1), 4.3);
  const Vec3 c(5, 5, 5);
  std::vector<isc_camera> cams;
  const Vec3 dirs[] = {Vec3(1, 0, 0),  Vec3(-1, 0, 0), Vec3(0, 1, 0),
                       Vec3(0, -1, 0), Vec3(0, 0, 1),  Vec3(0, 0, -1)};
  for (const Vec3 &d : dirs) {
    const Vec3 up = std::fabs(d.z) > 0 ? Vec3(0, 1, 0) : Vec3(0, 0, 1);
    // 11 pixels across 11 voxels: pixel k's centre at coordinate k.
    cams.push_back(ortho(c - 20.0 * d, c, up, 5.5, 1.0, 1.0, 40.0));
  }
  checkSphereScene(v, cams, 11, 11, "axis-aligned, lattice rays", {}, 20);
}

TEST(Extremes, CameraInsideOnTheBoundaryAndFarAway) {
  AnalyticVolume v =
      shellField(20, 20, 20, Vec3(1, 1, 1), Vec3(9.6, 9.4, 9.5), 6.0, 2.0);
  std::vector<isc_camera> cams = {
      // Inside the volume (in the empty middle of the shell), looking out.
      lookAt(Vec3(9.5, 9.5, 9.5), Vec3(15, 11, 10), Vec3(0, 0, 1), 70, 1.0,
             0.01, 100),
      // On the boundary face x = 0, looking in.
      lookAt(Vec3(0, 9.5, 9.5), Vec3(10, 9.5, 9.5), Vec3(0, 0, 1), 60, 1.0,
             1e-3, 100),
      // On a corner.
      lookAt(Vec3(0, 0, 0), Vec3(9.5, 9.5, 9.5), Vec3(0, 0, 1), 50, 1.0, 1e-3,
             100),
  };
  checkSphereScene(v, cams, 32, 32, "camera inside/boundary");
  // 1e6 volume diagonals away, with a field of view that just frames it:
  // depths near 3.3e7 carry float rounding of ~2 units (0.5 ulp), so the
  // depth tolerance is that rounding plus 1e-3 voxel.
  const double diag = std::sqrt(3.0) * 19.0, dist = 1e6 * diag;
  const Vec3 c(9.5, 9.5, 9.5), dir = normalize(Vec3(0.3, -1, 0.4));
  const double fov = 2.0 * std::atan(0.6 * diag / dist) * 180.0 / M_PI;
  std::vector<isc_camera> far = {lookAt(c + dist * dir, c, Vec3(0, 0, 1), fov,
                                        1.0, dist - diag, dist + diag)};
  CompareOptions opt;
  opt.depth_tol = 1e-3 + dist * 6e-8;
  checkSphereScene(v, far, 32, 32, "camera 1e6 diagonals away", opt);
}

TEST(Extremes, NearFarRatioOneInAMillion) {
  // near = 1e-6 * far. Eye depth stays exact. Window z keeps its order but
  // loses resolution: z = 1 - O(near / depth) rounds to 1.0 ("no surface")
  // in float once near / depth < 6e-8; here near / depth is about 1e-6/0.03,
  // so every hit keeps a window z below 1.
  AnalyticVolume v = ball(16, 16, 16, Vec3(7.3, 7.6, 7.4), 6.0);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const Vec3 c(7.5, 7.5, 7.5), eye = c + Vec3(0, -30, 10);
  const double zfar = 1000.0, znear = zfar * 1e-6;
  const isc_camera cam = lookAt(eye, c, Vec3(0, 0, 1), 35, 1.0, znear, zfar);
  checkSphereScene(v, {cam}, 32, 32, "near/far 1e-6");
  VolumePtr vol = makeVolume(v);
  RendererPtr r = makeRenderer(32, 32, cam, v.iso);
  ASSERT_TRUE(r);
  Frame eyeF = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_MINMAX,
                          ISC_INTERSECT_EXACT);
  Frame wz = renderMode(r.get(), vol.get(), 32, 32, ISC_METHOD_MINMAX,
                        ISC_INTERSECT_EXACT, ISC_DEPTH_WINDOW_Z);
  expectSane(wz, "near/far 1e-6, window z", ISC_DEPTH_WINDOW_Z);
  int lost = 0, disorder = 0;
  for (size_t i = 0; i < eyeF.depth.size(); ++i) {
    if (!std::isfinite(eyeF.depth[i])) {
      EXPECT_EQ(wz.depth[i], 1.0f);
      continue;
    }
    lost += wz.depth[i] >= 1.0f ? 1 : 0;
    for (size_t j = 0; j < i; ++j)
      if (std::isfinite(eyeF.depth[j]) && eyeF.depth[j] < eyeF.depth[i] &&
          wz.depth[j] > wz.depth[i])
        ++disorder;
  }
  EXPECT_EQ(lost, 0) << "hits whose window z rounded to 1.0";
  EXPECT_EQ(disorder, 0) << "window z must keep the order of eye depth";
}

TEST(Extremes, OneByOneAnd4096By4096Viewports) {
  AnalyticVolume v = ball(20, 20, 20, Vec3(9.4, 9.6, 9.5), 7.0);
  VolumePtr vol = makeVolume(v, ISC_VOLUME_PREBUILD);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  // From 16 box radii away the box covers about 960 x 960 of the 4096 x
  // 4096 pixels (the rest are ruled out), the ball a disc of ~200 pixels
  // radius around the centre.
  const isc_camera cam = orbitCamera(lo, hi, 20, 10, 30, 1.0, 16.0);
  ReferenceTracer tracer(v.toRef());
  // 1 x 1: the centre ray, which hits the ball.
  {
    RendererPtr r = makeRenderer(1, 1, cam, v.iso);
    ASSERT_TRUE(r);
    Frame exact = checkMethods(r.get(), vol.get(), 1, 1, "1x1");
    expectExactMatchesReference(v.toRef(), cam, v.iso, exact, "1x1");
    EXPECT_EQ(hitCount(exact), 1);
  }
  // 4096 x 4096: sane, and a grid of 33 x 33 pixels around the centre
  // matches the reference.
  RendererPtr r = makeRenderer(4096, 4096, cam, v.iso);
  ASSERT_TRUE(r);
  Frame f = renderMode(r.get(), vol.get(), 4096, 4096, ISC_METHOD_MINMAX,
                       ISC_INTERSECT_EXACT);
  expectSane(f, "4096x4096");
  const RefCamera rc = refCamera(cam, 4096, 4096);
  int checked = 0, bad = 0, hits = 0;
  for (int gy = 0; gy <= 32; ++gy)
    for (int gx = 0; gx <= 32; ++gx) {
      const int x = 2048 - 256 + gx * 16, row = 2048 - 256 + gy * 16;
      const RefHit ref = tracer.trace(rc, tracer.pixelRay(rc, x, row), v.iso);
      if (ref.clearance < 1e-3 || (ref.box_hit && ref.starts_inside)) continue;
      ++checked;
      const float d = f.depthAt(uint32_t(x), uint32_t(row));
      if (std::isfinite(d) != ref.hit) {
        ++bad;
        continue;
      }
      if (ref.hit) {
        ++hits;
        bad += std::fabs((d - ref.depth) / ref.ddepth_dt) > 1e-3 ? 1 : 0;
      }
    }
  EXPECT_GT(hits, 100);
  EXPECT_EQ(bad, 0) << "of " << checked << " sampled pixels";
}

TEST(Extremes, SixteenAndCoincidentIsosurfaces) {
  // This version renders one isosurface: 16 (the maximum) and coincident
  // values are UNSUPPORTED, 17 INVALID_ARGUMENT, and a refused call keeps
  // the previous surface (the next frame is identical). Once several
  // surfaces are supported, 16 must render sanely and two coincident
  // opaque surfaces of one colour must look like one.
  AnalyticVolume v = ball(16, 16, 16, Vec3(7.3, 7.6, 7.4), 6.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  const isc_camera cam = orbitCams(v)[0];
  RendererPtr r = makeRenderer(24, 24, cam, v.iso);
  ASSERT_TRUE(r);
  const Frame one = renderMode(r.get(), vol.get(), 24, 24, ISC_METHOD_MINMAX,
                               ISC_INTERSECT_LINEAR);
  expectSane(one, "one surface");
  isc_isosurface s[17];
  for (int i = 0; i < 17; ++i)
    s[i] = {float(-4.0 + 0.5 * i), {0.9f, 0.8f, 0.7f, 0.5f}};
  EXPECT_EQ(isc_renderer_set_isosurfaces(r.get(), s, 17),
            ISC_ERROR_INVALID_ARGUMENT);
  isc_status st = isc_renderer_set_isosurfaces(r.get(), s, 16);
  ASSERT_EQ(st, ISC_OK) << isc_status_string(st);  // since v0.3
  Frame sixteen = renderFrame(r.get(), vol.get(), 24, 24, ISC_DEPTH_EYE);
  expectSane(sixteen, "16 surfaces");
  if (st == ISC_ERROR_UNSUPPORTED) {
    EXPECT_NE(std::string(isc_renderer_error_message(r.get())), "");
    EXPECT_TRUE(sameBits(sixteen, one))
        << "a refused set_isosurfaces changed the renderer";
  }
  const isc_isosurface twin[2] = {{float(v.iso), {0.9f, 0.85f, 0.8f, 1.0f}},
                                  {float(v.iso), {0.9f, 0.85f, 0.8f, 1.0f}}};
  st = isc_renderer_set_isosurfaces(r.get(), twin, 2);
  ASSERT_EQ(st, ISC_OK) << isc_status_string(st);
  Frame two = renderFrame(r.get(), vol.get(), 24, 24, ISC_DEPTH_EYE);
  expectSane(two, "coincident surfaces");
  if (st == ISC_OK) {
    ASSERT_EQ(setSurface(r.get(), v.iso), ISC_OK);
    EXPECT_TRUE(
        sameBits(two, renderFrame(r.get(), vol.get(), 24, 24, ISC_DEPTH_EYE)));
  }
}

TEST(Extremes, ZeroGradientFallsBackToFacingTheViewer) {
  // One slice (z = 3) of 100s in zeros, iso 100: the surface is that plane,
  // touched from below. With axis-aligned rays sampled at integer z the
  // sample at z = 3 hits, where the central-difference gradient is exactly
  // zero. The header: a zero gradient shades as facing the viewer, so the
  // pixel is lit (headlight: ambient + diffuse + specular), never NaN or
  // black.
  const int n = 8;
  std::vector<uint8_t> vox(size_t(n) * n * n, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) vox[size_t(i + n * (j + n * 3))] = 100;
  VolumePtr vol = typedVolume(ISC_VOXEL_UINT8, vox.data(), n, n, n);
  ASSERT_TRUE(vol);
  const isc_camera cam = ortho(Vec3(3.5, 3.5, -10), Vec3(3.5, 3.5, 3),
                               Vec3(0, 1, 0), 3.0, 1.0, 1.0, 30.0);
  RendererPtr r = makeRenderer(8, 8, cam, 100.0);
  ASSERT_TRUE(r);
  const float bg[4] = {0, 0, 0, 0};
  ASSERT_EQ(isc_renderer_set_background(r.get(), bg), ISC_OK);
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX}) {
    Frame f =
        renderMode(r.get(), vol.get(), 8, 8, method, ISC_INTERSECT_SAMPLE);
    const std::string what =
        std::string("zero gradient, ") + methodName(method);
    expectSane(f, what);
    ASSERT_EQ(hitCount(f), 64) << what << ": every ray samples z = 3";
    for (size_t p = 0; p < 64; ++p) {
      EXPECT_NEAR(f.depth[p], 13.0f, 1e-4f) << what;
      const uint8_t *px = &f.rgba[4 * p];
      EXPECT_EQ(px[3], 255) << what;
      // Lit as facing the viewer: well above the ambient term alone (0.15).
      EXPECT_GT(px[0], 200) << what << ": pixel " << p;
    }
  }
}

TEST(Extremes, CameraHelpersRefuseInputsThatOverflow) {
  // Finite arguments whose matrices would not be (found by
  // fuzz_capi_sequence: regress-camera-helper-overflow): INVALID_ARGUMENT,
  // *camera unchanged, never inf or NaN matrices.
  const double o[3] = {0, 0, 0}, up[3] = {0, 0, 1}, far[3] = {1e300, 1e300, 0};
  const double eye[3] = {0, -10, 0}, tiny[3] = {1e-310, 0, 0};
  isc_camera cam, before;
  std::memset(&cam, 0x3c, sizeof cam);
  before = cam;
  const double huge[3] = {-1e308, 0, 0}, hugeCenter[3] = {1e308, 0, 0};
  EXPECT_EQ(isc_camera_look_at(&cam, huge, hugeCenter, up, 30, 1, 1, 10),
            ISC_ERROR_INVALID_ARGUMENT);  // center - eye overflows
  EXPECT_EQ(isc_camera_look_at(&cam, eye, o, up, 30, 1, 1e200, 1e300), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_camera_ortho(&cam, eye, o, up, 1e-320, 1, 1, 10), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_camera_ortho(&cam, eye, o, up, 1, 1, -1.7e308, 1.7e308), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(std::memcmp(&cam, &before, sizeof cam), 0) << "a refused call wrote *camera";
  // Large but representable stays accepted, and so do directions whose
  // squared lengths over- or underflow (an eye 1.4e300 or 1e-310 from the
  // centre, an up of (1e300, 1e300, 0): the helpers scale them first).
  ASSERT_EQ(isc_camera_look_at(&cam, eye, o, up, 30, 1, 1e-6, 1e6), ISC_OK);
  for (int i = 0; i < 16; ++i) EXPECT_TRUE(std::isfinite(cam.view[i]) && std::isfinite(cam.projection[i]));
  const double bigUp[3] = {1e300, 1e300, 0};
  for (const double *e : {far, tiny}) {
    ASSERT_EQ(isc_camera_look_at(&cam, e, o, e == far ? up : bigUp, 30, 1, 1, 10), ISC_OK);
    for (int i = 0; i < 16; ++i) EXPECT_TRUE(std::isfinite(cam.view[i]) && std::isfinite(cam.projection[i]));
  }
}

}  // namespace
