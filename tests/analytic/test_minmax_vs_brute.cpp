/**
 * \file test_minmax_vs_brute.cpp
 * \brief Min-max skipping must be invisible: ISC_METHOD_MINMAX gives the very
 *        same hit mask, depths (bit for bit) and colours as ISC_METHOD_BRUTE.
 *
 * 200 random small volumes (uint8/int16/uint16/float32, dims 2..40, smooth
 * fields, noise, plateaus; unit, anisotropic or fully affine index-to-world
 * matrices), random isovalues (uniform, equal to stored values, midway
 * between stored values, the data's min and max), random cameras
 * (perspective, orthographic, rays exactly along the axes through cell
 * edges and faces, the eye inside the volume), random steps, secant counts,
 * node sizes 2..16 and betas (0 = auto, or 0.5..8), every intersection mode.
 * Fixed seed; the generator is std::mt19937_64 with our own mapping to
 * ranges, so the cases are the same with any standard library.
 * "No hit may differ."
 */
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

#include "capi_util.h"
#include "test_io.h"
#include "volumes.h"

using namespace isct;

namespace {

struct Rng {
  std::mt19937_64 g;
  explicit Rng(uint64_t seed) : g(seed) {}
  double uniform() { return double(g() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  int range(int lo, int hi) { return lo + int(g() % uint64_t(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }
};

struct RandomCase {
  int index = 0;
  isc_voxel_type type = ISC_VOXEL_UINT8;
  int dims[3] = {2, 2, 2};
  std::vector<uint8_t> bytes;
  std::vector<double> values;  // rescaled
  double slope = 1, intercept = 0;
  bool use_matrix = false;
  Mat4 m = Mat4::identity();
  double spacing[3] = {1, 1, 1};
  float iso = 0;
  std::string field, isoKind, camKind;
  isc_camera cam{};
  uint32_t w = 16, h = 16;
  float step = 1;
  int node = 8;
  float beta = 0;
  int secant = 2;

  std::string describe() const {
    std::ostringstream s;
    s.precision(9);
    const char *types[] = {"?", "uint8", "int16", "uint16", "float32"};
    s << "case " << index << ": " << types[type] << " " << dims[0] << "x" << dims[1] << "x"
      << dims[2] << ", field " << field << ", rescale " << slope << "/" << intercept
      << (use_matrix ? ", affine matrix" : ", spacing ") << (use_matrix ? "" : std::to_string(spacing[0]) + "," +
      std::to_string(spacing[1]) + "," + std::to_string(spacing[2]))
      << ", iso " << iso << " (" << isoKind << "), camera " << camKind << ", viewport " << w
      << "x" << h << ", step " << step << ", node " << node << ", beta " << beta
      << ", secant steps " << secant;
    return s.str();
  }
};

size_t voxelSize(isc_voxel_type t) {
  return t == ISC_VOXEL_UINT8 ? 1 : (t == ISC_VOXEL_FLOAT32 ? 4 : 2);
}

// sparse: one or two compact blobs in a constant background (below or,
// inverted, above the isovalue) filling a small part of a larger volume,
// so that the min-max map's active box cuts most rays short or drops them
// (activeBounds); one case in ten takes an isovalue no voxel reaches.
RandomCase makeCase(Rng &rng, int index, bool sparse = false) {
  RandomCase c;
  c.index = index;
  c.type = static_cast<isc_voxel_type>(rng.range(1, 4));
  for (int k = 0; k < 3; ++k) c.dims[k] = sparse ? rng.range(16, 64) : rng.range(2, 40);
  if (!sparse && rng.chance(0.1)) c.dims[rng.range(0, 2)] = 2;  // thin slabs
  const int nx = c.dims[0], ny = c.dims[1], nz = c.dims[2];
  const size_t n = size_t(nx) * ny * nz;

  // A normalised field in [0, 1].
  std::vector<double> f(n);
  int kind = sparse ? 0 : rng.range(0, 3);
  double noise = !sparse && rng.chance(0.5) ? rng.uniform(0, 0.3) : 0.0;
  struct Blob { Vec3 c; double s, a; };
  std::vector<Blob> blobs(sparse ? rng.range(1, 2) : rng.range(1, 4));
  for (Blob &b : blobs)
    b = {{rng.uniform(0, nx - 1), rng.uniform(0, ny - 1), rng.uniform(0, nz - 1)},
         sparse ? rng.uniform(2.0, 6.0) : rng.uniform(1.0, 12.0),
         sparse ? 1.0 : rng.uniform(-1, 1)};
  const bool inverted = sparse && rng.chance(0.5);
  double fr[3] = {rng.uniform(0.05, 0.8), rng.uniform(0.05, 0.8), rng.uniform(0.05, 0.8)};
  double ph[3] = {rng.uniform(0, 6.3), rng.uniform(0, 6.3), rng.uniform(0, 6.3)};
  int levels = rng.range(2, 5);
  c.field = kind == 0 ? "blobs" : kind == 1 ? "waves" : kind == 2 ? "noise" : "plateaus";
  if (sparse) c.field = inverted ? "sparse blobs, inverted" : "sparse blobs";
  if (noise > 0) c.field += "+noise";
  size_t idx = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double v = 0;
        Vec3 p(i, j, k);
        if (kind == 0 || kind == 3) {
          for (const Blob &b : blobs) {
            Vec3 d = p - b.c;
            const double e = std::exp(-dot(d, d) / (2 * b.s * b.s));
            v += b.a * (sparse && e < 1e-3 ? 0.0 : e);  // sparse: exactly flat outside
          }
          if (inverted) v = -v;
        } else if (kind == 1) {
          v = std::sin(fr[0] * i + ph[0]) * std::sin(fr[1] * j + ph[1]) +
              std::sin(fr[2] * k + ph[2]);
        } else {
          v = rng.uniform();
        }
        v += noise * (rng.uniform() - 0.5);
        f[idx++] = v;
      }
  double lo = *std::min_element(f.begin(), f.end()), hi = *std::max_element(f.begin(), f.end());
  for (double &v : f) {
    v = hi > lo ? (v - lo) / (hi - lo) : 0.5;
    if (kind == 3) v = std::round(v * levels) / levels;
  }

  // Store in the voxel type.
  c.bytes.resize(n * voxelSize(c.type));
  c.values.resize(n);
  double fscale = std::pow(10.0, rng.uniform(-2, 3)), foffset = rng.uniform(-1, 1) * fscale;
  if (c.type == ISC_VOXEL_INT16 && rng.chance(0.5)) c.intercept = -1024;
  if (c.type == ISC_VOXEL_UINT16 && rng.chance(0.5)) {
    c.slope = rng.chance(0.5) ? 0.5 : 2.0;
    c.intercept = -100;
  }
  for (size_t q = 0; q < n; ++q) {
    double stored;
    switch (c.type) {
      case ISC_VOXEL_UINT8: {
        uint8_t s = uint8_t(std::lround(f[q] * 255));
        c.bytes[q] = s;
        stored = s;
        break;
      }
      case ISC_VOXEL_INT16: {
        int16_t s = int16_t(c.intercept != 0 ? std::lround(f[q] * 3000)
                                             : std::lround(-1024 + f[q] * 3000));
        std::memcpy(&c.bytes[2 * q], &s, 2);
        stored = s;
        break;
      }
      case ISC_VOXEL_UINT16: {
        uint16_t s = uint16_t(std::lround(f[q] * 4000));
        std::memcpy(&c.bytes[2 * q], &s, 2);
        stored = s;
        break;
      }
      default: {
        float s = float(f[q] * fscale + foffset);
        std::memcpy(&c.bytes[4 * q], &s, 4);
        stored = s;
      }
    }
    c.values[q] = stored * c.slope + c.intercept;
  }

  // Isovalue (rescaled units).
  double vmin = *std::min_element(c.values.begin(), c.values.end());
  double vmax = *std::max_element(c.values.begin(), c.values.end());
  double pick = rng.uniform();
  if (sparse) {
    const bool none = rng.chance(0.1);
    c.iso = none ? float(vmax + 1.0 + 0.1 * std::fabs(vmax)) : float(rng.uniform(
        vmin + 0.1 * (vmax - vmin), vmax - 0.1 * (vmax - vmin)));
    c.isoKind = none ? "above every voxel" : "within the blobs' range";
  } else if (pick < 0.4) {
    c.iso = float(rng.uniform(vmin, vmax));
    c.isoKind = "uniform";
  } else if (pick < 0.7) {
    c.iso = float(c.values[size_t(rng.range(0, int(n) - 1))]);
    c.isoKind = "a stored value";
  } else if (pick < 0.8) {
    c.iso = float(rng.chance(0.5) ? vmin : vmax);
    c.isoKind = "min or max";
  } else {
    double a = c.values[size_t(rng.range(0, int(n) - 1))];
    double b = c.values[size_t(rng.range(0, int(n) - 1))];
    c.iso = float(0.5 * (a + b));
    c.isoKind = "between stored values";
  }

  // Geometry.
  int camKind = rng.range(0, 4);
  bool axisCam = camKind == 2 || camKind == 4;
  double g = rng.uniform();
  if (!axisCam && g < 0.2) {
    // A random affine matrix: rotation, scale, shear, translation.
    c.use_matrix = true;
    Vec3 ax = normalize(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1) + 1e-3));
    double ang = rng.uniform(0, 6.28), co = std::cos(ang), si = std::sin(ang);
    Mat4 rot = Mat4::identity();
    double x = ax.x, y = ax.y, z = ax.z;
    rot(0, 0) = co + x * x * (1 - co); rot(0, 1) = x * y * (1 - co) - z * si; rot(0, 2) = x * z * (1 - co) + y * si;
    rot(1, 0) = y * x * (1 - co) + z * si; rot(1, 1) = co + y * y * (1 - co); rot(1, 2) = y * z * (1 - co) - x * si;
    rot(2, 0) = z * x * (1 - co) - y * si; rot(2, 1) = z * y * (1 - co) + x * si; rot(2, 2) = co + z * z * (1 - co);
    Mat4 sh = Mat4::identity();
    sh(0, 0) = rng.uniform(0.5, 2); sh(1, 1) = rng.uniform(0.5, 2); sh(2, 2) = rng.uniform(0.5, 3);
    sh(0, 2) = rng.uniform(-0.5, 0.5); sh(1, 2) = rng.uniform(-0.5, 0.5);
    c.m = rot * sh;
    c.m(0, 3) = rng.uniform(-50, 50); c.m(1, 3) = rng.uniform(-50, 50); c.m(2, 3) = rng.uniform(-50, 50);
  } else if (g < 0.6) {
    for (int k = 0; k < 3; ++k) c.spacing[k] = rng.uniform(0.4, 3.0);
  }
  if (!c.use_matrix) {
    c.m = Mat4::identity();
    for (int k = 0; k < 3; ++k) c.m(k, k) = c.spacing[k];
  }
  Vec3 wlo(1e300, 1e300, 1e300), whi(-1e300, -1e300, -1e300);
  for (int q = 0; q < 8; ++q) {
    Vec3 p = transformPoint(c.m, Vec3((q & 1) ? nx - 1 : 0, (q & 2) ? ny - 1 : 0, (q & 4) ? nz - 1 : 0));
    for (int k = 0; k < 3; ++k) { wlo[k] = std::min(wlo[k], p[k]); whi[k] = std::max(whi[k], p[k]); }
  }

  c.w = uint32_t(rng.range(8, 40));
  c.h = uint32_t(rng.range(8, 40));
  double aspect = double(c.w) / c.h;
  switch (camKind) {
    case 0:
      c.camKind = "perspective orbit";
      c.cam = orbitCamera(wlo, whi, rng.uniform(0, 360), rng.uniform(-85, 85), rng.uniform(15, 60),
                          aspect, rng.uniform(1.3, 4));
      break;
    case 1:
      c.camKind = "orthographic orbit";
      c.cam = orbitCamera(wlo, whi, rng.uniform(0, 360), rng.uniform(-85, 85), 0, aspect,
                          rng.uniform(1.3, 4));
      break;
    case 2: {
      // Rays exactly along an axis; pixel centres every half voxel, on
      // multiples of 0.5 in index space: through cell edges and faces.
      c.camKind = "orthographic along an axis";
      c.w += c.w & 1;
      c.h += c.h & 1;
      int a = rng.range(0, 2), b = (a + 1) % 3, cc = (a + 2) % 3;
      double sign = rng.chance(0.5) ? 1 : -1;
      Vec3 centerIdx;
      centerIdx[a] = 0.5 * (c.dims[a] - 1);
      centerIdx[b] = std::floor(0.5 * (c.dims[b] - 1)) + 0.25;
      centerIdx[cc] = std::floor(0.5 * (c.dims[cc] - 1)) + 0.25;
      Vec3 center = transformPoint(c.m, centerIdx);
      Vec3 dir;
      dir[a] = sign;
      Vec3 up;
      up[b] = 1;
      double depthSpan = (c.dims[a] + 2) * c.spacing[a];
      Vec3 eye = center - dir * depthSpan;
      // Up along b: half_height covers h/2 pixels of 0.5 voxel. The image
      // right vector is dir x up = +-axis cc; keep its pixels 0.5 voxel too.
      double hh = 0.25 * c.h * c.spacing[b];
      double asp = (0.5 * c.w * c.spacing[cc]) / (0.5 * c.h * c.spacing[b]);
      c.cam = ortho(eye, center, up, hh, asp, 0.5, 3 * depthSpan);
      break;
    }
    case 3: {
      c.camKind = "perspective, eye inside the volume";
      Vec3 eye = transformPoint(c.m, Vec3(rng.uniform(0, nx - 1), rng.uniform(0, ny - 1),
                                          rng.uniform(0, nz - 1)));
      Vec3 dir = normalize(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
      Vec3 up = std::fabs(dir.z) < 0.9 ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
      c.cam = lookAt(eye, eye + dir, up, rng.uniform(40, 100), aspect, 0.01,
                     4 * length(whi - wlo) + 1);
      break;
    }
    default: {
      c.camKind = "perspective along an axis";
      int a = rng.range(0, 2);
      double sign = rng.chance(0.5) ? 1 : -1;
      Vec3 center = 0.5 * (wlo + whi);
      Vec3 dir;
      dir[a] = sign;
      Vec3 up;
      up[(a + 1) % 3] = 1;
      double r = 0.5 * length(whi - wlo);
      Vec3 eye = center - dir * (3 * r + 1);
      c.cam = lookAt(eye, center, up, 45, aspect, 0.1, 6 * r + 2);
    }
  }

  const float steps[] = {1.0f, 0.5f, 0.25f, 0.75f, 1.3f, 2.0f, 3.7f};
  c.step = steps[rng.range(0, 6)];
  c.node = rng.range(2, 16);
  c.beta = rng.chance(0.3) ? 0.0f : float(rng.uniform(0.5, 8));
  c.secant = rng.range(1, 4);
  return c;
}

VolumePtr createVolume(const RandomCase &c) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = c.type;
  d.data = c.bytes.data();
  d.data_bytes = c.bytes.size();
  for (int k = 0; k < 3; ++k) {
    d.dims[k] = uint64_t(c.dims[k]);
    d.spacing[k] = c.spacing[k];
  }
  d.rescale_slope = c.slope;
  d.rescale_intercept = c.intercept;
  if (c.use_matrix) {
    d.flags |= ISC_VOLUME_MATRIX;
    std::memcpy(d.index_to_world, c.m.m, sizeof d.index_to_world);
  }
  return VolumePtr(isc_volume_create(&d));
}

// Compares two frames bit for bit; returns the number of differing pixels
// and describes the first few.
int diffFrames(const Frame &a, const Frame &b, std::string *report) {
  int bad = 0;
  std::ostringstream s;
  s.precision(9);
  for (uint32_t row = 0; row < a.height; ++row)
    for (uint32_t x = 0; x < a.width; ++x) {
      float da = a.depthAt(x, row), db = b.depthAt(x, row);
      bool depthSame = std::memcmp(&da, &db, sizeof da) == 0;
      bool rgbaSame = std::memcmp(a.pixel(x, row), b.pixel(x, row), 4) == 0;
      if (depthSame && rgbaSame) continue;
      if (bad < 4) {
        const uint8_t *pa = a.pixel(x, row), *pb = b.pixel(x, row);
        s << "\n    pixel (" << x << "," << row << "): brute depth " << da << " rgba "
          << int(pa[0]) << "," << int(pa[1]) << "," << int(pa[2]) << "," << int(pa[3])
          << " | minmax depth " << db << " rgba " << int(pb[0]) << "," << int(pb[1]) << ","
          << int(pb[2]) << "," << int(pb[3]);
      }
      ++bad;
    }
  *report = s.str();
  return bad;
}

const int kModes[] = {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT,
                      ISC_INTERSECT_EXACT};

struct Tally {
  int renders = 0, badRenders = 0;
  uint64_t pixels = 0, hits = 0;
};

void compareMethods(isc_renderer *r, const isc_volume *vol, uint32_t w, uint32_t h,
                    const std::string &what, Tally *t) {
  for (int mode : kModes) {
    ASSERT_EQ(isc_renderer_set_int(r, ISC_PARAM_INTERSECT, mode), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r, ISC_PARAM_METHOD, ISC_METHOD_BRUTE), ISC_OK);
    Frame fb = renderFrame(r, vol, w, h, ISC_DEPTH_EYE);
    ASSERT_EQ(fb.status, ISC_OK) << what << ": " << fb.message;
    ASSERT_EQ(isc_renderer_set_int(r, ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
    Frame fm = renderFrame(r, vol, w, h, ISC_DEPTH_EYE);
    ASSERT_EQ(fm.status, ISC_OK) << what << ": " << fm.message;
    std::string report;
    int bad = diffFrames(fb, fm, &report);
    ++t->renders;
    t->pixels += uint64_t(w) * h;
    for (float d : fb.depth) t->hits += std::isfinite(d);
    if (bad) {
      ++t->badRenders;
      ADD_FAILURE() << what << ", mode " << intersectName(mode) << ": " << bad << " of "
                    << w * h << " pixels differ between brute and minmax" << report;
    }
  }
}

// A one-thread renderer with the case's camera, surface, step, node size,
// beta and secant steps.
void caseRenderer(const RandomCase &c, RendererPtr *out) {
  RendererPtr r(isc_renderer_create(c.w, c.h));
  ASSERT_TRUE(r) << isc_last_error_message();
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &c.cam), ISC_OK) << c.describe();
  ASSERT_EQ(setSurface(r.get(), c.iso), ISC_OK) << c.describe();
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, c.step), ISC_OK) << c.describe();
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_MINMAX_NODE, c.node), ISC_OK) << c.describe();
  ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_MINMAX_BETA, c.beta), ISC_OK) << c.describe();
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_SECANT_STEPS, c.secant), ISC_OK) << c.describe();
  *out = std::move(r);
}

TEST(MinmaxVsBrute, RandomVolumesIdentical) {
  Rng rng(0x15C0CA57ull);
  Tally t;
  int cases = 200;
  for (int i = 0; i < cases; ++i) {
    RandomCase c = makeCase(rng, i);
    VolumePtr vol = createVolume(c);
    ASSERT_TRUE(vol) << c.describe() << ": " << isc_last_error_message();
    RendererPtr r;
    ASSERT_NO_FATAL_FAILURE(caseRenderer(c, &r));
    ASSERT_NO_FATAL_FAILURE(compareMethods(r.get(), vol.get(), c.w, c.h, c.describe(), &t));
  }
  std::printf("[minmax vs brute] %d cases, %d renders compared, %llu of %llu pixels hit, %d "
              "renders differ\n",
              cases, t.renders, (unsigned long long)t.hits, (unsigned long long)t.pixels,
              t.badRenders);
  EXPECT_GT(t.hits, t.pixels / 10) << "too few hits: the comparison would be vacuous";
  EXPECT_EQ(t.badRenders, 0);
}

// Surfaces in a small part of the volume: the active box (activeBounds)
// cuts most searches and drops whole rays, and still no pixel may differ.
// Minmax must cast fewer rays than brute force, or the cut was not tried.
TEST(MinmaxVsBrute, ActiveBoxCutsAreInvisible) {
  Rng rng(0xAC71BE0Full);
  Tally t;
  uint64_t bruteRays = 0, minmaxRays = 0;
  const int cases = 60;
  for (int i = 0; i < cases; ++i) {
    RandomCase c = makeCase(rng, i, true);
    VolumePtr vol = createVolume(c);
    ASSERT_TRUE(vol) << c.describe() << ": " << isc_last_error_message();
    RendererPtr r;
    ASSERT_NO_FATAL_FAILURE(caseRenderer(c, &r));
    ASSERT_NO_FATAL_FAILURE(compareMethods(r.get(), vol.get(), c.w, c.h, c.describe(), &t));
    for (int method : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX}) {
      ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), ISC_OK);
      Frame f = renderFrame(r.get(), vol.get(), c.w, c.h);
      ASSERT_EQ(f.status, ISC_OK) << c.describe() << ": " << f.message;
      (method == ISC_METHOD_BRUTE ? bruteRays : minmaxRays) += f.stats.rays_cast;
    }
  }
  std::printf("[minmax vs brute, sparse] %d cases, %d renders compared, %llu of %llu pixels "
              "hit, %d renders differ; rays cast: brute %llu, minmax %llu\n",
              cases, t.renders, (unsigned long long)t.hits, (unsigned long long)t.pixels,
              t.badRenders, (unsigned long long)bruteRays, (unsigned long long)minmaxRays);
  EXPECT_GT(t.hits, t.pixels / 50) << "too few hits: the comparison would be vacuous";
  EXPECT_LT(minmaxRays, bruteRays * 3 / 4) << "the active box cut too few rays to be tested";
  EXPECT_EQ(t.badRenders, 0);
}

// The shipped CT sample, several node sizes and betas.
TEST(MinmaxVsBrute, SampleCtHeadIdentical) {
  CtSample ct;
  std::string err;
  ASSERT_TRUE(loadCtSample(&ct, &err)) << err << " (the shipped sample under tests/data)";
  VolumePtr vol = ctVolume(ct);
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 64, h = 64;
  RendererPtr r(isc_renderer_create(w, h));
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  Vec3 lo(0, 0, 0), hi((ct.dims[0] - 1) * 2.0, (ct.dims[1] - 1) * 2.0, (ct.dims[2] - 1) * 2.0);
  Tally t;
  struct Knobs { int node; float beta; float step; };
  const Knobs knobs[] = {{8, 0, 1}, {4, 0, 0.5f}, {16, 1.5f, 1}, {3, 7.0f, 2.5f}};
  for (double iso : {-500.0, 400.0})
    for (const Knobs &k : knobs)
      for (int cam = 0; cam < 2; ++cam) {
        isc_camera c = cam == 0 ? orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0)
                                : orbitCamera(lo, hi, 200, -10, 0, 1.0, 3.0);
        ASSERT_EQ(isc_renderer_set_camera(r.get(), &c), ISC_OK);
        ASSERT_EQ(setSurface(r.get(), iso), ISC_OK);
        ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_MINMAX_NODE, k.node), ISC_OK);
        ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_MINMAX_BETA, k.beta), ISC_OK);
        ASSERT_EQ(isc_renderer_set_float(r.get(), ISC_PARAM_STEP, k.step), ISC_OK);
        std::ostringstream what;
        what << "CT sample iso " << iso << ", node " << k.node << ", beta " << k.beta << ", step "
             << k.step << ", camera " << cam;
        ASSERT_NO_FATAL_FAILURE(compareMethods(r.get(), vol.get(), w, h, what.str(), &t));
      }
  std::printf("[minmax vs brute] CT sample: %d renders, %llu of %llu pixels hit, %d differ\n",
              t.renders, (unsigned long long)t.hits, (unsigned long long)t.pixels, t.badRenders);
  EXPECT_GT(t.hits, t.pixels / 10);
}

// The full-resolution head from ../shared/data, when present.
TEST(MinmaxVsBrute, SharedCtHeadIdentical) {
  std::vector<uint8_t> bytes;
  std::string err;
  const int nx = 256, ny = 256, nz = 234;
  if (!loadSharedRaw("vhf_head_ct", size_t(nx) * ny * nz * 2, &bytes, &err))
    GTEST_SKIP() << "skipped: " << err;
  std::vector<int16_t> vox(size_t(nx) * ny * nz);
  for (size_t i = 0; i < vox.size(); ++i)
    vox[i] = int16_t(uint16_t(bytes[2 * i]) | (uint16_t(bytes[2 * i + 1]) << 8));
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_INT16;
  d.data = vox.data();
  d.data_bytes = vox.size() * 2;
  d.dims[0] = nx;
  d.dims[1] = ny;
  d.dims[2] = nz;
  VolumePtr vol(isc_volume_create(&d));
  ASSERT_TRUE(vol) << isc_last_error_message();
  const uint32_t w = 96, h = 96;
  RendererPtr r(isc_renderer_create(w, h));
  ASSERT_TRUE(r);
  ASSERT_EQ(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, 0), ISC_OK);
  Vec3 lo(0, 0, 0), hi(nx - 1, ny - 1, nz - 1);
  Tally t;
  for (double iso : {-500.0, 400.0}) {
    isc_camera c = orbitCamera(lo, hi, 30, 20, 30, 1.0, 3.0);
    ASSERT_EQ(isc_renderer_set_camera(r.get(), &c), ISC_OK);
    ASSERT_EQ(setSurface(r.get(), iso), ISC_OK);
    ASSERT_NO_FATAL_FAILURE(compareMethods(r.get(), vol.get(), w, h,
                                           "vhf_head_ct iso " + std::to_string(iso), &t));
  }
  EXPECT_GT(t.hits, t.pixels / 10);
}

}  // namespace
