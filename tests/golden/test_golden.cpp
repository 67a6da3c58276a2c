/**
 * \file test_golden.cpp
 * \brief Golden images: deterministic scenes through the C API, compared
 *        with the committed PNGs in tests/golden/.
 *
 * Rule: a pixel differs when any channel differs by more than 2/255; a
 * scene fails when more than 0.1% of its pixels differ (16 of 128x128).
 * Every scene is 128x128, one thread, an opaque background.
 *
 * ISC_GOLDEN_UPDATE=1 rewrites the goldens instead of comparing (that is
 * `make golden-update`); review the new images before committing them. A
 * missing golden is a failure, never silently created. On failure the
 * actual image and a diff image (differences x16; red where beyond the
 * tolerance) are written to <build>/tests/golden_out/ and their paths
 * printed.
 */
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "capi_util.h"
#include "test_io.h"
#include "volumes.h"

#ifndef ISC_GOLDEN_DIR
#error "ISC_GOLDEN_DIR must be defined by the build"
#endif
#ifndef ISC_GOLDEN_OUT_DIR
#error "ISC_GOLDEN_OUT_DIR must be defined by the build"
#endif

using namespace isct;

namespace {

constexpr uint32_t kSize = 128;
constexpr int kTolerance = 2;           // per channel, of 255
constexpr double kMaxDiffering = 0.001;  // fraction of the pixels

bool updating() {
  const char *e = std::getenv("ISC_GOLDEN_UPDATE");
  return e && std::strcmp(e, "1") == 0;
}

struct SceneSetup {
  isc_camera camera;
  double iso;
  float rgba[4] = {0.9f, 0.85f, 0.8f, 1.0f};
  int method = ISC_METHOD_MINMAX;
  int intersect = ISC_INTERSECT_LINEAR;
  float step = 1.0f;
  int secant = 2;
  /** Several surfaces instead of iso/rgba (issue 4's scenes). */
  std::vector<isc_isosurface> surfaces;
  /** Anything else to set: clip planes, box, caps. */
  std::function<void(isc_renderer *)> extra;
  /** The host's eye depth (kSize x kSize, top-down), if any. */
  std::vector<float> host;
};

void runGolden(const std::string &name, const isc_volume *vol, const SceneSetup &s) {
  RendererPtr r(isc_renderer_create(kSize, kSize));
  ASSERT_TRUE(r) << isc_last_error_message();
  const float bg[4] = {0.08f, 0.09f, 0.12f, 1.0f};
  ASSERT_EQ(isc_renderer_set_background(r.get(), bg), ISC_OK);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &s.camera), ISC_OK);
  if (s.surfaces.empty())
    ASSERT_EQ(setSurface(r.get(), s.iso, s.rgba[0], s.rgba[1], s.rgba[2], s.rgba[3]), ISC_OK);
  else
    ASSERT_EQ(isc_renderer_set_isosurfaces(r.get(), s.surfaces.data(), uint32_t(s.surfaces.size())),
              ISC_OK);
  if (s.extra) s.extra(r.get());
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, s.method), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, s.intersect), ISC_OK);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, s.step), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_SECANT_STEPS, s.secant), ISC_OK);
  Frame f = s.host.empty()
                ? renderFrame(r.get(), vol, kSize, kSize, ISC_DEPTH_EYE)
                : renderFrameWithHost(r.get(), vol, kSize, kSize, s.host, ISC_DEPTH_EYE);
  ASSERT_EQ(f.status, ISC_OK) << f.message;
  int hits = 0;
  for (float d : f.depth) hits += std::isfinite(d);
  EXPECT_GT(hits, int(kSize * kSize / 20)) << name << ": the surface should be in view";

  const std::string golden = std::string(ISC_GOLDEN_DIR) + "/" + name + ".png";
  std::string err;
  if (updating()) {
    ASSERT_TRUE(writePngRgba(golden, kSize, kSize, f.rgba.data(), 0, &err)) << err;
    std::printf("[golden] updated %s (%d surface pixels): review it before committing\n",
                golden.c_str(), hits);
    return;
  }
  if (!fileExists(golden)) {
    FAIL() << "golden image " << golden << " is missing: run `make golden-update` "
           << "(ISC_GOLDEN_UPDATE=1 ctest -L golden) and review the new images";
  }
  uint32_t gw = 0, gh = 0;
  std::vector<uint8_t> g;
  ASSERT_TRUE(readPngRgba(golden, &gw, &gh, &g, &err)) << err;
  ASSERT_EQ(gw, kSize);
  ASSERT_EQ(gh, kSize);
  int differing = 0, maxDelta = 0;
  std::vector<uint8_t> diff(f.rgba.size());
  for (size_t p = 0; p < size_t(kSize) * kSize; ++p) {
    int worst = 0;
    for (int c = 0; c < 4; ++c) {
      int d = std::abs(int(f.rgba[4 * p + c]) - int(g[4 * p + c]));
      worst = std::max(worst, d);
      if (c < 3) diff[4 * p + c] = uint8_t(std::min(255, d * 16));
    }
    diff[4 * p + 3] = 255;
    maxDelta = std::max(maxDelta, worst);
    if (worst > kTolerance) {
      ++differing;
      diff[4 * p + 0] = 255;
      diff[4 * p + 1] = 0;
      diff[4 * p + 2] = 0;
    }
  }
  const int allowed = int(kMaxDiffering * kSize * kSize);
  std::printf("[golden] %s: %d pixels beyond %d/255 (allowed %d), largest channel difference %d\n",
              name.c_str(), differing, kTolerance, allowed, maxDelta);
  if (differing > allowed) {
    ::mkdir(ISC_GOLDEN_OUT_DIR, 0755);
    std::string actual = std::string(ISC_GOLDEN_OUT_DIR) + "/" + name + "_actual.png";
    std::string diffPath = std::string(ISC_GOLDEN_OUT_DIR) + "/" + name + "_diff.png";
    std::string e1, e2;
    bool ok1 = writePngRgba(actual, kSize, kSize, f.rgba.data(), 0, &e1);
    bool ok2 = writePngRgba(diffPath, kSize, kSize, diff.data(), 0, &e2);
    ADD_FAILURE() << name << ": " << differing << " pixels differ from " << golden << " by more than "
                  << kTolerance << "/255 (allowed " << allowed << "; largest difference " << maxDelta
                  << ").\n  actual: " << (ok1 ? actual : e1) << "\n  diff:   " << (ok2 ? diffPath : e2)
                  << "\n  If the change is intended, run `make golden-update` and review the images.";
  }
}

// --- the scenes ------------------------------------------------------------------------
const CtSample *ctSample(std::string *err) {
  static CtSample ct;
  static bool loaded = false, ok = false;
  static std::string why;
  if (!loaded) {
    loaded = true;
    ok = loadCtSample(&ct, &why);
  }
  if (!ok) *err = why;
  return ok ? &ct : nullptr;
}

// Direction from the target to the eye: azimuth around +z from -y (the
// face side of the CT head), elevation above the xy plane.
Vec3 orbitDir(double az_deg, double el_deg) {
  const double d2r = 3.14159265358979323846 / 180.0;
  double a = az_deg * d2r, e = el_deg * d2r;
  return Vec3(std::sin(a) * std::cos(e), -std::cos(a) * std::cos(e), std::sin(e));
}

// The head fills most of the frame: it spans about 254 x 254 x 232 world
// units (mm), the skull in the upper part.
const Vec3 kHeadTarget(127, 127, 122);

// (a) A sphere, exact mode, perspective.
TEST(Golden, SphereExactPerspective) {
  Vec3 c(31.7, 32.2, 31.4);
  AnalyticVolume v = sphereField(64, 64, 64, {1, 1, 1}, c, 22.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(c + Vec3(45, -70, 30), c, {0, 0, 1}, 35, 1.0, 10, 300);
  s.iso = v.iso;
  s.intersect = ISC_INTERSECT_EXACT;
  s.rgba[0] = 0.9f; s.rgba[1] = 0.55f; s.rgba[2] = 0.35f;
  runGolden("sphere_exact_perspective", vol.get(), s);
}

// (b) The shipped CT head, skin (-500 HU), linear, perspective, upright.
TEST(Golden, CtHeadSkinLinearPerspective) {
  std::string err;
  const CtSample *ct = ctSample(&err);
  ASSERT_TRUE(ct) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(kHeadTarget + orbitDir(30, 10) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  s.iso = -500;
  s.intersect = ISC_INTERSECT_LINEAR;
  s.rgba[0] = 0.95f; s.rgba[1] = 0.78f; s.rgba[2] = 0.65f;
  runGolden("ct_head_skin_linear_perspective", vol.get(), s);
}

// (c) The shipped CT head, bone (400 HU), secant:2, orthographic.
TEST(Golden, CtHeadBoneSecantOrthographic) {
  std::string err;
  const CtSample *ct = ctSample(&err);
  ASSERT_TRUE(ct) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = ortho(kHeadTarget + orbitDir(-40, 15) * 520.0, kHeadTarget, {0, 0, 1}, 135, 1.0, 300, 800);
  s.iso = 400;
  s.intersect = ISC_INTERSECT_SECANT;
  s.secant = 2;
  s.rgba[0] = 0.95f; s.rgba[1] = 0.93f; s.rgba[2] = 0.85f;
  runGolden("ct_head_bone_secant2_orthographic", vol.get(), s);
}

// (d) Anisotropic spacing (1, 1, 2.5): a torus, round in world space,
// sample mode.
TEST(Golden, TorusAnisotropicSample) {
  Mat4 m = Mat4::identity();
  m(2, 2) = 2.5;
  Vec3 c(31.5, 31.5, 23.75);
  AnalyticVolume v = torusField(64, 64, 20, m, false, c, 20.0, 8.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(c + Vec3(0, -80, 70), c, {0, 0, 1}, 40, 1.0, 10, 300);
  s.iso = v.iso;
  s.intersect = ISC_INTERSECT_SAMPLE;
  s.step = 0.5f;
  s.rgba[0] = 0.4f; s.rgba[1] = 0.75f; s.rgba[2] = 0.9f;
  runGolden("torus_anisotropic_sample", vol.get(), s);
}

// (e) A sheared index-to-world matrix: a world-space sphere (round on
// screen) resting on a plate that is flat in index space (a sheared slab in
// world space), linear mode.
TEST(Golden, ShearedMatrixLinear) {
  Mat4 m = Mat4::identity();
  m(0, 2) = 0.6;   // x += 0.6 k
  m(1, 2) = -0.3;  // y -= 0.3 k
  m(0, 3) = 5.0;   // an origin
  const int n[3] = {56, 56, 48};
  Vec3 c = transformPoint(m, Vec3(27.5, 27.5, 26.0));
  Mat4 inv;
  ASSERT_TRUE(invert(m, &inv));
  AnalyticVolume v = sampleWorld("sheared", n[0], n[1], n[2], m, true, [&](Vec3 p) {
    double sphere = 16.0 - length(p - c);
    double k = transformPoint(inv, p).z;
    double plate = std::min(k - 3.0, 8.0 - k);
    return std::max(sphere, plate);
  });
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  Vec3 target = transformPoint(m, Vec3(27.5, 27.5, 16.0));
  s.camera = lookAt(target + orbitDir(25, 25) * 130.0, target, {0, 0, 1}, 40, 1.0, 40, 250);
  s.iso = 0.0;
  s.intersect = ISC_INTERSECT_LINEAR;
  s.rgba[0] = 0.7f; s.rgba[1] = 0.9f; s.rgba[2] = 0.5f;
  runGolden("sheared_matrix_linear", vol.get(), s);
}

// (f) Marschner-Lobb (64^3), exact mode, from high above: the eye is over
// the top face, so no ray enters the box through a side wall inside the
// solid (what such rays show is not specified; see the analytic tests).
TEST(Golden, MarschnerLobbExact) {
  AnalyticVolume v = marschnerLobb(64);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  const Vec3 target(31.5, 31.5, 31.5);
  s.camera = lookAt(target + orbitDir(-20, 75) * 125.0, target, {0, 0, 1}, 40, 1.0, 30, 250);
  s.iso = v.iso;
  s.intersect = ISC_INTERSECT_EXACT;
  s.rgba[0] = 0.85f; s.rgba[1] = 0.85f; s.rgba[2] = 0.95f;
  runGolden("marschner_lobb_exact", vol.get(), s);
}

// (g) The CT head in profile, skin, brute force and exact mode: pins the
// brute method's image too.
TEST(Golden, CtHeadSkinBruteExact) {
  std::string err;
  const CtSample *ct = ctSample(&err);
  ASSERT_TRUE(ct) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(kHeadTarget + orbitDir(-90, 0) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  s.iso = -500;
  s.method = ISC_METHOD_BRUTE;
  s.intersect = ISC_INTERSECT_EXACT;
  s.rgba[0] = 0.95f; s.rgba[1] = 0.78f; s.rgba[2] = 0.65f;
  runGolden("ct_head_skin_brute_exact_profile", vol.get(), s);
}

// --- issue 4: several surfaces, clipping with caps, host depth -------------------

// (h) The CT head, skin (-500 HU) at 30% opacity over opaque bone (400 HU),
// in one pass: the paper's Figure 8 scene.
TEST(Golden, CtHeadSkinOverBone) {
  std::string err;
  const CtSample *ct = ctSample(&err);
  ASSERT_TRUE(ct) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(kHeadTarget + orbitDir(30, 10) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  s.surfaces = {{-500.0f, {0.95f, 0.78f, 0.65f, 0.3f}}, {400.0f, {0.95f, 0.93f, 0.85f, 1.0f}}};
  runGolden("ct_head_skin_over_bone", vol.get(), s);
}

// (i) The CT head cut by a plane through its middle (the half towards the
// camera removed), skin and bone opaque, caps through a soft-tissue window
// (level 40, width 400 HU).
TEST(Golden, CtHeadCutWithCaps) {
  std::string err;
  const CtSample *ct = ctSample(&err);
  ASSERT_TRUE(ct) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  const Vec3 dir = orbitDir(30, 10);
  s.camera = lookAt(kHeadTarget + dir * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  s.surfaces = {{-500.0f, {0.95f, 0.78f, 0.65f, 1.0f}}, {400.0f, {0.95f, 0.93f, 0.85f, 1.0f}}};
  // Keep what lies behind the plane through the target facing the camera.
  const double plane[4] = {-dir.x, -dir.y, -dir.z, dot(dir, kHeadTarget)};
  s.extra = [plane](isc_renderer *r) {
    ASSERT_EQ(isc_renderer_set_clip_planes(r, plane, 1), ISC_OK);
    ASSERT_EQ(isc_renderer_set_float(r, ISC_PARAM_CAP_LEVEL, 40.0f), ISC_OK);
    ASSERT_EQ(isc_renderer_set_float(r, ISC_PARAM_CAP_WIDTH, 400.0f), ISC_OK);
  };
  runGolden("ct_head_cut_with_caps", vol.get(), s);
}

// (j) Two nested analytic shells (a radial field, radii 24 and 14 voxels):
// the outer at 35% opacity over the opaque inner, exact mode.
TEST(Golden, NestedShellsExact) {
  const Vec3 c(31.7, 32.2, 31.4);
  AnalyticVolume v = sampleWorld("radial", 64, 64, 64, Mat4::identity(), false,
                                 [&](Vec3 p) { return -length(p - c); });
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(c + Vec3(45, -70, 30), c, {0, 0, 1}, 35, 1.0, 10, 300);
  s.intersect = ISC_INTERSECT_EXACT;
  s.surfaces = {{-24.0f, {0.55f, 0.75f, 0.95f, 0.35f}}, {-14.0f, {0.95f, 0.6f, 0.3f, 1.0f}}};
  runGolden("nested_shells_exact", vol.get(), s);
}

// (k) A sphere behind and in front of the host's geometry: a plane of eye
// depth rising from left to right cuts through it.
TEST(Golden, HostDepthOcclusion) {
  const Vec3 c(31.7, 32.2, 31.4);
  AnalyticVolume v = sphereField(64, 64, 64, {1, 1, 1}, c, 22.0);
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  SceneSetup s;
  s.camera = lookAt(c + Vec3(45, -70, 30), c, {0, 0, 1}, 35, 1.0, 10, 300);
  s.iso = v.iso;
  s.intersect = ISC_INTERSECT_LINEAR;
  s.rgba[0] = 0.9f; s.rgba[1] = 0.55f; s.rgba[2] = 0.35f;
  const double centre = length(Vec3(45, -70, 30));
  s.host.resize(size_t(kSize) * kSize);
  for (uint32_t y = 0; y < kSize; ++y)
    for (uint32_t x = 0; x < kSize; ++x)
      s.host[size_t(y) * kSize + x] = float(centre - 30.0 + 60.0 * x / (kSize - 1));
  runGolden("host_depth_occlusion", vol.get(), s);
}

}  // namespace
