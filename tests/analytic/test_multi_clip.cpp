/**
 * \file test_multi_clip.cpp
 * \brief Several isosurfaces, clipping with caps, the host's depth and
 *        picking, on analytic fields with known answers.
 *
 * Nested spheres are the level sets of a radial field f = -|p - c|: the
 * isovalue -R is the sphere of radius R, so a ray meets the outer sphere
 * first and then the inner one. Their depths are checked against the
 * reference tracer one isovalue at a time (exact mode within 1e-3 voxel).
 * Caps and clip boxes are checked against the plane and face depths of
 * orthographic cameras, host depth against constant host planes, picking
 * against the frame the same state renders.
 */
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "analytic_util.h"
#include "capi_util.h"
#include "volumes.h"

using namespace isct;

namespace {

constexpr uint32_t kW = 64, kH = 64;
const Vec3 kC(23.6, 24.3, 23.9);  // off the grid, so cells are not symmetric

AnalyticVolume radial(int n = 48) {
  AnalyticVolume v = sampleWorld("radial", n, n, n, Mat4::identity(), false,
                                 [](Vec3 p) { return -length(p - kC); });
  v.iso = -16;
  return v;
}

isc_camera frontCamera() {
  return lookAt(kC + Vec3(40, -62, 27), kC, {0, 0, 1}, 40, double(kW) / kH, 10, 300);
}

/// Looks down -z at the centre from `height` above it.
isc_camera topOrtho(double height = 100.0) {
  return ortho(kC + Vec3(0, 0, height), kC, {0, 1, 0}, 26.0, double(kW) / kH, 1.0, 400.0);
}

RendererPtr makeR(const isc_camera &cam, int mode) {
  RendererPtr r(isc_renderer_create(kW, kH));
  EXPECT_TRUE(r);
  EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, mode), ISC_OK);
  return r;
}

isc_status setSurfaces(isc_renderer *r, std::vector<isc_isosurface> s) {
  return isc_renderer_set_isosurfaces(r, s.data(), uint32_t(s.size()));
}

bool sameBits(const Frame &a, const Frame &b) {
  return a.rgba == b.rgba &&
         std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * 4) == 0;
}

int hits(const Frame &f) {
  int n = 0;
  for (float d : f.depth) n += std::isfinite(d);
  return n;
}

size_t centrePixel() { return size_t(kH / 2) * kW + kW / 2; }

// --- several surfaces --------------------------------------------------------------

TEST(MultiSurface, NestedSpheresBothDepthsMatchTheReference) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  const isc_camera cam = frontCamera();
  ReferenceTracer tracer(v.toRef());
  const RefCamera rc = refCamera(cam, kW, kH);
  RendererPtr r = makeR(cam, ISC_INTERSECT_EXACT);
  CompareOptions opt;
  // The outer sphere (R 20) at 40%: the depth is the outer one's.
  ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.4f}},
                                  {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
            ISC_OK);
  const Frame both = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(both.status, ISC_OK) << both.message;
  CompareResult outer = compareWithReference(tracer, rc, -20.0, both, opt);
  EXPECT_EQ(outer.violations(), 0) << outer.summary();
  EXPECT_GT(outer.both, 1000);
  // The outer one invisible (opacity 0): the inner one's depth.
  ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.0f}},
                                  {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
            ISC_OK);
  const Frame inner = renderFrame(r.get(), vol.get(), kW, kH);
  CompareResult in = compareWithReference(tracer, rc, -11.0, inner, opt);
  EXPECT_EQ(in.violations(), 0) << in.summary();
  EXPECT_GT(in.both, 300);
  EXPECT_GT(hits(both), hits(inner));
  // The inner sphere shows through the outer one: where both are crossed
  // the image differs from the outer surface alone.
  ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.4f}}}), ISC_OK);
  const Frame outerOnly = renderFrame(r.get(), vol.get(), kW, kH);
  int shows = 0, innerPixels = 0;
  for (size_t i = 0; i < inner.depth.size(); ++i) {
    if (!std::isfinite(inner.depth[i])) continue;
    ++innerPixels;
    shows += std::memcmp(&both.rgba[4 * i], &outerOnly.rgba[4 * i], 4) != 0;
    EXPECT_EQ(both.depth[i], outerOnly.depth[i]) << "pixel " << i;
  }
  EXPECT_EQ(shows, innerPixels);
}

TEST(MultiSurface, CrossingsCloserThanACellAreBothFound) {
  // Radii 12 and 12.4: 0.4 voxel apart, so a ray crosses both in one cell
  // or one step. The outer one is invisible: every pixel must show the
  // inner one (exact: within 1e-3 voxel; linear: both values are crossed
  // between the same two samples, each refined on its own).
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  const isc_camera cam = frontCamera();
  ReferenceTracer tracer(v.toRef());
  const RefCamera rc = refCamera(cam, kW, kH);
  for (int mode : {ISC_INTERSECT_EXACT, ISC_INTERSECT_LINEAR}) {
    SCOPED_TRACE(intersectName(mode));
    RendererPtr r = makeR(cam, mode);
    ASSERT_EQ(setSurfaces(r.get(), {{-12.4f, {1, 1, 1, 0.0f}}, {-12.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
              ISC_OK);
    const Frame f = renderFrame(r.get(), vol.get(), kW, kH);
    ASSERT_EQ(f.status, ISC_OK) << f.message;
    CompareOptions opt;
    if (mode != ISC_INTERSECT_EXACT) {
      opt.depth_tol = 0.2;
      opt.min_cos = 0.25;
      opt.min_chord = 1.05;
    }
    const CompareResult c = compareWithReference(tracer, rc, -12.0, f, opt);
    EXPECT_EQ(c.violations(), 0) << c.summary();
    EXPECT_GT(c.both, 300) << c.summary();
    std::printf("[multi] 0.4-voxel gap, %s: %s\n", intersectName(mode), c.summary().c_str());
  }
}

TEST(MultiSurface, UnsortedAndEqualValuesAreDocumented) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
  const isc_isosurface outer = {-20.0f, {0.3f, 0.6f, 0.9f, 0.5f}};
  const isc_isosurface inner = {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}};
  ASSERT_EQ(setSurfaces(r.get(), {outer, inner}), ISC_OK);
  const Frame sorted = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(setSurfaces(r.get(), {inner, outer}), ISC_OK);
  EXPECT_TRUE(sameBits(sorted, renderFrame(r.get(), vol.get(), kW, kH)))
      << "the order given must not matter";
  // Equal values: the first given is rendered.
  const isc_isosurface red = {-16.0f, {1, 0, 0, 1}}, green = {-16.0f, {0, 1, 0, 1}};
  ASSERT_EQ(setSurfaces(r.get(), {red}), ISC_OK);
  const Frame one = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(setSurfaces(r.get(), {red, green}), ISC_OK);
  EXPECT_TRUE(sameBits(one, renderFrame(r.get(), vol.get(), kW, kH)));
  ASSERT_EQ(setSurfaces(r.get(), {green, red}), ISC_OK);
  EXPECT_FALSE(sameBits(one, renderFrame(r.get(), vol.get(), kW, kH)));
}

TEST(MultiSurface, IsovaluesAtTheDataMinAndMax) {
  // Every voxel reaches the minimum, so every ray enters at or above it and
  // never crosses it: adding it changes nothing. Nothing exceeds the
  // maximum: the same.
  AnalyticVolume v = radial(32);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  double lo, hi;
  ASSERT_EQ(isc_volume_value_range(vol.get(), &lo, &hi), ISC_OK);
  for (int mode : {ISC_INTERSECT_LINEAR, ISC_INTERSECT_EXACT}) {
    SCOPED_TRACE(intersectName(mode));
    RendererPtr r = makeR(frontCamera(), mode);
    const isc_isosurface mid = {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}};
    ASSERT_EQ(setSurfaces(r.get(), {mid}), ISC_OK);
    const Frame one = renderFrame(r.get(), vol.get(), kW, kH);
    ASSERT_GT(hits(one), 200);
    ASSERT_EQ(setSurfaces(r.get(), {{float(lo), {1, 1, 1, 1}}, mid}), ISC_OK);
    EXPECT_TRUE(sameBits(one, renderFrame(r.get(), vol.get(), kW, kH))) << "iso at the min";
    ASSERT_EQ(setSurfaces(r.get(), {mid, {float(hi) + 1.0f, {1, 1, 1, 1}}}), ISC_OK);
    EXPECT_TRUE(sameBits(one, renderFrame(r.get(), vol.get(), kW, kH))) << "iso past the max";
  }
}

TEST(MultiSurface, OpacityThresholdStopsTheRay) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
  ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.5f}},
                                  {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
            ISC_OK);
  const Frame all = renderFrame(r.get(), vol.get(), kW, kH);
  // At 0.5 the ray stops at the outer surface: the image is that surface
  // over the background alone.
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_OPACITY_THRESHOLD, 0.5f), ISC_OK);
  const Frame first = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.5f}}}), ISC_OK);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_OPACITY_THRESHOLD, 0.0f), ISC_OK);
  const Frame outerOnce = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_TRUE(sameBits(first, outerOnce));
  EXPECT_FALSE(sameBits(first, all));
}

// --- every method agrees with several surfaces and clipping -------------------------

TEST(MultiSurface, MethodsAgreeWithSeveralSurfacesAndClipping) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  const double plane[8] = {0.3, -0.8, 0.5, -dot(Vec3(0.3, -0.8, 0.5), kC) + 3.0,
                           -1, 0.1, 0, kC.x + 15};
  isc_clip_box box;
  isc_clip_box_init(&box);
  box.mode = ISC_CLIP_BOX_OUTSIDE;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = kC[a] - 9;
    box.hi[a] = kC[a] + 4;
  }
  for (int mode : {ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT, ISC_INTERSECT_EXACT}) {
    for (int clip = 0; clip < 3; ++clip) {
      SCOPED_TRACE(std::string(intersectName(mode)) + " clip " + std::to_string(clip));
      std::vector<Frame> frames;
      for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX, ISC_METHOD_PARC}) {
        RendererPtr r = makeR(frontCamera(), mode);
        ASSERT_EQ(setSurfaces(r.get(), {{-20.0f, {0.3f, 0.6f, 0.9f, 0.4f}},
                                        {-15.5f, {0.2f, 0.9f, 0.3f, 0.3f}},
                                        {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
                  ISC_OK);
        ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
        if (clip >= 1) {
          ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 2), ISC_OK);
        }
        if (clip >= 2) {
          ASSERT_EQ(isc_renderer_set_clip_box(r.get(), &box), ISC_OK);
        }
        frames.push_back(renderFrame(r.get(), vol.get(), kW, kH));
        ASSERT_EQ(frames.back().status, ISC_OK) << frames.back().message;
      }
      EXPECT_GT(hits(frames[0]), 500);
      EXPECT_TRUE(sameBits(frames[0], frames[1])) << "minmax vs brute";
      EXPECT_TRUE(sameBits(frames[0], frames[2])) << "parc vs brute";
    }
  }
}

TEST(MultiSurface, BoundingSurfaceKeepsTheLevelOfInvisibleSurfaces) {
  // An invisible outer sphere before the visible inner one: the saved
  // depth is the outer crossing (the first of any surface), so no narrowed
  // ray starts past a change of its level. Over a turntable, isbs must
  // show what minmax shows, in exact mode (which takes the level at the
  // ray's entry) and linear mode (which reads it at the first sample).
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  for (int mode : {ISC_INTERSECT_EXACT, ISC_INTERSECT_LINEAR}) {
    for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
      SCOPED_TRACE(std::string(intersectName(mode)) + " " + methodName(method));
      RendererPtr a = makeR(frontCamera(), mode), b = makeR(frontCamera(), mode);
      for (isc_renderer *r : {a.get(), b.get()})
        ASSERT_EQ(setSurfaces(r, {{-20.0f, {1, 1, 1, 0.0f}}, {-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}}}),
                  ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(a.get(), ISC_PARAM_METHOD, method), ISC_OK);
      int differing = 0, pixels = 0;
      for (int frame = 0; frame < 6; ++frame) {
        const isc_camera cam = orbitCamera(lo, hi, 30 + 5.0 * frame, 20, 40, double(kW) / kH, 2.2);
        ASSERT_EQ(isc_renderer_set_camera(a.get(), &cam), ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(b.get(), &cam), ISC_OK);
        const Frame fa = renderFrame(a.get(), vol.get(), kW, kH);
        const Frame fb = renderFrame(b.get(), vol.get(), kW, kH);
        ASSERT_GT(hits(fb), 100);  // the inner sphere covers ~4% of the view
        if (frame > 0) {
          EXPECT_EQ(fa.stats.full_frame, 0u);
        }
        for (size_t i = 0; i < fa.depth.size(); ++i) {
          ++pixels;
          if (std::memcmp(&fa.depth[i], &fb.depth[i], 4) == 0) continue;
          ++differing;
          EXPECT_FALSE(fa.depth[i] < fb.depth[i]) << "nearer than minmax at " << i;
        }
      }
      EXPECT_LE(differing, pixels / 1000) << differing << " of " << pixels;
    }
  }
}

// --- clipping and caps ----------------------------------------------------------------

TEST(Clipping, CapWhereTheRayEntersTheSolidAtAPlane) {
  // A ball of radius 14 around kC (f = 14 - |p - c|, iso 0), seen from
  // above; the plane z = c.z keeps the lower half. Rays within the ball's
  // disc enter the solid at the plane: a cap at its depth (100), grey
  // through the window. Outside the disc nothing is cut.
  AnalyticVolume v = sphereField(48, 48, 48, {1, 1, 1}, kC, 14.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(topOrtho(), ISC_INTERSECT_EXACT);
  ASSERT_EQ(setSurface(r.get(), 0.0, 0.9f, 0.5f, 0.2f, 1.0f), ISC_OK);
  const double plane[4] = {0, 0, -1, kC.z};
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_CAP_LEVEL, 5.0f), ISC_OK);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_CAP_WIDTH, 20.0f), ISC_OK);
  const Frame f = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  const size_t c = centrePixel();
  EXPECT_NEAR(f.depth[c], 100.0, 1e-4);
  // Grey: the field where the centre pixel's ray meets the plane, through
  // the window [5 - 10, 5 + 10] (the trilinear field near the ball's
  // centre is about 13.4, not 14: it interpolates a cone's tip).
  ReferenceTracer tracer(v.toRef());
  const RefRay ray = tracer.pixelRay(refCamera(topOrtho(), kW, kH), kW / 2, kH / 2);
  // (index space is world space here: unit spacing, zero origin)
  const Vec3 atPlane = ray.o + ray.d * ((kC.z - ray.o.z) / ray.d.z);
  const double grey = (tracer.field(atPlane) - (5.0 - 10.0)) / 20.0;
  ASSERT_GT(grey, 0.8);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rgba[4 * c + k], grey * 255, 2.0) << k;
  EXPECT_EQ(f.rgba[4 * c], f.rgba[4 * c + 1]);
  EXPECT_EQ(f.rgba[4 * c + 1], f.rgba[4 * c + 2]);
  int caps = 0;
  for (float d : f.depth) caps += std::fabs(d - 100.0f) < 1e-3f;
  // The disc of radius 14 covers about pi 14^2 / (52/64)^2 ~ 930 pixels.
  EXPECT_GT(caps, 700);
  EXPECT_LT(caps, 1200);
  // Caps off: the cut is open, the ray goes through the solid to the far
  // side of the ball (the exit, 14 below the centre: depth 114).
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_CAP, 0), ISC_OK);
  const Frame open = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_NEAR(open.depth[c], 114.0, 0.05);
}

TEST(Clipping, BoxKeptInsideAndOutside) {
  AnalyticVolume v = sphereField(48, 48, 48, {1, 1, 1}, kC, 14.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(topOrtho(), ISC_INTERSECT_EXACT);
  ASSERT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  isc_clip_box box;
  isc_clip_box_init(&box);
  // Inside a cube of side 8 around the centre: all solid, so the cap is on
  // its top face, 4 above the centre.
  box.mode = ISC_CLIP_BOX_INSIDE;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = kC[a] - 4;
    box.hi[a] = kC[a] + 4;
  }
  ASSERT_EQ(isc_renderer_set_clip_box(r.get(), &box), ISC_OK);
  Frame f = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  EXPECT_NEAR(f.depth[centrePixel()], 96.0, 1e-4);
  // The same cube turned 30 degrees about z (about the centre): its top
  // face is where it was.
  const double a = 30.0 * 3.14159265358979323846 / 180.0;
  const double cs = std::cos(a), sn = std::sin(a);
  // box_to_world = T(c) R, box coordinates around 0.
  double m[16] = {cs, sn, 0, 0, -sn, cs, 0, 0, 0, 0, 1, 0, kC.x, kC.y, kC.z, 1};
  std::memcpy(box.box_to_world, m, sizeof m);
  for (int k = 0; k < 3; ++k) {
    box.lo[k] = -4;
    box.hi[k] = 4;
  }
  ASSERT_EQ(isc_renderer_set_clip_box(r.get(), &box), ISC_OK);
  f = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_NEAR(f.depth[centrePixel()], 96.0, 1e-4);
  // Outside a column above the centre reaching 4 below it: the centre ray
  // is cut until the column's bottom face, inside the solid there: a cap
  // 4 below the centre.
  std::memcpy(box.box_to_world, Mat4::identity().m, sizeof box.box_to_world);
  box.mode = ISC_CLIP_BOX_OUTSIDE;
  for (int k = 0; k < 2; ++k) {
    box.lo[k] = kC[k] - 3;
    box.hi[k] = kC[k] + 3;
  }
  box.lo[2] = kC.z - 4;
  box.hi[2] = kC.z + 60;
  ASSERT_EQ(isc_renderer_set_clip_box(r.get(), &box), ISC_OK);
  f = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_NEAR(f.depth[centrePixel()], 104.0, 1e-4);
  // A pixel outside the column sees the ball's top, as without clipping.
  const size_t side = size_t(kH / 2) * kW + kW / 2 + 8;  // 6.5 voxels off
  EXPECT_NEAR(f.depth[side], 100.0 - std::sqrt(14.0 * 14.0 - 6.5 * 6.5), 0.3);
  // Off again.
  ASSERT_EQ(isc_renderer_set_clip_box(r.get(), nullptr), ISC_OK);
  f = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_NEAR(f.depth[centrePixel()], 86.0, 0.05);  // 0.6 voxel off the axis
}

TEST(Clipping, CapsInsideTheSolidWithEveryMethod) {
  // All 200 but one voxel, isovalue 100, cut by the plane x = 8 (the part
  // x <= 8 kept), seen from +x: every ray enters the solid at the plane,
  // inside PARC's inactive macrocells (fuzz_capi_sequence found PARC
  // dropping such caps).
  std::vector<uint8_t> vox(16 * 16 * 16, 200);
  vox[0] = 0;
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_UINT8;
  d.data = vox.data();
  d.dims[0] = d.dims[1] = d.dims[2] = 16;
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol) << isc_last_error_message();
  const isc_camera cam = lookAt({80, 7.5, 7.5}, {7.5, 7.5, 7.5}, {0, 0, 1}, 10, 1.0, 1, 200);
  const double plane[4] = {-1, 0, 0, 8};
  for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX, ISC_METHOD_PARC, ISC_METHOD_ISBS,
                     ISC_METHOD_ISBS_FULL}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr r(isc_renderer_create(8, 8));
    ASSERT_TRUE(r);
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
    ASSERT_EQ(setSurface(r.get(), 100.0), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
    ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
    for (int frame = 0; frame < 2; ++frame) {
      const Frame f = renderFrame(r.get(), vol.get(), 8, 8);
      ASSERT_EQ(f.status, ISC_OK) << f.message;
      EXPECT_EQ(f.stats.rays_hit, 64u);
      for (float z : f.depth) EXPECT_NEAR(z, 72.0, 1e-3);
    }
  }
}

TEST(Clipping, PlanesOfAnyFiniteScale) {
  RendererPtr r(isc_renderer_create(8, 8));
  ASSERT_TRUE(r);
  const double planes[12] = {1e300, 1e300, 0, 0, 1e-200, 1e-200, 0, 0, 0.785, 0.933, -1e300, 58.3};
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), planes, 3), ISC_OK)
      << isc_renderer_error_message(r.get());
  const double far[4] = {1e-300, 0, 0, 1e300};  // d / |n| = 1e600: at infinity
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), far, 1), ISC_ERROR_INVALID_ARGUMENT);
}

TEST(Clipping, BadClipStateIsRefusedAndKeepsTheOld) {
  RendererPtr r(isc_renderer_create(8, 8));
  ASSERT_TRUE(r);
  const double ok[4] = {0, 0, 1, 0};
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), ok, 1), ISC_OK);
  const double zero[4] = {0, 0, 0, 1};
  const double nan[4] = {0, NAN, 1, 0};
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), zero, 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), nan, 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), nullptr, 1), ISC_ERROR_INVALID_ARGUMENT);
  double seven[28] = {};
  for (int i = 0; i < 7; ++i) seven[4 * i + 2] = 1;
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), seven, 7), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_clip_planes(nullptr, ok, 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), nullptr, 0), ISC_OK);
  isc_clip_box box;
  isc_clip_box_init(&box);
  box.mode = ISC_CLIP_BOX_INSIDE;
  box.hi[0] = box.hi[1] = box.hi[2] = 1;
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &box), ISC_OK);
  isc_clip_box bad = box;
  bad.lo[0] = 2;
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &bad), ISC_ERROR_INVALID_ARGUMENT);
  bad = box;
  bad.mode = 7;
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &bad), ISC_ERROR_INVALID_ARGUMENT);
  bad = box;
  bad.box_to_world[0] = 0;  // singular
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &bad), ISC_ERROR_INVALID_ARGUMENT);
  bad = box;
  bad.box_to_world[3] = 0.5;  // not affine
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &bad), ISC_ERROR_INVALID_ARGUMENT);
  bad = box;
  bad.struct_size = 4;
  EXPECT_EQ(isc_renderer_set_clip_box(r.get(), &bad), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(isc_renderer_error_message(r.get())), "");
}

TEST(Clipping, ChangingTheClipMakesTheNextIsbsFrameFull) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
  ASSERT_EQ(setSurface(r.get(), -16.0), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS_FULL), ISC_OK);
  // The bounding surface with clipping too (by default isbs-full renders
  // clipped views as minmax frames).
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BSURF_CUT_VIEWS, 1), ISC_OK);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), kW, kH).stats.full_frame, 1u);
  EXPECT_EQ(renderFrame(r.get(), vol.get(), kW, kH).stats.full_frame, 0u);
  const double plane[4] = {0, 0, -1, kC.z};
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
  const Frame cut = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_EQ(cut.stats.full_frame, 1u);
  const Frame again = renderFrame(r.get(), vol.get(), kW, kH);
  EXPECT_EQ(again.stats.full_frame, 0u);
  EXPECT_TRUE(sameBits(cut, again)) << "the same view again, from the saved frame";
}

// --- the host's depth ------------------------------------------------------------------

TEST(HostDepth, EndsRaysAndGivesTheNearerDepth) {
  AnalyticVolume v = sphereField(48, 48, 48, {1, 1, 1}, kC, 14.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(topOrtho(), ISC_INTERSECT_EXACT);
  ASSERT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  const Frame plain = renderFrame(r.get(), vol.get(), kW, kH);
  ASSERT_GT(hits(plain), 500);
  const size_t pixels = size_t(kW) * kH;
  // In front of the ball (eye depth 80 < 86): nothing of it shows.
  Frame f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, 80.0f),
                                ISC_DEPTH_EYE);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  for (size_t i = 0; i < pixels; ++i) {
    ASSERT_EQ(f.depth[i], 80.0f) << i;
    ASSERT_EQ(std::memcmp(&f.rgba[4 * i], &plain.rgba[0], 4), 0) << "background at " << i;
  }
  EXPECT_EQ(f.stats.rays_hit, 0u);
  // Behind it (depth 130): the ball as without the host; elsewhere 130.
  f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, 130.0f),
                          ISC_DEPTH_EYE);
  for (size_t i = 0; i < pixels; ++i) {
    if (std::isfinite(plain.depth[i])) {
      ASSERT_EQ(f.depth[i], plain.depth[i]) << i;
      ASSERT_EQ(std::memcmp(&f.rgba[4 * i], &plain.rgba[4 * i], 4), 0) << i;
    } else {
      ASSERT_EQ(f.depth[i], 130.0f) << i;
    }
  }
  // Through it (depth 92): the nearer of the two, everywhere.
  f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, 92.0f),
                          ISC_DEPTH_EYE);
  int volumeShows = 0;
  for (size_t i = 0; i < pixels; ++i) {
    const float expect = std::isfinite(plain.depth[i]) ? std::min(plain.depth[i], 92.0f) : 92.0f;
    ASSERT_EQ(f.depth[i], expect) << i;
    volumeShows += plain.depth[i] < 92.0f;
  }
  EXPECT_GT(volumeShows, 100);
  // The other conventions: window z in, eye depth out and back.
  const double zn = 1.0, zf = 400.0;  // the camera's near and far
  const double wz = (1.0 / zn - 1.0 / 92.0) / (1.0 / zn - 1.0 / zf);  // perspective only
  (void)wz;
  // Orthographic: window z is linear in eye depth.
  const float z92 = float((92.0 - zn) / (zf - zn));
  f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, z92),
                          ISC_DEPTH_WINDOW_Z);
  for (size_t i = 0; i < pixels; ++i) {
    const double expect = std::isfinite(plain.depth[i]) ? std::min(plain.depth[i], 92.0f) : 92.0;
    ASSERT_NEAR(f.depth[i], expect, 1e-3) << i;
  }
  f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, 92.0f),
                          ISC_DEPTH_EYE, ISC_DEPTH_WINDOW_Z);
  for (size_t i = 0; i < pixels; ++i) {
    if (!(plain.depth[i] < 92.0f)) {
      ASSERT_NEAR(f.depth[i], z92, 1e-6) << i;
    }
  }
  // NaN is no geometry.
  f = renderFrameWithHost(r.get(), vol.get(), kW, kH, std::vector<float>(pixels, NAN),
                          ISC_DEPTH_EYE);
  EXPECT_TRUE(sameBits(f, plain));
}

TEST(HostDepth, ValuesWithoutMeaningAreDocumented) {
  // Window z past [0, 1] is clamped; an eye depth at or behind a
  // perspective eye is no geometry (found by fuzz_capi_sequence).
  AnalyticVolume v = radial(32);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
  ASSERT_EQ(setSurface(r.get(), -9.0), ISC_OK);
  const size_t pixels = size_t(kW) * kH;
  const Frame plainZ = renderFrame(r.get(), vol.get(), kW, kH, ISC_DEPTH_WINDOW_Z);
  const Frame past = renderFrameWithHost(r.get(), vol.get(), kW, kH,
                                         std::vector<float>(pixels, 1.5f), ISC_DEPTH_WINDOW_Z,
                                         ISC_DEPTH_WINDOW_Z);
  EXPECT_TRUE(sameBits(past, plainZ)) << "1.5 is past the far plane: no geometry, output 1";
  const Frame plain = renderFrame(r.get(), vol.get(), kW, kH);
  for (float behind : {-15.0f, 0.0f}) {
    SCOPED_TRACE(behind);
    const Frame f = renderFrameWithHost(r.get(), vol.get(), kW, kH,
                                        std::vector<float>(pixels, behind), ISC_DEPTH_EYE);
    EXPECT_TRUE(sameBits(f, plain));
  }
}

TEST(HostDepth, BoundingSurfaceStaysConservativeWhenTheHostMoves) {
  // Frame 1 hides the whole volume behind the host's geometry; frame 2,
  // same view, has no host: it must show all that minmax shows.
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
    SCOPED_TRACE(methodName(method));
    RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
    ASSERT_EQ(setSurface(r.get(), -16.0), ISC_OK);
    const Frame minmax = renderFrame(r.get(), vol.get(), kW, kH);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
    const size_t pixels = size_t(kW) * kH;
    for (float near : {30.0f, 70.0f}) {
      SCOPED_TRACE(near);
      Frame hidden = renderFrameWithHost(r.get(), vol.get(), kW, kH,
                                         std::vector<float>(pixels, near), ISC_DEPTH_EYE);
      ASSERT_EQ(hidden.status, ISC_OK) << hidden.message;
      const Frame after = renderFrame(r.get(), vol.get(), kW, kH);
      EXPECT_EQ(after.stats.full_frame, 0u);
      EXPECT_TRUE(sameBits(after, minmax));
    }
  }
}

TEST(HostDepth, BadBuffersAreRefused) {
  AnalyticVolume v = radial(16);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(frontCamera(), ISC_INTERSECT_LINEAR);
  ASSERT_EQ(setSurface(r.get(), -5.0), ISC_OK);
  std::vector<float> host(size_t(kW) * kH + 1, 50.0f);
  std::vector<uint8_t> rgba(size_t(kW) * kH * 4, 7);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba.data();
  fb.rgba_pitch = size_t(kW) * 4;
  fb.host_depth = host.data();
  fb.host_depth_pitch = size_t(kW) * 4 - 4;
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  fb.host_depth_pitch = size_t(kW) * 4;
  fb.host_depth_mode = 9;
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  fb.host_depth_mode = ISC_DEPTH_EYE;
  fb.host_depth = reinterpret_cast<const float *>(reinterpret_cast<const uint8_t *>(host.data()) + 1);
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  for (uint8_t b : rgba) ASSERT_EQ(b, 7) << "nothing written on failure";
  // A caller built against v0.2 passes the shorter struct: still accepted.
  fb.host_depth = nullptr;
  fb.struct_size = uint32_t(offsetof(isc_frame_buffers, host_depth));
  EXPECT_EQ(isc_renderer_render(r.get(), vol.get(), &fb, nullptr), ISC_OK);
}

// --- picking ---------------------------------------------------------------------------

TEST(Pick, TheFirstVisibleSurfaceAsTheImageShowsIt) {
  AnalyticVolume v = sphereField(48, 48, 48, {1, 1, 1}, kC, 14.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  const isc_camera cam = frontCamera();
  RendererPtr r = makeR(cam, ISC_INTERSECT_EXACT);
  ASSERT_EQ(setSurface(r.get(), 0.0), ISC_OK);
  const Frame f = renderFrame(r.get(), vol.get(), kW, kH);
  const Vec3 eye = kC + Vec3(40, -62, 27);
  int picked = 0;
  for (uint32_t y = 0; y < kH; y += 5)
    for (uint32_t x = 0; x < kW; x += 5) {
      isc_pick_result p;
      isc_pick_result_init(&p);
      ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), x, y, &p), ISC_OK);
      const float d = f.depth[size_t(y) * kW + x];
      ASSERT_EQ(p.hit != 0, std::isfinite(d)) << x << "," << y;
      if (!p.hit) continue;
      ++picked;
      EXPECT_NEAR(p.depth, d, 1e-5 * d);
      const Vec3 pos(p.position[0], p.position[1], p.position[2]);
      EXPECT_NEAR(length(pos - kC), 14.0, 0.02);
      const Vec3 n(p.normal[0], p.normal[1], p.normal[2]);
      EXPECT_NEAR(length(n), 1.0, 1e-9);
      EXPECT_GT(dot(n, normalize(pos - kC)), 0.99);
      EXPECT_NEAR(p.value, 0.0, 0.05);
      EXPECT_NEAR(p.t, length(pos - eye), 1e-6 * p.t);
      EXPECT_EQ(p.surface, 0);
      EXPECT_EQ(p.cap, 0);
    }
  EXPECT_GT(picked, 20);
}

TEST(Pick, SurfaceIndexCapAndHostDepth) {
  AnalyticVolume v = radial();
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r = makeR(topOrtho(), ISC_INTERSECT_EXACT);
  // Given inner first: indices are the caller's.
  ASSERT_EQ(setSurfaces(r.get(), {{-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}},
                                  {-20.0f, {0.3f, 0.6f, 0.9f, 0.0f}}}),
            ISC_OK);
  isc_pick_result p;
  isc_pick_result_init(&p);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 2, kH / 2, &p), ISC_OK);
  ASSERT_TRUE(p.hit);
  EXPECT_EQ(p.surface, 0) << "the invisible outer one is passed";
  EXPECT_NEAR(p.depth, 100.0 - 11.0, 0.3);  // the centre pixel is near the axis
  ASSERT_EQ(setSurfaces(r.get(), {{-11.0f, {0.9f, 0.5f, 0.2f, 1.0f}},
                                  {-20.0f, {0.3f, 0.6f, 0.9f, 0.5f}}}),
            ISC_OK);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 2, kH / 2, &p), ISC_OK);
  EXPECT_EQ(p.surface, 1);
  // A cap: the plane z = c.z keeping the lower half; the cap's normal is
  // the plane's, towards the eye (+z).
  const double plane[4] = {0, 0, -1, kC.z};
  ASSERT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 2, kH / 2, &p), ISC_OK);
  ASSERT_TRUE(p.hit);
  EXPECT_EQ(p.cap, 1);
  EXPECT_EQ(p.surface, 0) << "the cap cuts the inner solid";
  EXPECT_NEAR(p.depth, 100.0, 1e-6);
  EXPECT_NEAR(p.normal[2], 1.0, 1e-9);
  EXPECT_NEAR(p.value, -std::sqrt(std::pow(p.position[0] - kC.x, 2) + std::pow(p.position[1] - kC.y, 2)),
              0.3);
  // The host's geometry of the last render hides it.
  const std::vector<float> host(size_t(kW) * kH, 50.0f);
  ASSERT_EQ(renderFrameWithHost(r.get(), vol.get(), kW, kH, host, ISC_DEPTH_EYE).status, ISC_OK);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 2, kH / 2, &p), ISC_OK);
  EXPECT_EQ(p.hit, 0);
  ASSERT_EQ(renderFrame(r.get(), vol.get(), kW, kH).status, ISC_OK);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 2, kH / 2, &p), ISC_OK);
  EXPECT_EQ(p.hit, 1);
  // A new viewport drops it, even one of as many pixels in another layout.
  ASSERT_EQ(renderFrameWithHost(r.get(), vol.get(), kW, kH, host, ISC_DEPTH_EYE).status, ISC_OK);
  ASSERT_EQ(isc_renderer_set_viewport(r.get(), kW / 2, kH * 2), ISC_OK);
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), kW / 4, kH, &p), ISC_OK);
  EXPECT_EQ(p.hit, 1);
}

TEST(Pick, BadArgumentsWriteNothing) {
  AnalyticVolume v = radial(16);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol);
  RendererPtr r(isc_renderer_create(8, 8));
  ASSERT_TRUE(r);
  isc_pick_result p;
  std::memset(&p, 0x5a, sizeof p);
  p.struct_size = sizeof p;
  const isc_pick_result before = p;
  EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), 1, 1, &p), ISC_ERROR_INVALID_OPERATION);
  ASSERT_EQ(setSurface(r.get(), -5.0), ISC_OK);
  EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), 8, 1, &p), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), 1, 8, &p), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_pick(nullptr, vol.get(), 1, 1, &p), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_pick(r.get(), nullptr, 1, 1, &p), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), 1, 1, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  p.struct_size = 4;
  EXPECT_EQ(isc_renderer_pick(r.get(), vol.get(), 1, 1, &p), ISC_ERROR_INVALID_ARGUMENT);
  p.struct_size = sizeof p;
  EXPECT_EQ(std::memcmp(&p, &before, sizeof p), 0);
  // A shorter (older) struct: only its prefix is written.
  p.struct_size = 8;
  ASSERT_EQ(isc_renderer_pick(r.get(), vol.get(), 4, 4, &p), ISC_OK);
  EXPECT_EQ(std::memcmp(reinterpret_cast<const uint8_t *>(&p) + 8,
                        reinterpret_cast<const uint8_t *>(&before) + 8, sizeof p - 8),
            0);
}

}  // namespace
