/**
 * \file test_bsurf.cpp
 * \brief The paper's acceleration against plain min-max and brute force,
 * through the C API: isbs / isbs-full images of a turntable against
 * minmax images of the same views (the pixel-difference budget of the
 * issue), PARC against brute force, both polygon backends, the
 * full-frame rules, and a surface hidden in one frame and exposed by a
 * 90-degree turn.
 */
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

#include "capi_util.h"

using namespace isct;

namespace {

const CtSample *ctSample() {
  static CtSample ct;
  static bool loaded = false, ok = false;
  if (!loaded) {
    loaded = true;
    std::string why;
    ok = loadCtSample(&ct, &why);
  }
  return ok ? &ct : nullptr;
}

const Vec3 kHeadTarget(127, 127, 122);

Vec3 orbitDir(double az_deg, double el_deg) {
  const double d2r = 3.14159265358979323846 / 180.0;
  const double a = az_deg * d2r, e = el_deg * d2r;
  return Vec3(std::sin(a) * std::cos(e), -std::cos(a) * std::cos(e), std::sin(e));
}

/** Pixels whose colour differs by more than 2/255 in any channel. */
size_t differingPixels(const Frame &a, const Frame &b) {
  size_t n = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) {
    bool differs = false;
    for (int c = 0; c < 4; ++c) differs |= std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])) > 2;
    n += differs;
  }
  return n;
}

RendererPtr makeRenderer(int method, int backend, uint32_t size) {
  RendererPtr r(isc_renderer_create(size, size));
  EXPECT_TRUE(r);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, backend), ISC_OK);
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 2), ISC_OK);
  // These tests hold the bounding surface to its rules, in views whose rays
  // start inside the volume too (isbs-full renders those as minmax frames
  // unless asked: BoundingSurface.CutViewsAreMinMaxFramesByDefault).
  EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BSURF_CUT_VIEWS, 1), ISC_OK);
  return r;
}

struct TurntableResult {
  size_t differing = 0, pixels = 0, fullFrames = 0, ruledOut = 0;
};

/** Renders `frames` views turning `step_deg` about z with `method` and
 *  with `reference`, comparing each pair. */
TurntableResult turntable(const isc_volume *vol, double iso, int method, int reference, int backend,
                          double step_deg, int frames, float max_angle = 30.0f) {
  const uint32_t kSize = 128;
  RendererPtr r = makeRenderer(method, backend, kSize);
  RendererPtr ref = makeRenderer(reference, ISC_POLY_CPU, kSize);
  EXPECT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_BSURF_MAX_ANGLE, max_angle), ISC_OK);
  EXPECT_EQ(setSurface(r.get(), iso), ISC_OK);
  EXPECT_EQ(setSurface(ref.get(), iso), ISC_OK);
  TurntableResult out;
  for (int f = 0; f < frames; ++f) {
    const isc_camera cam =
        lookAt(kHeadTarget + orbitDir(30 + f * step_deg, 15) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
    EXPECT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
    EXPECT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
    const Frame a = renderFrame(r.get(), vol, kSize, kSize);
    const Frame b = renderFrame(ref.get(), vol, kSize, kSize);
    EXPECT_EQ(a.status, ISC_OK) << a.message;
    EXPECT_EQ(b.status, ISC_OK) << b.message;
    out.differing += differingPixels(a, b);
    out.pixels += a.rgba.size() / 4;
    out.fullFrames += a.stats.full_frame;
    out.ruledOut += a.stats.rays_ruled_out;
  }
  return out;
}

/** A zero-copy n^3 volume of the caller's voxels. */
VolumePtr cubeVolume(isc_voxel_type type, const void *voxels, int n) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = type;
  d.data = voxels;
  d.dims[0] = d.dims[1] = d.dims[2] = uint64_t(n);
  return VolumePtr(isc_volume_create(&d));
}

int backends(int *list) {
  int n = 0;
  list[n++] = ISC_POLY_CPU;
  if (isc_has_feature(ISC_FEATURE_OSMESA)) list[n++] = ISC_POLY_GL;
  return n;
}

}  // namespace

// The accuracy target: at most 0.05% of pixels differ from minmax
// over a 5-degree turntable, for skin and bone, on both backends.
TEST(BoundingSurface, TurntableMatchesMinMax) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  int list[2];
  const int nb = backends(list);
  for (int b = 0; b < nb; ++b)
    for (double iso : {-500.0, 400.0}) {
      SCOPED_TRACE(testing::Message() << "backend " << list[b] << " iso " << iso);
      const TurntableResult t = turntable(vol.get(), iso, ISC_METHOD_ISBS_FULL, ISC_METHOD_MINMAX, list[b], 5.0, 12);
      EXPECT_EQ(t.fullFrames, 1u) << "only the first frame has no previous one";
      EXPECT_GT(t.ruledOut, t.pixels / 10) << "the surface should rule out many pixels";
      EXPECT_LE(double(t.differing), 0.0005 * double(t.pixels)) << t.differing << " of " << t.pixels;
      std::printf("isbs-full vs minmax, backend %d, iso %g: %zu of %zu pixels differ\n", list[b], iso,
                  t.differing, t.pixels);
    }
}

// isbs (no min-max) against brute force, the paper's case 3 against case 1.
TEST(BoundingSurface, IsbsMatchesBruteForce) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  const TurntableResult t = turntable(vol.get(), 400.0, ISC_METHOD_ISBS, ISC_METHOD_BRUTE, ISC_POLY_CPU, 5.0, 8);
  EXPECT_EQ(t.fullFrames, 1u);
  EXPECT_LE(double(t.differing), 0.0005 * double(t.pixels)) << t.differing << " of " << t.pixels;
}

// Beyond the maximum angle a full frame is rendered; larger steps with the
// limit lifted stay close to minmax (reported, the budget is for 5 degrees).
TEST(BoundingSurface, MaxAngleAndLargeSteps) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  const TurntableResult limited = turntable(vol.get(), 400.0, ISC_METHOD_ISBS_FULL, ISC_METHOD_MINMAX,
                                            ISC_POLY_CPU, 45.0, 4, 30.0f);
  EXPECT_EQ(limited.fullFrames, 4u) << "45-degree turns exceed the 30-degree limit";
  EXPECT_EQ(limited.differing, 0u) << "full frames are minmax frames";
  for (double step : {20.0, 45.0, 90.0, 120.0, 150.0}) {
    const TurntableResult t = turntable(vol.get(), 400.0, ISC_METHOD_ISBS_FULL, ISC_METHOD_MINMAX,
                                        ISC_POLY_CPU, step, 6, 180.0f);
    EXPECT_EQ(t.fullFrames, 1u);
    EXPECT_LE(double(t.differing), 0.005 * double(t.pixels)) << "step " << step;
    std::printf("step %g: %zu of %zu pixels differ\n", step, t.differing, t.pixels);
  }
}

// A surface hidden behind another in one frame and exposed by a 90-degree
// turn must not be lost: a ball behind a slab seen from -y, then from +x.
TEST(BoundingSurface, SurfaceExposedByATurnIsFound) {
  AnalyticVolume v = sampleWorld("slab and ball", 48, 48, 48, Mat4::identity(), false, [](Vec3 p) {
    const bool slab = p.y >= 6 && p.y <= 9 && p.x >= 4 && p.x <= 43 && p.z >= 4 && p.z <= 43;
    const double dx = p.x - 24.0, dy = p.y - 30.0, dz = p.z - 24.0;
    const bool ball = dx * dx + dy * dy + dz * dz < 64.0;  // behind the slab, seen from -y
    return slab || ball ? 1.0 : 0.0;
  });
  v.iso = 0.5;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const Vec3 c(23.5, 23.5, 23.5);
  int list[2];
  const int nb = backends(list);
  for (int b = 0; b < nb; ++b) {
    SCOPED_TRACE(list[b]);
    RendererPtr r = makeRenderer(ISC_METHOD_ISBS_FULL, list[b], 96);
    RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, 96);
    ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_BSURF_MAX_ANGLE, 180.0f), ISC_OK);
    ASSERT_EQ(setSurface(r.get(), v.iso), ISC_OK);
    ASSERT_EQ(setSurface(ref.get(), v.iso), ISC_OK);
    const isc_camera front = lookAt(c + Vec3(0, -150, 0), c, {0, 0, 1}, 30, 1.0, 50, 300);
    const isc_camera side = lookAt(c + Vec3(150, 0, 0), c, {0, 0, 1}, 30, 1.0, 50, 300);
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &front), ISC_OK);
    const Frame f0 = renderFrame(r.get(), vol.get(), 96, 96);
    ASSERT_EQ(f0.status, ISC_OK);
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &side), ISC_OK);
    ASSERT_EQ(isc_renderer_set_camera(ref.get(), &side), ISC_OK);
    const Frame f1 = renderFrame(r.get(), vol.get(), 96, 96);
    const Frame g = renderFrame(ref.get(), vol.get(), 96, 96);
    ASSERT_EQ(f1.status, ISC_OK);
    EXPECT_EQ(f1.stats.full_frame, 0u) << "the turn must use the bounding surface";
    // The ball is seen from the side at the centre of the image.
    EXPECT_LT(g.depthAt(48, 48), 200.0f) << "the reference sees the ball";
    EXPECT_EQ(differingPixels(f1, g), 0u);
    if (getenv("ISC_DEBUG_BSURF"))
      for (uint32_t yy = 0; yy < 96; yy += 4) {
        for (uint32_t xx = 0; xx < 96; xx += 2)
          std::printf("%c", std::isinf(g.depthAt(xx, yy)) ? (std::isinf(f1.depthAt(xx, yy)) ? '.' : '+')
                            : std::isinf(f1.depthAt(xx, yy)) ? 'X' : (f1.depthAt(xx, yy) == g.depthAt(xx, yy) ? 'o' : 'd'));
        std::printf("\n");
      }
    size_t depthMismatch = 0;
    for (size_t i = 0; i < g.depth.size(); ++i)
      depthMismatch += !(f1.depth[i] == g.depth[i] || (std::isinf(f1.depth[i]) && std::isinf(g.depth[i])));
    EXPECT_EQ(depthMismatch, 0u);
  }
}

/** A 48^3 volume (its own copy of the voxels), 1 inside the ball of
 *  `radius` around `centre`, else 0 (isosurface 0.5); null on failure. */
VolumePtr ballVolume(Vec3 centre, double radius) {
  const AnalyticVolume v = sampleWorld("a ball", 48, 48, 48, Mat4::identity(), false, [&](Vec3 p) {
    const double dx = p.x - centre.x, dy = p.y - centre.y, dz = p.z - centre.z;
    return dx * dx + dy * dy + dz * dz < radius * radius ? 1.0 : 0.0;
  });
  return makeVolume(v, ISC_VOLUME_COPY);
}

/** The +y axis turned by deg degrees about +z (towards +x). */
Vec3 turnedY(double deg) {
  const double a = deg * M_PI / 180.0;
  return Vec3(std::sin(a), std::cos(a), 0.0);
}

/** Renders `before`, then `after`, with isbs and isbs-full (both
 *  backends) at size x size: the turned frame must use the bounding
 *  surface, rule out more than `ruledOut` pixels (no bound if negative)
 *  and match minmax's frame of `after` exactly. `setup` prepares each
 *  renderer, minmax's too. Returns minmax's hit count. */
uint64_t expectTurnMatchesMinMax(const isc_volume *vol, double iso, const isc_camera &before,
                                 const isc_camera &after, uint32_t size, int64_t ruledOut,
                                 const std::function<void(isc_renderer *)> &setup) {
  RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, size);
  EXPECT_EQ(setSurface(ref.get(), iso), ISC_OK);
  setup(ref.get());
  EXPECT_EQ(isc_renderer_set_camera(ref.get(), &after), ISC_OK);
  const Frame g = renderFrame(ref.get(), vol, size, size);
  EXPECT_EQ(g.status, ISC_OK);
  int list[2];
  const int nb = backends(list);
  for (int b = 0; b < nb; ++b)
    for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
      SCOPED_TRACE(testing::Message() << "backend " << list[b] << " method " << method);
      RendererPtr r = makeRenderer(method, list[b], size);
      EXPECT_EQ(setSurface(r.get(), iso), ISC_OK);
      setup(r.get());
      EXPECT_EQ(isc_renderer_set_camera(r.get(), &before), ISC_OK);
      EXPECT_EQ(renderFrame(r.get(), vol, size, size).status, ISC_OK);
      EXPECT_EQ(isc_renderer_set_camera(r.get(), &after), ISC_OK);
      const Frame f = renderFrame(r.get(), vol, size, size);
      EXPECT_EQ(f.status, ISC_OK);
      EXPECT_EQ(f.stats.full_frame, 0u) << "the turn must use the bounding surface";
      if (ruledOut >= 0) {
        EXPECT_GT(f.stats.rays_ruled_out, uint64_t(ruledOut))
            << "the surface should rule out pixels";
      }
      EXPECT_EQ(differingPixels(f, g), 0u);
      EXPECT_EQ(f.stats.rays_hit, g.stats.rays_hit);
    }
  return g.stats.rays_hit;
}

/** expectTurnMatchesMinMax with the angle limit at max_angle, where
 *  minmax must see nothing before the turn and more than 20 hits after
 *  it. `setup` prepares each renderer (clipping). */
void expectTurnFindsTheUnseen(const isc_volume *vol, double iso, const isc_camera &before,
                              const isc_camera &after, uint32_t size, float max_angle,
                              const std::function<void(isc_renderer *)> &setup =
                                  [](isc_renderer *) {}) {
  RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, size);
  ASSERT_EQ(setSurface(ref.get(), iso), ISC_OK);
  setup(ref.get());
  ASSERT_EQ(isc_renderer_set_camera(ref.get(), &before), ISC_OK);
  const Frame g0 = renderFrame(ref.get(), vol, size, size);
  ASSERT_EQ(g0.status, ISC_OK);
  EXPECT_EQ(g0.stats.rays_hit, 0u) << "the surface starts out of the reference's sight";
  const uint64_t hits = expectTurnMatchesMinMax(
      vol, iso, before, after, size, -1, [&](isc_renderer *r) {
        setup(r);
        ASSERT_EQ(isc_renderer_set_float(r, ISC_PARAM_BSURF_MAX_ANGLE, max_angle), ISC_OK);
      });
  EXPECT_GT(hits, 20u) << "the reference sees the surface after the turn";
}

// Where the far plane cuts the box, a miss saw nothing beyond it: a ball
// beyond the far plane seen from -y comes inside it after a 25-degree turn
// and must be found (docs/bsurf.md, "What a frame saves").
TEST(BoundingSurface, SurfaceBeyondTheFarPlaneIsFoundWhenTurnedIn) {
  const Vec3 c(23.5, 23.5, 23.5);
  VolumePtr vol = ballVolume(c + Vec3(15, 12, 0), 4.0);
  ASSERT_TRUE(vol) << isc_last_error_message();
  // Eye 150 from the centre; far plane at 157: the ball (depth 162 +- 4 from
  // -y) lies beyond it, and at 154.5 +- 4 after the turn partly inside.
  auto view = [&](double deg) {
    return lookAt(c - turnedY(deg) * 150.0, c, {0, 0, 1}, 30, 1.0, 50, 157);
  };
  expectTurnFindsTheUnseen(vol.get(), 0.5, view(0.0), view(-25.0), 96, 30.0f);
}

// The near plane's counterpart (found by traverse_diff: an orthographic
// eye inside a small box, turned by 180 degrees): the first view's near
// plane cuts the box, so its rays start inside it and the ball in front of
// that plane is not seen. After a turn of 170 degrees the rays enter in
// space it saw empty and head back towards its eye: they leave seen space
// at its near plane, where the mesh has nothing of its own (no hit there).
TEST(BoundingSurface, SurfaceBeforeTheNearPlaneIsFoundWhenTurnedBack) {
  const Vec3 c(23.5, 23.5, 23.5);
  VolumePtr vol = ballVolume(Vec3(23.5, 8.0, 23.5), 5.0);
  ASSERT_TRUE(vol) << isc_last_error_message();
  // Orthographic, eye 123.5 from the centre, near plane at 120: y = 20
  // before the turn, which leaves the ball (y 3 to 13) in front of it.
  auto view = [&](double deg) {
    return ortho(c - turnedY(deg) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 120, 250);
  };
  expectTurnFindsTheUnseen(vol.get(), 0.5, view(0.0), view(170.0), 64, 180.0f);
}

// Where the near plane cuts the box, saved rays start inside it, some
// inside the solid: the solid's wall runs between saved rays of different
// entry levels from the near plane on, in front of their hits, and no saved
// ray crossed it (found by traverse_diff, with a clip plane). Saved with a
// near plane at y = 20 across the wall x = 23.5 of the half-space x < 23.5,
// every saved ray misses; turned by 90 degrees, the new rays run at a
// constant saved depth from the seen face x = 47 across the wall.
TEST(BoundingSurface, WallBetweenEntryLevelsIsFoundWhenTurnedAcross) {
  const Vec3 c(23.5, 23.5, 23.5);
  const AnalyticVolume v = sampleWorld("half-space", 48, 48, 48, Mat4::identity(), false,
                                       [](Vec3 p) { return p.x < 23.5 ? 1.0 : 0.0; });
  VolumePtr vol = makeVolume(v, ISC_VOLUME_COPY);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const isc_camera before = ortho(c - turnedY(0.0) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 120, 250);
  const isc_camera after = ortho(c - turnedY(-80.0) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 120, 250);
  expectTurnFindsTheUnseen(vol.get(), 0.5, before, after, 64, 180.0f);
}

// The unclipped counterpart, where every saved ray hits (found by
// traverse_diff, reliability finding 59): saved rays entering a face on
// either side of a surface's contour there run along that surface's wall
// and cross nothing up to their hits behind it, so the wall lies between
// them in front of those hits and no saved ray crossed it. Seen along
// d = (-1, 2, 0) / sqrt 5, the wall u = n.p = 46.5 (n = (2, 1, 0) /
// sqrt 5, through (47, 10) on the face x = 47) bounds the solid on the
// eye's side of s = d.p = 10.5 and the solid beyond it is on the wall's
// other side, so every saved ray hits at s = 10.5. Turned by 78 degrees,
// rays enter the face y = 0 in front of those hits (inside the solid, as
// the saved rays there did), cross the wall and leave through the face x =
// 47, which the saved rays entered, still in front of the hits: without a
// bounding surface along them, they were ruled out.
TEST(BoundingSurface, WallAlongTheSavedRaysFromAFaceIsFound) {
  const Vec3 c(23.5, 23.5, 23.5);
  const double r5 = 1.0 / std::sqrt(5.0);
  const AnalyticVolume v = sampleWorld(
      "wall from a face", 48, 48, 48, Mat4::identity(), false, [&](Vec3 p) {
        const double s = (2.0 * p.y - p.x) * r5, u = (2.0 * p.x + p.y) * r5;
        return (u < 46.5) == (s < 10.5) ? 1.0 : 0.0;
      });
  VolumePtr vol = makeVolume(v, ISC_VOLUME_COPY);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const isc_camera before = ortho(c - turnedY(-26.57) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 1, 250);
  const isc_camera after = ortho(c - turnedY(51.34) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 1, 250);
  const uint64_t hits = expectTurnMatchesMinMax(
      vol.get(), 0.5, before, after, 64, 100, [](isc_renderer *r) {
        ASSERT_EQ(isc_renderer_set_float(r, ISC_PARAM_BSURF_MAX_ANGLE, 90.0f), ISC_OK);
      });
  EXPECT_GT(hits, 1000u);
}

// The same behind a hole a clip box kept outside cuts (caps off): the
// first view's rays pass the slab y in [5, 20] (or its part x in [10,
// 38]) and take their levels afresh behind it, so those entering the
// block 10 < x < 23.5, y > 12 and those beside it all miss, and its walls
// x = 10.5 and 23.5 behind the hole are sampled by none. Turned by 10 to
// 60 degrees, rays that enter where the first view saw empty and come
// through the hole, or past its side, cross those walls (240 of 250 hit
// pixels were lost at 10 degrees when only the first part's entry levels
// counted).
TEST(BoundingSurface, WallBehindAClipBoxHoleIsFound) {
  const Vec3 c(23.5, 23.5, 23.5);
  const AnalyticVolume v =
      sampleWorld("block behind the hole", 48, 48, 48, Mat4::identity(), false,
                  [](Vec3 p) { return p.x > 10.0 && p.x < 23.5 && p.y > 12.0 ? 1.0 : 0.0; });
  VolumePtr vol = makeVolume(v, ISC_VOLUME_COPY);
  ASSERT_TRUE(vol) << isc_last_error_message();
  for (double x0 : {-100.0, 10.0}) {
    isc_clip_box box;
    isc_clip_box_init(&box);
    box.mode = ISC_CLIP_BOX_OUTSIDE;
    const double lo[3] = {x0, 5, -100}, hi[3] = {x0 < 0 ? 148.0 : 38.0, 20, 148};
    for (int a = 0; a < 3; ++a) box.lo[a] = lo[a], box.hi[a] = hi[a];
    auto setup = [&](isc_renderer *r) {
      ASSERT_EQ(isc_renderer_set_clip_box(r, &box), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(r, ISC_PARAM_CAP, 0), ISC_OK);
    };
    const isc_camera before = ortho(c - turnedY(0.0) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 50, 250);
    for (double deg : {-45.0, -30.0, -10.0, 10.0, 20.0, 26.0, 30.0, 34.0, 45.0, 60.0}) {
      SCOPED_TRACE(testing::Message() << "hole from x " << x0 << ", turn " << deg);
      const isc_camera after = ortho(c - turnedY(deg) * 123.5, c, {0, 0, 1}, 30.0, 1.0, 50, 250);
      expectTurnFindsTheUnseen(vol.get(), 0.5, before, after, 64, 180.0f, setup);
    }
  }
}

// Where the camera's far plane cuts the box, a ray can meet a surface
// right at its end: in sample mode the crossing's sample is the far
// plane's point itself. Such hits lay at the end of the fitted depth range,
// and after a turn of 3 degrees their rectangles lay beyond the new far
// plane, clipped, so rays meeting the face in front of that plane were
// ruled out (found by traverse_diff: 4 pixels of 32 x 28, an ortho turn
// of 2 degrees). The fitted range of a bounding-surface frame now reaches
// past that plane, to the box grown by the margin, and a miss is saved at
// the plane.
TEST(BoundingSurface, SurfaceAtTheFarPlaneIsFoundAfterATurn) {
  AnalyticVolume v = sampleWorld("face x = 30.5", 48, 48, 48, Mat4::identity(), false,
                                 [](Vec3 p) { return p.x - 30.5; });
  v.iso = 0.0;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const Vec3 c(23.5, 23.5, 23.5);
  auto view = [&](double deg) {
    const double a = deg * M_PI / 180.0;
    const Vec3 d(std::cos(a), std::sin(a), 0.0);
    // The far plane 107.3 from the eye: x = 30.8 before the turn.
    return ortho(c - d * 100.0, c, {0, 0, 1}, 26.0, 1.0, 50, 107.3);
  };
  auto sampleMode = [](isc_renderer *r) {
    ASSERT_EQ(isc_renderer_set_int(r, ISC_PARAM_INTERSECT, ISC_INTERSECT_SAMPLE), ISC_OK);
  };
  for (double turn : {-3.0, 3.0}) {
    SCOPED_TRACE(testing::Message() << "turn " << turn);
    EXPECT_GT(expectTurnMatchesMinMax(vol.get(), v.iso, view(0.0), view(turn), 64, 0, sampleMode),
              500u)
        << "the face shows in front of the far plane";
  }
}

/** 40 views looking along +x and upwards (rays rise 0.3 to 0.7 voxel
 *  per voxel of x), tilting and sliding a little each frame, orthographic
 *  at 24 x 24 around c: isbs and isbs-full (both backends) must match
 *  minmax on every one. `setup` prepares each renderer (clipping). */
void expectTiltingViewsMatchMinMax(const isc_volume *vol, double iso, Vec3 c,
                                   const std::function<void(isc_renderer *)> &setup) {
  int list[2];
  const int nb = backends(list);
  for (int b = 0; b < nb; ++b)
    for (int method : {ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
      SCOPED_TRACE(testing::Message() << "backend " << list[b] << " method " << method);
      RendererPtr r = makeRenderer(method, list[b], 24);
      RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, 24);
      for (isc_renderer *q : {r.get(), ref.get()}) {
        ASSERT_EQ(setSurface(q, iso), ISC_OK);
        setup(q);
      }
      size_t differing = 0, hits = 0, bsFrames = 0;
      for (int f = 0; f < 40; ++f) {
        const double el = (17.0 + 0.5 * f) * M_PI / 180.0, az = 0.3 * f * M_PI / 180.0;
        const Vec3 dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const isc_camera cam = ortho(c - dir * 50.0, c, {0, 0, 1}, 13.0, 1.0, 10, 90);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
        const Frame fr = renderFrame(r.get(), vol, 24, 24);
        const Frame g = renderFrame(ref.get(), vol, 24, 24);
        ASSERT_EQ(fr.status, ISC_OK) << fr.message;
        ASSERT_EQ(g.status, ISC_OK) << g.message;
        differing += differingPixels(fr, g);
        hits += g.stats.rays_hit;
        bsFrames += fr.stats.full_frame == 0;
      }
      EXPECT_GT(hits, 40u) << "the band shows in the reference";
      EXPECT_GT(bsFrames, 30u) << "the views must use the bounding surface";
      EXPECT_EQ(differing, 0u);
    }
}

// Where a surface meets a box face, rays of one saved pixel can enter on
// either side of it: in a box 2 voxels thin the plane z = 6.3 is crossed
// only by rays entering less than about a voxel below it, a band the
// saved pixel centres may all miss while a new one falls in it (found by
// traverse_diff, a 2 x 4 x 10 volume). Rays entering near such a contour
// search from their entry, so the tilting views match minmax.
TEST(BoundingSurface, SurfaceMeetingABoxFaceIsFound) {
  AnalyticVolume v = sampleWorld("plane across a thin box", 2, 24, 24, Mat4::identity(), false,
                                 [](Vec3 p) { return p.z; });
  v.iso = 6.3;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  expectTiltingViewsMatchMinMax(vol.get(), v.iso, Vec3(0.5, 11.5, 11.5), [](isc_renderer *) {});
}

// The same where clip planes cut the solid, caps off: the kept slab
// x in [11, 12] of a 24^3 volume plays the thin box, its cut of the
// plane z = 6.3 the contour. Rays whose entry level differs from that of
// the saved pixels around it search from their entry.
TEST(BoundingSurface, SurfaceMeetingAClipPlaneIsFound) {
  AnalyticVolume v = sampleWorld("plane across a clipped slab", 24, 24, 24, Mat4::identity(),
                                 false, [](Vec3 p) { return p.z; });
  v.iso = 6.3;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const double planes[8] = {1, 0, 0, -11, -1, 0, 0, 12};  // 11 <= x <= 12
  expectTiltingViewsMatchMinMax(vol.get(), v.iso, Vec3(11.5, 11.5, 11.5), [&](isc_renderer *q) {
    ASSERT_EQ(isc_renderer_set_clip_planes(q, planes, 2), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(q, ISC_PARAM_CAP, 0), ISC_OK);
  });
}

// PARC samples only between its nearest and farthest faces: the same
// lattice as brute force, so the same image, for every macrocell size.
TEST(Parc, MatchesBruteForce) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  int list[2];
  const int nb = backends(list);
  const isc_camera cam =
      lookAt(kHeadTarget + orbitDir(40, 20) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  RendererPtr ref = makeRenderer(ISC_METHOD_BRUTE, ISC_POLY_CPU, 128);
  ASSERT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
  for (double iso : {-500.0, 400.0}) {
    ASSERT_EQ(setSurface(ref.get(), iso), ISC_OK);
    const Frame g = renderFrame(ref.get(), vol.get(), 128, 128);
    for (int b = 0; b < nb; ++b)
      for (int k : {2, 4, 8, 16}) {
        SCOPED_TRACE(testing::Message() << "backend " << list[b] << " k " << k << " iso " << iso);
        RendererPtr r = makeRenderer(ISC_METHOD_PARC, list[b], 128);
        ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_PARC_CELL, k), ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), iso), ISC_OK);
        const Frame f = renderFrame(r.get(), vol.get(), 128, 128);
        ASSERT_EQ(f.status, ISC_OK) << f.message;
        EXPECT_GT(f.stats.polygons, 0u);
        EXPECT_LE(differingPixels(f, g), 2u);
      }
  }
}

// Views whose pixel centre lies exactly on a macrocell corner: an odd
// viewport aimed at the corner (4, 4, 4) of a 9^3 volume, from the inactive
// macrocell's side into the active one. Every face meeting there passes
// through the centre only up to rounding; a pixel left to a farther face
// would lose the surface (found by traverse_diff, a 1 x 1 frame).
TEST(Parc, PixelCentreOnAMacrocellCorner) {
  AnalyticVolume v = sampleWorld("distance from a corner", 9, 9, 9, Mat4::identity(), false,
                                 [](Vec3 p) { return std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z); });
  v.iso = 5.0;  // macrocells of 4: (0,0,0) and its face neighbours active, (1,1,1) not
  // Index to world: the identity and the traverse_diff input's shear.
  const double shear[16] = {2.67647059, 0.764705882, 0.764705882, 0,  -0.890196078, 0.400980392,
                            -0.890196078, 0, -0.890196078, -0.999572747, 0.25, 0,
                            -20, 19.0630961, -20, 1};
  int list[2];
  const int nb = backends(list);
  size_t views = 0;
  uint32_t seed = 12345;
  auto unit = [&] { seed = seed * 1664525u + 1013904223u; return (seed >> 8) / double(1 << 24); };
  for (int sheared = 0; sheared < 2; ++sheared) {
    v.use_matrix = sheared != 0;
    v.matrix = sheared ? Mat4::fromArray(shear) : Mat4::identity();
    VolumePtr vol = makeVolume(v);
    ASSERT_TRUE(vol) << isc_last_error_message();
    const Mat4 m = v.indexToWorld();
    const Vec3 corner(m(0, 0) * 4 + m(0, 1) * 4 + m(0, 2) * 4 + m(0, 3),
                      m(1, 0) * 4 + m(1, 1) * 4 + m(1, 2) * 4 + m(1, 3),
                      m(2, 0) * 4 + m(2, 1) * 4 + m(2, 2) * 4 + m(2, 3));
    for (int view = 0; view < 48; ++view) {
      const uint32_t size = 1 + 2 * uint32_t(view % 3);
      const Vec3 dir(2 * unit() - 1, 2 * unit() - 1, 2 * unit() - 1);
      const double len = std::sqrt(dir.x * dir.x + dir.y * dir.y + dir.z * dir.z);
      const double dist = (view % 2 ? 0.3 : 8.0) * (1.0 + 4.0 * unit());
      const double fovy = 20.0 + 150.0 * unit();
      const isc_camera cam = lookAt(corner + dir * (dist / len), corner, {0, 0, 1}, fovy, 1.0,
                                    1e-3 * dist, dist + 30.0);
      RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, size);
      ASSERT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
      ASSERT_EQ(setSurface(ref.get(), v.iso), ISC_OK);
      const Frame g = renderFrame(ref.get(), vol.get(), size, size);
      ASSERT_EQ(g.status, ISC_OK) << g.message;
      for (int b = 0; b < nb; ++b) {
        SCOPED_TRACE(testing::Message() << "sheared " << sheared << " view " << view << " backend "
                                        << list[b]);
        RendererPtr r = makeRenderer(ISC_METHOD_PARC, list[b], size);
        ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_PARC_CELL, 4), ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), v.iso), ISC_OK);
        const Frame f = renderFrame(r.get(), vol.get(), size, size);
        ASSERT_EQ(f.status, ISC_OK) << f.message;
        EXPECT_EQ(differingPixels(f, g), 0u);
        EXPECT_EQ(f.stats.rays_hit, g.stats.rays_hit);
        views += g.stats.rays_hit > 0;
      }
    }
  }
  EXPECT_GE(views, 48u) << "most views must show the surface";
}

// A near plane 1e-7 from the eye, which is inside the volume: a depth
// buffer fitted from there to the far corner would round every face to
// window z 1 (and at 1e-5, put faces several depth units from where they
// are), so PARC would lose surfaces and the bounding surface rule out
// pixels. The depth range keeps at most kMaxDepthRatio, rays entering
// nearer search that part themselves, and each read depth moves out by
// its rounding: PARC matches minmax, and isbs-full does on a second frame.
TEST(Parc, MatchesMinMaxWithTheNearPlaneAtTheEye) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  int list[2];
  const int nb = backends(list);
  for (double zn : {1e-5, 1e-7}) {
    const isc_camera cam = lookAt({128, 20, 120}, {128, 200, 100}, {0, 0, 1}, 36, 1.0, zn, 2000);
    RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, 96);
    ASSERT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
    ASSERT_EQ(isc_renderer_set_float(ref.get(), ISC_PARAM_STEP, 0.05f), ISC_OK);
    ASSERT_EQ(setSurface(ref.get(), 400.0), ISC_OK);
    const Frame g = renderFrame(ref.get(), vol.get(), 96, 96);
    ASSERT_EQ(g.status, ISC_OK) << g.message;
    ASSERT_GT(g.stats.rays_hit, 9000u) << "the skull fills the view";
    for (int b = 0; b < nb; ++b)
      for (int method : {ISC_METHOD_PARC, ISC_METHOD_ISBS_FULL}) {
        SCOPED_TRACE(testing::Message() << "near " << zn << " backend " << list[b] << " method "
                                        << method);
        RendererPtr r = makeRenderer(method, list[b], 96);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
        ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, 0.05f), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), 400.0), ISC_OK);
        Frame f = renderFrame(r.get(), vol.get(), 96, 96);
        if (method == ISC_METHOD_ISBS_FULL) {
          ASSERT_EQ(f.stats.full_frame, 1u);
          f = renderFrame(r.get(), vol.get(), 96, 96);
          EXPECT_EQ(f.stats.full_frame, 0u);
        }
        ASSERT_EQ(f.status, ISC_OK) << f.message;
        EXPECT_EQ(differingPixels(f, g), 0u);
        EXPECT_EQ(f.stats.rays_hit, g.stats.rays_hit);
      }
  }
}

TEST(Parc, GlMatchesMinMaxWithTheEyeInsideTheVolume) {
  // An orthographic eye inside two thin shells (the review's
  // repro_parc_gl): faces the near plane cuts share new vertices that
  // llvmpipe rounds differently in each, and the crack between them showed
  // nothing (PARC on OpenGL differed from minmax on 1 pixel of 160 x 120).
  if (!isc_has_feature(ISC_FEATURE_OSMESA)) GTEST_SKIP() << "built without OSMesa";
  const double kPi = 3.14159265358979323846;
  const int n = 64;
  std::vector<uint8_t> vox(size_t(n) * n * n);
  const double c = (n - 1) / 2.0, R1 = 0.4 * n;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double d = length(Vec3(x, y, z) - Vec3(c, c, c)),
                     d2 = length(Vec3(x, y, z) - Vec3(0.7 * c, c, 1.2 * c));
        const double v = std::max(200 * std::max(0.0, 1 - std::fabs(d - R1) / 1.2),
                                  200 * std::max(0.0, 1 - std::fabs(d2 - 0.4 * R1) / 0.96));
        vox[(size_t(z) * n + y) * n + x] = uint8_t(std::lround(v));
      }
  VolumePtr vol = cubeVolume(ISC_VOXEL_UINT8, vox.data(), n);
  ASSERT_TRUE(vol);
  const uint32_t w = 160, h = 120;
  const double R = 0.5 * std::sqrt(3.0) * (n - 1), az = kPi, el = 20 * kPi / 180;
  const Vec3 dir(std::sin(az) * std::cos(el), -std::cos(az) * std::cos(el), std::sin(el));
  const Vec3 eye = Vec3(c, c, c) + dir * (0.4 * R);
  const Vec3 at = eye + Vec3(dir.y, dir.z, 0.1) * R;
  const double e[3] = {eye.x, eye.y, eye.z}, t[3] = {at.x, at.y, at.z}, up[3] = {0, 0, 1};
  isc_camera cam;
  ASSERT_EQ(isc_camera_ortho(&cam, e, t, up, 0.5 * R, double(w) / h, 0.5, 0.4 * R + 1.2 * R), ISC_OK);
  Frame frames[2];
  const int methods[2] = {ISC_METHOD_MINMAX, ISC_METHOD_PARC};
  for (int k = 0; k < 2; ++k) {
    RendererPtr r(isc_renderer_create(w, h));
    ASSERT_TRUE(r);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, methods[k]), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_POLY_BACKEND, ISC_POLY_GL), ISC_OK);
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
    ASSERT_EQ(setSurface(r.get(), 100.0), ISC_OK);
    frames[k] = renderFrame(r.get(), vol.get(), w, h, ISC_DEPTH_EYE);
    ASSERT_EQ(frames[k].status, ISC_OK) << frames[k].message;
  }
  EXPECT_GT(frames[0].stats.rays_hit, 1000u);
  EXPECT_EQ(differingPixels(frames[1], frames[0]), 0u);
  EXPECT_EQ(std::memcmp(frames[1].depth.data(), frames[0].depth.data(),
                        frames[0].depth.size() * sizeof(float)),
            0);
}

// An orthographic camera whose depth range spans 1e120 units: window z
// rounds every point of the volume to one depth, so no face that PARC or
// the bounding surface draws tells where along a ray it lies
// (capi_sequence found PARC showing nothing where a pick and the other
// methods showed a surface: reliability finding 58). Such frames search
// every ray: PARC and isbs show what brute force shows, isbs-full what
// minmax shows (a min-max frame). The rays of such a camera are not
// right (see "Left open"), only the same for every method.
TEST(Parc, SearchesWholeRaysWhenWindowDepthCannotTellTheVolumeApart) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  ASSERT_TRUE(vol);
  int list[2];
  const int nb = backends(list);
  uint64_t shown = 0;
  for (double az : {30.0, 120.0, 200.0, 300.0}) {
    const isc_camera cam =
        ortho(kHeadTarget + orbitDir(az, 20) * 400.0, kHeadTarget, {0, 0, 1}, 140, 1.0, 0.0, 1e120);
    Frame ref[2];
    for (int k = 0; k < 2; ++k) {
      RendererPtr r = makeRenderer(k ? ISC_METHOD_MINMAX : ISC_METHOD_BRUTE, ISC_POLY_CPU, 64);
      ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
      ASSERT_EQ(setSurface(r.get(), 400.0), ISC_OK);
      ref[k] = renderFrame(r.get(), vol.get(), 64, 64);
      ASSERT_EQ(ref[k].status, ISC_OK) << ref[k].message;
      shown += ref[k].stats.rays_hit;
      std::printf("[depth 1e120] azimuth %g %s: %llu hits\n", az, k ? "minmax" : "brute",
                  (unsigned long long)ref[k].stats.rays_hit);
    }
    for (int b = 0; b < nb; ++b)
      for (int method : {ISC_METHOD_PARC, ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
        SCOPED_TRACE(testing::Message() << "azimuth " << az << " backend " << list[b]
                                        << " method " << method);
        const Frame &g = ref[method == ISC_METHOD_ISBS_FULL ? 1 : 0];
        RendererPtr r = makeRenderer(method, list[b], 64);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), 400.0), ISC_OK);
        for (int frame = 0; frame < 2; ++frame) {
          const Frame f = renderFrame(r.get(), vol.get(), 64, 64);
          ASSERT_EQ(f.status, ISC_OK) << f.message;
          EXPECT_EQ(f.stats.full_frame, 1u) << "frame " << frame;
          EXPECT_EQ(differingPixels(f, g), 0u) << "frame " << frame;
          EXPECT_EQ(f.stats.rays_hit, g.stats.rays_hit) << "frame " << frame;
        }
      }
  }
  EXPECT_GT(shown, 100u) << "the views must show part of the head";
}

// A full frame after each change the saved depth depends on.
TEST(BoundingSurface, FullFrameAfterChanges) {
  const CtSample *ct = ctSample();
  ASSERT_TRUE(ct);
  VolumePtr vol = ctVolume(*ct);
  VolumePtr other = ctVolume(*ct);
  ASSERT_TRUE(vol && other);
  RendererPtr r = makeRenderer(ISC_METHOD_ISBS_FULL, ISC_POLY_CPU, 64);
  ASSERT_EQ(setSurface(r.get(), 400.0), ISC_OK);
  const isc_camera cam =
      lookAt(kHeadTarget + orbitDir(30, 15) * 520.0, kHeadTarget, {0, 0, 1}, 36, 1.0, 300, 800);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  auto full = [&](const isc_volume *v, uint32_t size = 64) {
    const Frame f = renderFrame(r.get(), v, size, size);
    EXPECT_EQ(f.status, ISC_OK) << f.message;
    return f.stats.full_frame;
  };
  EXPECT_EQ(full(vol.get()), 1u) << "first frame";
  EXPECT_EQ(full(vol.get()), 0u);
  ASSERT_EQ(setSurface(r.get(), 300.0), ISC_OK);
  EXPECT_EQ(full(vol.get()), 1u) << "isovalue change";
  EXPECT_EQ(full(vol.get()), 0u);
  EXPECT_EQ(full(other.get()), 1u) << "volume change";
  // Exact mode (the default) ignores the step, so its frames stay.
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, 0.5f), ISC_OK);
  EXPECT_EQ(full(other.get()), 0u) << "step change in exact mode";
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_INTERSECT, ISC_INTERSECT_LINEAR), ISC_OK);
  EXPECT_EQ(full(other.get()), 1u) << "intersection change";
  EXPECT_EQ(full(other.get()), 0u);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, 1.0f), ISC_OK);
  EXPECT_EQ(full(other.get()), 1u) << "step change";
  ASSERT_EQ(isc_renderer_set_viewport(r.get(), 48, 48), ISC_OK);
  EXPECT_EQ(full(other.get(), 48), 1u) << "viewport change";
  EXPECT_EQ(full(other.get(), 48), 0u);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
  EXPECT_EQ(full(other.get(), 48), 1u);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, ISC_METHOD_ISBS_FULL), ISC_OK);
  EXPECT_EQ(full(other.get(), 48), 1u) << "no saved frame from a minmax frame";
}

// Large turns (the angle limit lifted) past a surface near a box face:
// the plane z = z0 - slope y (the solid below it; mirrored, the plane near
// the bottom face and views from below) seen from -y at a low elevation,
// then from turned by 70 to 180 degrees about z. Each case was found by a
// sweep of 308 such views (2016 pixels lost before in 47 of them) and
// fails without one of the rules of docs/bsurf.md it names: a miss that
// entered through a marked contour cell saved as a hit at its entry, the
// contour cells' layer one voxel inside, the near plane's caps, and the
// inner sides of the saved silhouette's wedges.
TEST(BoundingSurface, SurfaceNearAFaceIsFoundAfterLargeTurns) {
  struct Case {
    double z0, slope, elevation, turn;
  };
  const Case cases[] = {
      {46.6, 0.3, 20, 90},  {46.6, 0.3, 20, 180}, {47.3, 0.3, 20, 130},  // misses saved as hits
      {46.2, 0.1, 12, 70},  {46.2, 0.3, 20, 70},  {46.6, 0.3, 20, 70},   // near-plane caps
      {47.3, 0.3, 4, 70},                                                // the inner layer
      {46.2, 0.0, 4, 90},   {46.6, 0.1, 12, 90},  {46.2, 0.3, 20, 130},
      {47.3, 0.1, 4, 70},                                                // the silhouette wedge
      {47.3, 0.1, 8, 70},                                                // an entry in the wedge
  };
  const Vec3 c(23.5, 23.5, 23.5);
  int list[2];
  const int nb = backends(list);
  for (int mirrored = 0; mirrored < 2; ++mirrored)
    for (const Case &k : cases) {
      AnalyticVolume v = sampleWorld("plane near a face", 48, 48, 48, Mat4::identity(), false, [&](Vec3 p) {
        const double plane = k.z0 - k.slope * p.y;
        return mirrored ? p.z - (47.0 - plane) : plane - p.z;
      });
      v.iso = 0.0;
      VolumePtr vol = makeVolume(v);
      ASSERT_TRUE(vol) << isc_last_error_message();
      const double el = mirrored ? -k.elevation : k.elevation;
      const isc_camera before = lookAt(c + orbitDir(0, el) * 150.0, c, {0, 0, 1}, 30, 1.0, 50, 300);
      const isc_camera after = lookAt(c + orbitDir(k.turn, el) * 150.0, c, {0, 0, 1}, 30, 1.0, 50, 300);
      RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, 96);
      ASSERT_EQ(setSurface(ref.get(), v.iso), ISC_OK);
      ASSERT_EQ(isc_renderer_set_camera(ref.get(), &after), ISC_OK);
      const Frame g = renderFrame(ref.get(), vol.get(), 96, 96);
      ASSERT_EQ(g.status, ISC_OK);
      EXPECT_GT(g.stats.rays_hit, 100u) << "the plane shows after the turn";
      for (int b = 0; b < nb; ++b) {
        SCOPED_TRACE(testing::Message() << "backend " << list[b] << " z0 " << k.z0 << " slope " << k.slope
                                        << " elevation " << el << " turn " << k.turn);
        RendererPtr r = makeRenderer(ISC_METHOD_ISBS_FULL, list[b], 96);
        ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_BSURF_MAX_ANGLE, 180.0f), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), v.iso), ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &before), ISC_OK);
        ASSERT_EQ(renderFrame(r.get(), vol.get(), 96, 96).status, ISC_OK);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &after), ISC_OK);
        const Frame f = renderFrame(r.get(), vol.get(), 96, 96);
        ASSERT_EQ(f.status, ISC_OK);
        EXPECT_EQ(f.stats.full_frame, 0u) << "the turn must use the bounding surface";
        EXPECT_GT(f.stats.rays_ruled_out, 96u * 96u / 2) << "the surface should rule out most pixels";
        EXPECT_EQ(differingPixels(f, g), 0u);
        EXPECT_EQ(f.stats.rays_hit, g.stats.rays_hit);
      }
    }
}


// A surface rising to the face the saved rays leave through: in a slab
// 1.5 thick (spacing 0.1 along z, 2 and 1.5 across) the plane rises along
// y to the top face, the solid above it. Seen from below at 10 degrees,
// a saved ray that hit the plane and its neighbour that left through the
// top face just beside the plane's line there bracket a strip of the
// plane nearer than the hit, which neither sampled; seen from below at 70
// degrees, rays run through that strip in front of every saved depth
// (found by traverse_diff: 24 pixels of 32 x 32). A miss that left the box
// through a marked contour cell beside a hit is saved as a hit at its
// exit, so the mesh bounds the strip (docs/bsurf.md, "What a frame
// saves"). Without that rule isbs and isbs-full lose 2 pixels here.
TEST(BoundingSurface, SurfaceRisingToTheExitFaceIsFound) {
  Mat4 m = Mat4::identity();
  m(0, 0) = 2.0;
  m(1, 1) = 1.5;
  m(2, 2) = 0.1;
  const double top = 15 * 0.1;
  AnalyticVolume v = sampleWorld("plane rising to the top face", 12, 16, 16, m, false,
                                 [&](Vec3 p) { return p.z - (0.75 * top + 0.15 * (p.y - 11.0)); });
  v.iso = 0.0;
  VolumePtr vol = makeVolume(v);
  ASSERT_TRUE(vol) << isc_last_error_message();
  Vec3 lo, hi;
  v.worldBounds(&lo, &hi);
  const Vec3 c = (lo + hi) * 0.5;
  const isc_camera before = ortho(c + orbitDir(10, -10) * 60.0, c, {0, 0, 1}, 14.0, 1.0, 20, 100);
  const isc_camera after = ortho(c + orbitDir(190, -70) * 60.0, c, {0, 0, 1}, 14.0, 1.0, 20, 100);
  EXPECT_GT(expectTurnMatchesMinMax(vol.get(), v.iso, before, after, 32, 100,
                                    [](isc_renderer *r) {
                                      ASSERT_EQ(isc_renderer_set_float(
                                                    r, ISC_PARAM_BSURF_MAX_ANGLE, 180.0f),
                                                ISC_OK);
                                    }),
            200u)
      << "the plane shows after the turn";
}

// Where rays start inside the volume (a clip plane, or a near plane that
// cuts the box), isbs-full renders minmax frames by default: the same
// images, each a full frame; ISC_PARAM_BSURF_CUT_VIEWS = 1 brings the
// bounding surface back, and isbs keeps it either way.
TEST(BoundingSurface, GlMeshLeavesNoPixelUndrawn) {
  // A rippled field seen in perspective, turned 3 degrees a frame: where
  // several blocks' walls meet at a pixel centre, llvmpipe drew none of
  // them and the pixel stayed ruled out, so isbs on OpenGL lost hits that
  // minmax and the CPU backend find (6 over these 30 frames; the review's
  // t8_agree). A pixel left at the clear depth between two drawn ones now
  // takes its neighbours' nearest depth.
  if (!isc_has_feature(ISC_FEATURE_OSMESA)) GTEST_SKIP() << "built without OSMesa";
  const double kPi = 3.14159265358979323846;
  const int n = 48;
  std::vector<float> vox(size_t(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const double X = double(x) / (n - 1) * 2 - 1, Y = double(y) / (n - 1) * 2 - 1,
                     Z = double(z) / (n - 1) * 2 - 1, r = std::sqrt(X * X + Y * Y);
        vox[(size_t(z) * n + y) * n + x] =
            float((1 - std::sin(kPi * Z / 2) + 0.25 * (1 + std::cos(2 * kPi * 6 * std::cos(kPi * r / 2)))) / 2.5);
      }
  VolumePtr vol = cubeVolume(ISC_VOXEL_FLOAT32, vox.data(), n);
  ASSERT_TRUE(vol);
  const uint32_t kSize = 256;
  RendererPtr gl = makeRenderer(ISC_METHOD_ISBS, ISC_POLY_GL, kSize);
  RendererPtr ref = makeRenderer(ISC_METHOD_MINMAX, ISC_POLY_CPU, kSize);
  ASSERT_EQ(setSurface(gl.get(), 0.5), ISC_OK);
  ASSERT_EQ(setSurface(ref.get(), 0.5), ISC_OK);
  const double c = 0.5 * (n - 1), R = c * std::sqrt(3.0), D = 3 * R;
  const double fovy = 2 * std::asin(1.0 / 3) * 180 / kPi * 1.05;
  size_t lost = 0;
  for (int i = 0; i < 30; ++i) {
    const double a = 0.4 + 3 * kPi / 180 * i;
    Vec3 e(std::sin(a) * 0.9, 0.3, std::cos(a) * 0.9);
    e = Vec3(c, c, c) + e * (D / length(e));
    const isc_camera cam = lookAt(e, Vec3(c, c, c), {0, 1, 0}, fovy, 1.0, 0.1 * D, D + 2 * R);
    ASSERT_EQ(isc_renderer_set_camera(gl.get(), &cam), ISC_OK);
    ASSERT_EQ(isc_renderer_set_camera(ref.get(), &cam), ISC_OK);
    const Frame a1 = renderFrame(gl.get(), vol.get(), kSize, kSize);
    const Frame b1 = renderFrame(ref.get(), vol.get(), kSize, kSize);
    ASSERT_EQ(a1.status, ISC_OK) << a1.message;
    for (size_t p = 0; p < size_t(kSize) * kSize; ++p)
      lost += b1.rgba[4 * p + 3] != 0 && a1.rgba[4 * p + 3] == 0;
  }
  EXPECT_EQ(lost, 0u);
}

TEST(BoundingSurface, CutViewsAreMinMaxFramesByDefault) {
  const Vec3 c(23.5, 23.5, 23.5);
  VolumePtr vol = ballVolume(c, 12.0);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const double plane[4] = {1, 0, 0, -20.0};  // keeps x >= 20
  auto view = [&](int f, bool inside) {
    const Vec3 dir = orbitDir(30 + 5 * f, 15);
    // inside: the near plane 10 from an eye 30 from the centre cuts the box.
    return inside ? lookAt(c + dir * 30.0, c, {0, 0, 1}, 60, 1.0, 10, 200)
                  : lookAt(c + dir * 150.0, c, {0, 0, 1}, 30, 1.0, 50, 300);
  };
  for (bool inside : {false, true}) {
    SCOPED_TRACE(inside ? "near plane cuts the box" : "clip plane");
    auto make = [&](int method, int cutViews) {
      RendererPtr r(isc_renderer_create(64, 64));
      EXPECT_TRUE(r);
      EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      if (cutViews >= 0) {
        EXPECT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_BSURF_CUT_VIEWS, cutViews), ISC_OK);
      }
      EXPECT_EQ(setSurface(r.get(), 0.5), ISC_OK);
      if (!inside) {
        EXPECT_EQ(isc_renderer_set_clip_planes(r.get(), plane, 1), ISC_OK);
      }
      return r;
    };
    RendererPtr ref = make(ISC_METHOD_MINMAX, -1), dflt = make(ISC_METHOD_ISBS_FULL, -1);
    RendererPtr on = make(ISC_METHOD_ISBS_FULL, 1), isbs = make(ISC_METHOD_ISBS, -1);
    int32_t v = -1;
    ASSERT_EQ(isc_renderer_get_int(dflt.get(), ISC_PARAM_BSURF_CUT_VIEWS, &v), ISC_OK);
    EXPECT_EQ(v, 0);
    for (int f = 0; f < 4; ++f) {
      const isc_camera cam = view(f, inside);
      for (isc_renderer *q : {ref.get(), dflt.get(), on.get(), isbs.get()})
        ASSERT_EQ(isc_renderer_set_camera(q, &cam), ISC_OK);
      const Frame g = renderFrame(ref.get(), vol.get(), 64, 64);
      const Frame d = renderFrame(dflt.get(), vol.get(), 64, 64);
      const Frame o = renderFrame(on.get(), vol.get(), 64, 64);
      const Frame s = renderFrame(isbs.get(), vol.get(), 64, 64);
      ASSERT_EQ(g.status, ISC_OK);
      EXPECT_GT(g.stats.rays_hit, 200u) << "the ball shows";
      EXPECT_EQ(d.stats.full_frame, 1u);
      EXPECT_EQ(d.rgba, g.rgba);
      EXPECT_EQ(std::memcmp(d.depth.data(), g.depth.data(), g.depth.size() * 4), 0);
      EXPECT_EQ(d.stats.rays_cast, g.stats.rays_cast);
      EXPECT_EQ(o.stats.full_frame, f == 0 ? 1u : 0u);
      EXPECT_EQ(s.stats.full_frame, f == 0 ? 1u : 0u);
      EXPECT_EQ(differingPixels(o, g), 0u);
    }
  }
}

