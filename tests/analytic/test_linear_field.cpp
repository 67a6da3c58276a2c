/**
 * \file test_linear_field.cpp
 * \brief A linear field: its trilinear isosurface is exactly a plane, so the
 *        exact mode must reproduce the closed-form depth to 1e-4 voxel.
 *
 * f(i,j,k) = 0.25 i - 0.125 j + k + 0.5 (dyadic coefficients: stored
 * exactly in float32), iso 12.3: the plane k = 11.8 - 0.25 i + 0.125 j
 * crosses the 33x29x25 box between k = 3.8 and 15.3. Seen from below
 * (k < 0), every ray enters through the k = 0 face, which lies outside.
 */
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>

#include "analytic_util.h"
#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

const Vec3 kA(0.25, -0.125, 1.0);
const double kB = 0.5;
const float kIso = 12.3f;

struct CameraCase {
  const char *name;
  isc_camera cam;
};

std::vector<CameraCase> cameras(double aspect) {
  std::vector<CameraCase> c;
  c.push_back({"perspective from below, inside the xy extent",
               lookAt({16, 14, -40}, {16, 14, 10}, {0, 1, 0}, 50, aspect, 1, 200)});
  c.push_back({"oblique perspective from below",
               lookAt({-25, -20, -30}, {16, 14, 10}, {0, 0, 1}, 60, aspect, 1, 300)});
  c.push_back({"oblique orthographic from below",
               ortho({40, -10, -35}, {16, 14, 10}, {0, 0, 1}, 25, aspect, 1, 300)});
  // Rays exactly along +k; pixel centres at x, y = 0.5, 1.0, 1.5, ...:
  // through cell centres, faces and edges (direction components are zero).
  c.push_back({"orthographic along +k through cell edges",
               ortho({16.25, 14.25, -40}, {16.25, 14.25, 10}, {0, 1, 0}, 16, aspect, 1, 200)});
  return c;
}

// Distance from an index-space point to the surface of the box [0,n-1]^3.
double distanceToBoxSurface(const int *n, Vec3 p) {
  double inside = 1e300, outside2 = 0;
  bool in = true;
  for (int a = 0; a < 3; ++a) {
    double lo = 0, hi = n[a] - 1;
    if (p[a] < lo) { in = false; outside2 += (lo - p[a]) * (lo - p[a]); }
    else if (p[a] > hi) { in = false; outside2 += (p[a] - hi) * (p[a] - hi); }
    else inside = std::min(inside, std::min(p[a] - lo, hi - p[a]));
  }
  return in ? inside : std::sqrt(outside2);
}

class LinearField : public ::testing::Test {
 protected:
  void SetUp() override {
    vol_ = linearField(33, 29, 25, kA, kB, kIso);
    handle_ = makeVolume(vol_);
    ASSERT_TRUE(handle_) << isc_last_error_message();
    r_.reset(isc_renderer_create(kW, kH));
    ASSERT_TRUE(r_) << isc_last_error_message();
    ASSERT_EQ(setSurface(r_.get(), kIso), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_THREADS, 1), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT), ISC_OK);
  }
  static constexpr uint32_t kW = 64, kH = 64;
  AnalyticVolume vol_;
  VolumePtr handle_;
  RendererPtr r_;
};

TEST_F(LinearField, ExactMatchesThePlaneTo1e4Voxel) {
  ReferenceTracer tracer(vol_.toRef());
  const double iso = kIso;
  for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE}) {
    ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_METHOD, method), ISC_OK);
    for (const CameraCase &cc : cameras(double(kW) / kH)) {
      SCOPED_TRACE(std::string(cc.name) + ", method " + methodName(method));
      ASSERT_EQ(isc_renderer_set_camera(r_.get(), &cc.cam), ISC_OK);
      Frame eye = renderFrame(r_.get(), handle_.get(), kW, kH, ISC_DEPTH_EYE);
      ASSERT_EQ(eye.status, ISC_OK) << eye.message;
      Frame wz = renderFrame(r_.get(), handle_.get(), kW, kH, ISC_DEPTH_WINDOW_Z);
      ASSERT_EQ(wz.status, ISC_OK) << wz.message;
      expectConsistentStats(eye);
      RefCamera cam = refCamera(cc.cam, kW, kH);
      Mat4 pv = cam.proj * cam.view;

      int hits = 0, excused = 0, startsInside = 0, badMask = 0, badDepth = 0, badWz = 0;
      double maxErr = 0, maxWzErr = 0;
      for (uint32_t row = 0; row < kH; ++row)
        for (uint32_t x = 0; x < kW; ++x) {
          RefRay ray = tracer.pixelRay(cam, x, row);
          RefHit ref = tracer.trace(cam, ray, iso);
          float d = eye.depthAt(x, row);
          float w = wz.depthAt(x, row);
          bool lib = std::isfinite(d);
          // The closed form on the unclipped ray.
          double ad = dot(kA, ray.d);
          double tStar = (iso - kB - dot(kA, ray.o)) / ad;
          Vec3 pStar = ray.o + ray.d * tStar;
          if (ref.box_hit && ref.starts_inside) {
            ++startsInside;
            continue;
          }
          // Marginal pixels: the plane meets the ray within 1e-4 voxel of the
          // box surface, or the ray enters within 1e-4 voxel of the plane.
          bool marginal = distanceToBoxSurface(vol_.dims, pStar) < 1e-4 ||
                          (ref.box_hit && std::fabs(ref.g_entry) / length(kA) < 1e-4);
          if (lib != ref.hit) {
            if (marginal) { ++excused; continue; }
            if (badMask++ < 5)
              ADD_FAILURE() << "mask differs at (" << x << "," << row << "): library "
                            << (lib ? "hit" : "miss") << ", reference "
                            << (ref.hit ? "hit" : "miss") << " (closed-form t " << tStar
                            << " in [" << ray.t_enter << "," << ray.t_exit << "], box "
                            << ref.box_hit << ")";
            continue;
          }
          if (!lib) {
            if (w != 1.0f && badWz++ < 5)
              ADD_FAILURE() << "window z of a miss must be 1.0, got " << w << " at (" << x
                            << "," << row << ")";
            if (!(std::isinf(d) && d > 0) && badDepth++ < 5)
              ADD_FAILURE() << "eye depth of a miss must be +inf, got " << d;
            continue;
          }
          ++hits;
          double depthStar = tracer.eyeDepth(cam, pStar);
          double err = (double(d) - depthStar) / ref.ddepth_dt;
          maxErr = std::max(maxErr, std::fabs(err));
          if (std::fabs(err) > 1e-4 && badDepth++ < 5)
            ADD_FAILURE() << "eye depth at (" << x << "," << row << "): library " << d
                          << ", plane " << depthStar << ", error " << err
                          << " voxel (limit 1e-4); reference " << ref.depth;
          // Window z: the projection of the library's own eye depth.
          double tLib = tStar + (double(d) - depthStar) / ref.ddepth_dt;
          Vec3 pw = transformPoint(vol_.indexToWorld(), ray.o + ray.d * tLib);
          double v[4] = {pw.x, pw.y, pw.z, 1.0}, clip[4];
          mul4(pv, v, clip);
          double wzExpected = 0.5 * clip[2] / clip[3] + 0.5;
          // Allowed: float rounding of z, plus what 1e-4 voxel of travel
          // changes it by.
          Vec3 pw2 = transformPoint(vol_.indexToWorld(), ray.o + ray.d * (tLib + 1e-4));
          double v2[4] = {pw2.x, pw2.y, pw2.z, 1.0}, clip2[4];
          mul4(pv, v2, clip2);
          double slope = std::fabs(0.5 * clip2[2] / clip2[3] + 0.5 - wzExpected);
          double tol = 4 * FLT_EPSILON + slope;
          maxWzErr = std::max(maxWzErr, std::fabs(w - wzExpected));
          if (std::fabs(w - wzExpected) > tol && badWz++ < 5)
            ADD_FAILURE() << "window z at (" << x << "," << row << "): library " << w
                          << ", projection of its eye depth " << wzExpected << " (tol " << tol
                          << ")";
        }
      std::printf("[linear field] %s, %s: %d hits, max |error| %.3g voxel, max window-z "
                  "error %.3g, %d marginal pixels excused, %d rays start inside (not "
                  "compared)\n",
                  cc.name, methodName(method), hits, maxErr, maxWzErr, excused, startsInside);
      EXPECT_GT(hits, int(kW * kH / 10)) << "the plane should fill a good part of the view";
      EXPECT_EQ(badMask, 0);
      EXPECT_EQ(badDepth, 0);
      EXPECT_EQ(badWz, 0);
    }
  }
}

// Measured only: what the library reports for rays whose box entry already
// lies inside the surface (seen from above, every ray enters inside). The
// header says exact finds "the first root", which would be the exit through
// the plane; a renderer may instead treat the entry as a hit. Printed, not
// required.
TEST_F(LinearField, RaysStartingInsideAreMeasured) {
  ReferenceTracer tracer(vol_.toRef());
  isc_camera cam = lookAt({16, 14, 70}, {16, 14, 10}, {0, 1, 0}, 40, 1.0, 1, 200);
  ASSERT_EQ(isc_renderer_set_camera(r_.get(), &cam), ISC_OK);
  RefCamera rc = refCamera(cam, kW, kH);
  for (int mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_EXACT}) {
    ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_INTERSECT, mode), ISC_OK);
    Frame f = renderFrame(r_.get(), handle_.get(), kW, kH, ISC_DEPTH_EYE);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    int inside = 0, libHits = 0, atEntry = 0, atPlane = 0;
    for (uint32_t row = 0; row < kH; ++row)
      for (uint32_t x = 0; x < kW; ++x) {
        RefRay ray = tracer.pixelRay(rc, x, row);
        RefHit ref = tracer.trace(rc, ray, kIso);
        if (!ref.box_hit || !ref.starts_inside) continue;
        ++inside;
        float d = f.depthAt(x, row);
        if (!std::isfinite(d)) continue;
        ++libHits;
        double entryDepth = tracer.eyeDepth(rc, ray.o + ray.d * ray.t_enter);
        if (std::fabs(d - entryDepth) / ref.ddepth_dt < 1.0) ++atEntry;
        if (ref.hit && std::fabs(d - ref.depth) / ref.ddepth_dt < 0.5) ++atPlane;
      }
    std::printf("[linear field, rays entering inside] %s: %d such rays; library hits %d "
                "(%d at the box entry, %d at the plane)\n",
                intersectName(mode), inside, libHits, atEntry, atPlane);
  }
}

}  // namespace

// The oracle itself: a bump of the field over the isovalue far narrower
// than its substeps (found by traverse_diff: a uint16 cell whose field
// along a ray rose 0.29 over the isovalue for 0.0085 voxel; the reference
// sampled every 0.021 voxel and saw nothing, while exact mode found it).
// One cell, the field independent of z; along the face diagonal it is the
// parabola 4 s (1 - s) + 0.3 s^2, s in [0, 1], peaking at s* = 4 / 7.4.
TEST(ReferenceTracer, FindsABumpNarrowerThanASubstep) {
  RefVolume v;
  v.dims[0] = v.dims[1] = v.dims[2] = 2;
  v.fill([](int i, int j, int) { return i == j ? (i ? 0.3 : 0.0) : 2.0; });
  ReferenceTracer tracer(v);  // 64 substeps: 0.022 voxel along the diagonal
  const double sStar = 4.0 / 7.4;
  const double peak = 4.0 * sStar * (1.0 - sStar) + 0.3 * sStar * sStar;
  const double iso = peak - 1e-6;  // inside for |s - s*| < 5.2e-4
  RefRay ray;
  ray.box_hit = true;
  ray.o = Vec3(0, 0, 0.5);
  ray.d = Vec3(1, 1, 0) * (1.0 / std::sqrt(2.0));
  ray.t_enter = 0.0;
  ray.t_exit = std::sqrt(2.0);
  ray.t_near_far = ray.t_exit;
  const RefHit h = tracer.trace(RefCamera(), ray, iso);
  ASSERT_TRUE(h.hit) << "the bump is " << 2 * std::sqrt(1e-6 / 3.7) << " of s wide";
  // Roots of 3.7 (s - s*)^2 = 1e-6, t = sqrt(2) s.
  const double half = std::sqrt(1e-6 / 3.7);
  EXPECT_NEAR(h.t, std::sqrt(2.0) * (sStar - half), 1e-7);
  EXPECT_NEAR(h.t_next, std::sqrt(2.0) * (sStar + half), 1e-7);
}
