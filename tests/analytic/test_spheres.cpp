/**
 * \file test_spheres.cpp
 * \brief Spheres (several radii, anisotropic spacing), a thin shell and a
 *        saddle with two crossings in one cell, against the reference tracer.
 *
 * Required: ISC_INTERSECT_EXACT agrees with the reference to 1e-3 voxel and
 * in its hit mask, except on rays that graze the surface within 1e-3 voxel
 * (measured by the reference, see analytic_util.h).
 *
 * Measured, with loose bounds (documented here; for the interpolating modes
 * asserted on non-grazing pixels, |cos(ray, normal)| >= 0.25, i.e. within
 * 75 degrees of head-on, of spheres whose index-space semi-axes are all at
 * least 6 voxels), at step 1 voxel:
 *   sample   |error| <= step (+1e-3): the first sample past the surface;
 *   linear   |error| <= 0.2 voxel;
 *   secant:2 |error| <= 0.05 voxel.
 * Sampled modes may miss a ray whose chord through the surface is shorter
 * than the step; they must hit every other ray the reference hits.
 */
#include <gtest/gtest.h>

#include <cmath>

#include "analytic_util.h"
#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

constexpr uint32_t kW = 96, kH = 96;

struct SphereCase {
  const char *name;
  int n[3];
  Vec3 spacing;
  double radius;  // world units
  /** Smallest semi-axis in index space (voxels): radius / largest spacing. */
  double minSemiAxis() const {
    return radius / std::max(spacing.x, std::max(spacing.y, spacing.z));
  }
};

// The interpolating modes' bounds are for a sphere that is smooth at the
// scale of the step: every semi-axis in index space at least this long.
// Flatter ones (e.g. R=9 at z spacing 2.5: 3.6 voxels) are only measured.
constexpr double kSmoothSemiAxis = 6.0;

const SphereCase kSpheres[] = {
    {"R=6 voxels, unit spacing", {24, 24, 24}, {1, 1, 1}, 6.0},
    {"R=12.3, unit spacing", {34, 32, 30}, {1, 1, 1}, 12.3},
    {"R=17, spacing 1,1.5,0.7", {40, 28, 56}, {1, 1.5, 0.7}, 17.0},
    {"R=9, spacing 1,1,2.5", {28, 28, 12}, {1, 1, 2.5}, 9.0},
};

struct Scene {
  AnalyticVolume vol;
  VolumePtr handle;
  RendererPtr r;
};

void makeSetup(const AnalyticVolume &v, Scene *s) {
  s->vol = v;
  s->handle = makeVolume(s->vol);
  ASSERT_TRUE(s->handle) << isc_last_error_message();
  s->r.reset(isc_renderer_create(kW, kH));
  ASSERT_TRUE(s->r) << isc_last_error_message();
  ASSERT_EQ(setSurface(s->r.get(), v.iso), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(s->r.get(), ISC_PARAM_THREADS, 1), ISC_OK);
}

AnalyticVolume sphereOf(const SphereCase &c) {
  // Centre slightly off the grid so the sphere is not symmetric in the cells.
  Vec3 centre((c.n[0] - 1) * c.spacing.x * 0.5 + 0.137, (c.n[1] - 1) * c.spacing.y * 0.5 - 0.21,
              (c.n[2] - 1) * c.spacing.z * 0.5 + 0.05);
  return sphereField(c.n[0], c.n[1], c.n[2], c.spacing, centre, c.radius);
}

std::vector<isc_camera> sphereCameras(const AnalyticVolume &v) {
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  return {orbitCamera(lo, hi, 30, 20, 30, 1.0, 2.0), orbitCamera(lo, hi, 115, -35, 0, 1.0, 2.0),
          orbitCamera(lo, hi, -70, 60, 45, 1.0, 1.6)};
}

Frame renderMode(Scene &s, const isc_camera &cam, int mode, float step = 1.0f,
                 int secant_steps = 2) {
  EXPECT_EQ(isc_renderer_set_camera(s.r.get(), &cam), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_INTERSECT, mode), ISC_OK);
  EXPECT_EQ(isc_renderer_set_float(s.r.get(), ISC_PARAM_STEP, step), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_SECANT_STEPS, secant_steps), ISC_OK);
  Frame f = renderFrame(s.r.get(), s.handle.get(), kW, kH, ISC_DEPTH_EYE);
  EXPECT_EQ(f.status, ISC_OK) << f.message;
  expectConsistentStats(f);
  return f;
}

void expectNoViolations(const CompareResult &res, const std::string &what) {
  EXPECT_EQ(res.violations(), 0) << what << ": " << res.summary();
  for (const std::string &line : res.reports) ADD_FAILURE() << what << ": " << line;
}

TEST(Spheres, ExactMatchesReference) {
  for (const SphereCase &c : kSpheres) {
    Scene s;
    ASSERT_NO_FATAL_FAILURE(makeSetup(sphereOf(c), &s));
    ReferenceTracer tracer(s.vol.toRef());
    int ci = 0;
    for (const isc_camera &cam : sphereCameras(s.vol)) {
      for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE}) {
        ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
        Frame f = renderMode(s, cam, ISC_INTERSECT_EXACT);
        CompareOptions opt;
        opt.depth_tol = 1e-3;
        opt.graze_eps = 1e-3;
        CompareResult res = compareWithReference(tracer, refCamera(cam, kW, kH), s.vol.iso, f, opt);
        std::string what = std::string(c.name) + ", camera " + std::to_string(ci) + ", exact, " +
                           methodName(method);
        std::printf("[sphere] %s: %s\n", what.c_str(), res.summary().c_str());
        EXPECT_GT(res.ref_hits, 250) << what << ": the sphere should be in view";
        expectNoViolations(res, what);
      }
      ++ci;
    }
  }
}

TEST(Spheres, SampledModesWithinDocumentedBounds) {
  struct ModeCase {
    int mode;
    float step;
    int secant;
    double bound;
  };
  const ModeCase modes[] = {
      {ISC_INTERSECT_SAMPLE, 1.0f, 2, 1.0 + 1e-3},
      {ISC_INTERSECT_SAMPLE, 0.5f, 2, 0.5 + 1e-3},
      {ISC_INTERSECT_LINEAR, 1.0f, 2, 0.2},
      {ISC_INTERSECT_SECANT, 1.0f, 2, 0.05},
      {ISC_INTERSECT_SECANT, 1.0f, 6, 0.05},
  };
  for (const SphereCase &c : kSpheres) {
    Scene s;
    ASSERT_NO_FATAL_FAILURE(makeSetup(sphereOf(c), &s));
    ReferenceTracer tracer(s.vol.toRef());
    std::vector<isc_camera> cams = sphereCameras(s.vol);
    for (const ModeCase &m : modes) {
      for (size_t ci = 0; ci < cams.size(); ++ci) {
        Frame f = renderMode(s, cams[ci], m.mode, m.step, m.secant);
        CompareOptions opt;
        opt.depth_tol = m.bound;
        opt.graze_eps = 1e-3;
        opt.min_chord = m.step + 1e-3;
        // The sample mode's bound holds on every pixel of every sphere; the
        // interpolating modes are held to theirs away from the silhouette on
        // smooth spheres, and only measured otherwise.
        bool sampleMode = m.mode == ISC_INTERSECT_SAMPLE;
        bool smooth = c.minSemiAxis() >= kSmoothSemiAxis;
        opt.min_cos = sampleMode ? -1 : 0.25;
        if (!sampleMode && !smooth) opt.depth_tol = 1e9;
        CompareResult res =
            compareWithReference(tracer, refCamera(cams[ci], kW, kH), s.vol.iso, f, opt);
        char what[256];
        std::snprintf(what, sizeof what, "%s, camera %zu, %s%s step %.2f (bound %.3g voxel%s)",
                      c.name, ci, intersectName(m.mode),
                      m.mode == ISC_INTERSECT_SECANT ? (":" + std::to_string(m.secant)).c_str() : "",
                      m.step, m.bound, (sampleMode || smooth) ? "" : "; not smooth: measured only");
        std::printf("[sphere] %s: %s\n", what, res.summary().c_str());
        expectNoViolations(res, what);
      }
    }
  }
}

TEST(ThinShell, ExactFindsItWhereverTheReferenceDoes) {
  // 1 voxel thick around R = 14.
  Vec3 centre(19.6, 19.3, 19.45);
  Scene s;
  ASSERT_NO_FATAL_FAILURE(makeSetup(shellField(40, 40, 40, {1, 1, 1}, centre, 14.0, 1.0), &s));
  ReferenceTracer tracer(s.vol.toRef());
  int ci = 0;
  for (const isc_camera &cam : sphereCameras(s.vol)) {
    for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE}) {
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      Frame f = renderMode(s, cam, ISC_INTERSECT_EXACT);
      CompareOptions opt;
      CompareResult res = compareWithReference(tracer, refCamera(cam, kW, kH), s.vol.iso, f, opt);
      std::string what = "thin shell, camera " + std::to_string(ci) + ", exact, " + methodName(method);
      std::printf("[shell] %s: %s\n", what.c_str(), res.summary().c_str());
      EXPECT_GT(res.ref_hits, 500) << what << ": the shell should be in view";
      expectNoViolations(res, what);
    }
    // Measured only: how much of the shell the sampled modes lose.
    for (int mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT}) {
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
      Frame f = renderMode(s, cam, mode);
      CompareOptions opt;
      opt.depth_tol = 1e9;  // measured, not held
      CompareResult res = compareWithReference(tracer, refCamera(cam, kW, kH), s.vol.iso, f, opt);
      std::printf("[shell, measured] camera %d, %s step 1: %s\n", ci, intersectName(mode),
                  res.summary().c_str());
    }
    ++ci;
  }
}

// f = (x - 10.35)(y - 10.35), iso 0.01. Rays along (1,-1,tz) cross the
// surface twice inside cell (10,10,k) for offsets m = (x+y-20.7)/2 in about
// [0.1, 0.2]; orthographic, so many pixels land there.
TEST(Saddle, ExactFindsTheFirstOfTwoCrossingsInOneCell) {
  const double cx = 10.35, cy = 10.35;
  const float iso = 0.01f;
  Scene s;
  ASSERT_NO_FATAL_FAILURE(makeSetup(saddleField(22, 22, 8, cx, cy, iso), &s));
  ReferenceTracer tracer(s.vol.toRef());
  const Vec3 target(cx + 0.15, cy + 0.15, 3.5);
  const Vec3 dir = normalize(Vec3(1, -1, 0.15));
  std::vector<isc_camera> cams = {
      ortho(target - dir * 25.0, target, {0, 0, 1}, 0.5, 1.0, 0.1, 60),
      ortho(target + dir * 25.0, target, {0, 0, 1}, 0.5, 1.0, 0.1, 60),
      lookAt(target - dir * 25.0, target, {0, 0, 1}, 4, 1.0, 0.1, 60)};
  for (size_t ci = 0; ci < cams.size(); ++ci) {
    RefCamera rc = refCamera(cams[ci], kW, kH);
    // How many reference rays have both crossings in one cell.
    int twoInOneCell = 0;
    std::vector<char> inCell(kW * kH, 0);
    for (uint32_t row = 0; row < kH; ++row)
      for (uint32_t x = 0; x < kW; ++x) {
        RefRay ray = tracer.pixelRay(rc, x, row);
        RefHit h = tracer.trace(rc, ray, iso);
        if (!h.hit || !std::isfinite(h.t_next) || h.starts_inside) continue;
        Vec3 a = h.p_index, b = ray.o + ray.d * h.t_next;
        bool same = true;
        for (int k = 0; k < 3; ++k) same = same && std::floor(a[k]) == std::floor(b[k]);
        if (same) {
          ++twoInOneCell;
          inCell[row * kW + x] = 1;
        }
      }
    std::printf("[saddle] camera %zu: %d reference rays cross twice inside one cell\n", ci,
                twoInOneCell);
    EXPECT_GT(twoInOneCell, 200) << "the scene should exercise two crossings in one cell";

    for (int method : {ISC_METHOD_MINMAX, ISC_METHOD_BRUTE}) {
      ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      Frame f = renderMode(s, cams[ci], ISC_INTERSECT_EXACT);
      CompareOptions opt;
      CompareResult res = compareWithReference(tracer, rc, iso, f, opt);
      std::string what = "saddle, camera " + std::to_string(ci) + ", exact, " + methodName(method);
      std::printf("[saddle] %s: %s\n", what.c_str(), res.summary().c_str());
      expectNoViolations(res, what);
      int found = 0;
      for (uint32_t i = 0; i < kW * kH; ++i) found += inCell[i] && std::isfinite(f.depth[i]);
      EXPECT_EQ(found, twoInOneCell) << what << ": exact must find every two-in-one-cell ray";
    }
    // Measured only: what the sampled modes make of them.
    for (int mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT}) {
      for (float step : {1.0f, 0.25f}) {
        ASSERT_EQ(isc_renderer_set_int(s.r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
        Frame f = renderMode(s, cams[ci], mode, step);
        int found = 0;
        double sumErr = 0, maxErr = 0;
        for (uint32_t row = 0; row < kH; ++row)
          for (uint32_t x = 0; x < kW; ++x) {
            if (!inCell[row * kW + x]) continue;
            float d = f.depthAt(x, row);
            if (!std::isfinite(d)) continue;
            ++found;
            RefHit h = tracer.trace(rc, tracer.pixelRay(rc, x, row), iso);
            double e = std::fabs((d - h.depth) / h.ddepth_dt);
            sumErr += e;
            maxErr = std::max(maxErr, e);
          }
        std::printf("[saddle, measured] camera %zu, %s step %.2f: finds %d of %d "
                    "two-in-one-cell rays, error mean %.3g max %.3g voxel\n",
                    ci, intersectName(mode), step, found, twoInOneCell,
                    found ? sumErr / found : 0.0, maxErr);
      }
    }
  }
}

}  // namespace

namespace {

// Marschner-Lobb (64^3): a demanding, oscillating field. Exact mode against
// the reference, from above and from the side; rays entering the box
// inside the solid (its sides below the rippled surface) are counted apart.
TEST(MarschnerLobb, ExactMatchesReference) {
  AnalyticVolume v = marschnerLobb(64);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  RendererPtr r(isc_renderer_create(kW, kH));
  ASSERT_TRUE(r);
  ASSERT_EQ(setSurface(r.get(), v.iso), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, ISC_INTERSECT_EXACT), ISC_OK);
  ReferenceTracer tracer(v.toRef());
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const isc_camera cams[] = {orbitCamera(lo, hi, 30, 35, 30, 1.0, 2.3),
                             orbitCamera(lo, hi, -20, 80, 30, 1.0, 2.0),
                             orbitCamera(lo, hi, 200, 15, 0, 1.0, 2.0)};
  for (size_t ci = 0; ci < sizeof cams / sizeof cams[0]; ++ci) {
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &cams[ci]), ISC_OK);
    Frame f = renderFrame(r.get(), vol.get(), kW, kH, ISC_DEPTH_EYE);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    CompareOptions opt;
    CompareResult res = compareWithReference(tracer, refCamera(cams[ci], kW, kH), v.iso, f, opt);
    std::string what = "Marschner-Lobb, camera " + std::to_string(ci) + ", exact";
    std::printf("[marschner-lobb] %s: %s\n", what.c_str(), res.summary().c_str());
    EXPECT_GT(res.ref_hits, 500) << what;
    expectNoViolations(res, what);
  }
}

}  // namespace
