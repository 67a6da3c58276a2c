/**
 * \file fuzz_traverse_diff.cpp
 * \brief Fuzz target: differential traversal. Aborts when two ways of
 *        tracing the same rays disagree beyond their documented tolerance.
 *
 * On a valid fuzzed volume (fuzz_volume.h) and orbit camera, viewport up to
 * 32x32, with fuzzed intersection mode, step, secant steps, node size and
 * beta:
 *  1. ISC_METHOD_MINMAX against ISC_METHOD_BRUTE: skipping must be
 *     invisible, so RGBA and depth must be identical bit for bit (the
 *     contract tests/analytic/test_minmax_vs_brute.cpp also holds), at
 *     the first camera and at each later one of the turntable below.
 *  2. A turntable of 4 frames (small azimuth steps, so frame-to-frame reuse
 *     applies; or, with the angle limit lifted, turns of up to 180 degrees
 *     of azimuth and 90 of elevation) with ISC_METHOD_PARC, ISC_METHOD_ISBS and
 *     ISC_METHOD_ISBS_FULL against ISC_METHOD_MINMAX, each only when
 *     isc_renderer_set_int accepts the method (they answer
 *     ISC_ERROR_UNSUPPORTED until they land). They only move where a ray's
 *     search starts and stops on the same sample lattice. PARC's bounds
 *     come from the voxels, so its frames must be identical. The bounding
 *     surface trusts the previous frame's samples: a feature they stepped
 *     over (thinner than a step or a pixel) may be skipped, so an isbs
 *     pixel may show a later surface or none where minmax shows one (or,
 *     at the same first depth, miss a translucent layer behind it), but
 *     never an earlier one or one minmax does not see (docs/bsurf.md), and,
 *     where the frame resolves the voxels (a pixel spans at most a voxel
 *     at the box and the step is at most a voxel), at most
 *     kBsurfLatePixels of a frame's pixels may differ, not counting those
 *     whose surface the previous frame lost too (a loss counted where it
 *     first occurs) or lies between rays of the previous frame that all
 *     passed it, unclipped up to it (a feature thinner than a pixel, which
 *     a voxel-wide pixel does not rule out; lateExcused), or, unclipped,
 *     lies in front of four saved rays that went on past it (to a hit
 *     behind it or none) while the ray's level comes back to its entry
 *     level once and stays there up to isbs's later crossing or, for an
 *     isbs miss, its end (a whole feature, an even number of crossings,
 *     stepped over: no level comparison tells it; wholeFeatureSkipped).
 *  3. ISC_INTERSECT_EXACT against the double-precision dense-bisection
 *     reference tracer (tests/common/reference_tracer.h), on volumes whose
 *     voxels are all finite: depth within 1e-3 voxel along the ray and the
 *     same hit mask, except on rays the reference measures as grazing the
 *     surface within kGrazeEps, rays that enter the box inside the solid
 *     (the same rules as tests/analytic/analytic_util.h), rays whose box
 *     entry or exit lies on the surface to rounding (the field within 1e-12
 *     of the isovalue there, or within kEndEps voxel of it along the ray),
 *     rays lying in the plane of a box face (they meet the box or not by
 *     rounding), rays whose library crossing comes first at a point
 *     where the field is within rounding of the isovalue for voxels a
 *     million times larger (rootByCornerRounding), and rays whose
 *     reference crossing the library passes is such a point with the
 *     reference's next crossing within 1e-6 voxel. With
 *     several surfaces the depth is that of the first crossing of any
 *     surface of non-zero opacity (the header's depth output), so the
 *     reference traces each such surface and takes the nearest; rays that
 *     start inside one of them or graze one are excused. Not with clipping
 *     or a host depth: the reference has neither.
 *
 * The state all three compare (read after everything older inputs hold,
 * so that zeros, and the regress-* inputs, mean one opaque surface, no
 * clipping and no host depth): 1 to 4 surfaces of distinct values (given
 * unsorted, some of opacity 0 or partial), the opacity threshold, up to 3
 * clip planes and a clip box (inside or outside, aligned or rotated) with
 * caps on or off and their grey map, and a host depth buffer (eye depth
 * or window z across the view, NaN holes, +inf). Every frame is also held
 * to the host depth: no output depth behind it (kHostDepthRel).
 */
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "fuzz_data.h"
#include "fuzz_volume.h"
#include "isocast.h"
#include "reference_tracer.h"

using namespace iscfuzz;

namespace {

constexpr int kAccelMismatchPixels = 0;
constexpr int kBsurfLatePixels = 2;
constexpr double kExactDepthTol = 1e-3;  // voxels along the ray
// Rays whose field comes within this of the isovalue are excused: the
// reference's dense bisection cannot resolve crossings that narrow (a
// 5-minute run found one at 3e-3 where the cubic dips across and the
// reference sees no sign change).
constexpr double kGrazeEps = 1e-2;
/// Voxels: a ray's box entry or exit this close to a surface (to first
/// order) is a touch that rounding decides (exactAgainstReference).
constexpr double kEndEps = 1e-9;
// An output eye depth against the host's depth where the ray ends: the
// same point reached by two ways, rounded to float (a few ulps).
constexpr double kHostDepthRel = 1e-6;
constexpr int kMaxSurfaces = 4;
// One colour per surface: a method that shows another surface differs.
const float kColors[kMaxSurfaces][3] = {
    {0.9f, 0.8f, 0.7f}, {0.2f, 0.6f, 0.9f}, {0.9f, 0.3f, 0.2f}, {0.4f, 0.9f, 0.3f}};

struct Image {
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
};

/** A host depth buffer (rows top-down, pitch 4 * width); empty: none. */
struct HostDepth {
  std::vector<float> values;
  int32_t mode = ISC_DEPTH_EYE;
};

/** What the comparisons share beyond the first isovalue (v0.3 state). */
struct Extras {
  std::vector<isc_isosurface> surfaces;  // as given (distinct values)
  float threshold = 0.95f;
  std::vector<double> planes;  // 4 per plane
  isc_clip_box box;
  int32_t cap = 1;
  float capLevel = 0.0f, capWidth = 0.0f;
  HostDepth host;
  bool clipping() const { return !planes.empty() || box.mode != ISC_CLIP_BOX_OFF; }
};

/** Sets the shared state on a renderer (every call must succeed). */
void applyExtras(isc_renderer *r, const Extras &x) {
  ISC_FUZZ_CHECK(isc_renderer_set_isosurfaces(r, x.surfaces.data(),
                                              uint32_t(x.surfaces.size())) == ISC_OK,
                 "isosurfaces");
  ISC_FUZZ_CHECK(isc_renderer_set_float(r, ISC_PARAM_OPACITY_THRESHOLD, x.threshold) ==
                     ISC_OK,
                 "opacity threshold");
  ISC_FUZZ_CHECK(isc_renderer_set_clip_planes(r, x.planes.empty() ? nullptr : x.planes.data(),
                                              uint32_t(x.planes.size() / 4)) == ISC_OK,
                 "clip planes");
  ISC_FUZZ_CHECK(isc_renderer_set_clip_box(r, &x.box) == ISC_OK, "clip box");
  ISC_FUZZ_CHECK(isc_renderer_set_int(r, ISC_PARAM_CAP, x.cap) == ISC_OK, "cap");
  ISC_FUZZ_CHECK(isc_renderer_set_float(r, ISC_PARAM_CAP_LEVEL, x.capLevel) == ISC_OK,
                 "cap level");
  ISC_FUZZ_CHECK(isc_renderer_set_float(r, ISC_PARAM_CAP_WIDTH, x.capWidth) == ISC_OK,
                 "cap width");
}

Image render(isc_renderer *r, const isc_volume *vol, uint32_t w, uint32_t h,
             const HostDepth &host) {
  Image im;
  im.rgba.assign(size_t(w) * h * 4, 0);
  im.depth.assign(size_t(w) * h, 0.0f);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = im.rgba.data();
  fb.rgba_pitch = size_t(w) * 4;
  fb.depth = im.depth.data();
  fb.depth_pitch = size_t(w) * 4;
  fb.depth_mode = ISC_DEPTH_EYE;
  if (!host.values.empty()) {
    fb.host_depth = host.values.data();
    fb.host_depth_pitch = size_t(w) * 4;
    fb.host_depth_mode = host.mode;
  }
  const isc_status st = isc_renderer_render(r, vol, &fb, nullptr);
  if (st != ISC_OK) fail("render failed:", isc_renderer_error_message(r));
  return im;
}

int differingPixels(const Image &a, const Image &b, int *first) {
  int n = 0;
  *first = -1;
  for (size_t i = 0; i < a.depth.size(); ++i)
    if (std::memcmp(&a.depth[i], &b.depth[i], 4) != 0 ||
        std::memcmp(&a.rgba[4 * i], &b.rgba[4 * i], 4) != 0) {
      if (*first < 0) *first = int(i);
      ++n;
    }
  return n;
}

/// isbs against minmax: pixels where isbs shows a later surface or none
/// (allowed, marked in lateMask, counted unless excused(i)), and the first
/// where it shows an earlier one, one minmax does not, or where neither
/// shows one but their outputs differ (a violation), else -1.
template <class Excused>
int bsurfLatePixels(const Image &a, const Image &b, int *violation, int *first,
                    std::vector<uint8_t> *lateMask, Excused &&excused) {
  int late = 0;
  *violation = *first = -1;
  lateMask->assign(a.depth.size(), 0);
  for (size_t i = 0; i < a.depth.size(); ++i) {
    const bool same = std::memcmp(&a.depth[i], &b.depth[i], 4) == 0 &&
                      std::memcmp(&a.rgba[4 * i], &b.rgba[4 * i], 4) == 0;
    if (same) continue;
    // A pixel shows a surface or cap when its alpha is not 0: the
    // background is transparent and every surface shown has an opacity of
    // at least 0.05 (its depth alone cannot tell: without a surface it is
    // the host's, which a surface at the ray's end may equal).
    // The same first depth with other colours is a translucent layer
    // behind it found or missed (a later surface, allowed and counted).
    const bool aHit = a.rgba[4 * i + 3] != 0, bHit = b.rgba[4 * i + 3] != 0;
    if (!bHit || (aHit && a.depth[i] < b.depth[i])) {
      if (*violation < 0) *violation = int(i);
      continue;
    }
    (*lateMask)[i] = 1;
    if (excused(i)) continue;
    if (*first < 0) *first = int(i);
    ++late;
  }
  return late;
}

void reportDiff(const char *what, const Image &a, const Image &b, int i,
                uint32_t w) {
  std::fprintf(stderr,
               "%s: first difference at pixel (%d,%d): depth %.9g vs %.9g, "
               "rgba %u,%u,%u,%u vs %u,%u,%u,%u\n",
               what, i % int(w), i / int(w), a.depth[i], b.depth[i],
               a.rgba[4 * i], a.rgba[4 * i + 1], a.rgba[4 * i + 2],
               a.rgba[4 * i + 3], b.rgba[4 * i], b.rgba[4 * i + 1],
               b.rgba[4 * i + 2], b.rgba[4 * i + 3]);
}

/** The index-to-world matrix of a fuzzed volume. */
isct::Mat4 indexToWorld(const isc_volume_desc &d) {
  if (d.flags & ISC_VOLUME_MATRIX) return isct::Mat4::fromArray(d.index_to_world);
  isct::Mat4 m = isct::Mat4::identity();
  for (int a = 0; a < 3; ++a) {
    m(a, a) = d.spacing[a];
    m(a, 3) = d.origin[a];
  }
  return m;
}

/** The u at which a + u (b - a) (index space) has eye depth `depth` under
 *  toEye (index to eye; eye depth is affine along a line); NaN if the
 *  depth does not change along it. */
double atEyeDepth(const isct::Mat4 &toEye, const isct::Vec3 &a, const isct::Vec3 &b,
                  double depth) {
  const double da = -isct::transformPoint(toEye, a).z;
  const double slope = -isct::transformPoint(toEye, b).z - da;
  return slope != 0.0 ? (depth - da) / slope : NAN;
}

/** Whether the field at index point q lies within rounding of iso for
 *  the voxels around it (the 4 x 4 x 4 around q's cell, so both cells of
 *  a face): |f - iso| <= 1e-12 of their largest magnitude M, where M is at
 *  least 1e6 times iso's (and 1e6): only there can rounding of a cell's
 *  cubic make a root of a point the field misses the isovalue by. */
bool rootByCornerRounding(const isct::ReferenceTracer &tracer, const isct::Vec3 &q, double iso) {
  const isct::RefVolume &v = tracer.volume();
  const double p[3] = {q.x, q.y, q.z};
  int c[3];
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(p[a])) return false;
    c[a] = int(std::floor(std::min(std::max(p[a], 0.0), double(v.dims[a] - 1))));
  }
  double m = 0.0;
  for (int k = c[2] - 1; k <= c[2] + 2; ++k)
    for (int j = c[1] - 1; j <= c[1] + 2; ++j)
      for (int i = c[0] - 1; i <= c[0] + 2; ++i) {
        const int ii = std::min(std::max(i, 0), v.dims[0] - 1);
        const int jj = std::min(std::max(j, 0), v.dims[1] - 1);
        const int kk = std::min(std::max(k, 0), v.dims[2] - 1);
        m = std::max(m, std::fabs(v.at(ii, jj, kk)));
      }
  return m >= 1e6 * std::max(1.0, std::fabs(iso)) &&
         std::fabs(tracer.field(q) - iso) <= 1e-12 * m;
}

/** The largest distance, in voxels, between the rays of neighbouring
 *  pixels where they meet a corner of the box (infinite when that cannot
 *  be measured: a corner behind the eye, a singular transform). */
double pixelFootprintVoxels(const isc_volume_desc &d, const isc_camera &cam,
                            uint32_t w, uint32_t h) {
  const isct::Mat4 m = isct::Mat4::fromArray(cam.projection) *
                       isct::Mat4::fromArray(cam.view) * indexToWorld(d);
  isct::Mat4 inv;
  if (!isct::invert(m, &inv)) return HUGE_VAL;
  double worst = 0.0;
  for (int c = 0; c < 8; ++c) {
    const double p[4] = {(c & 1) ? double(d.dims[0] - 1) : 0.0,
                         (c & 2) ? double(d.dims[1] - 1) : 0.0,
                         (c & 4) ? double(d.dims[2] - 1) : 0.0, 1.0};
    double q[4];
    isct::mul4(m, p, q);
    if (!(q[3] > 0.0)) return HUGE_VAL;
    const isct::Vec3 ndc(q[0] / q[3], q[1] / q[3], q[2] / q[3]);
    const isct::Vec3 at = isct::transformPoint(inv, ndc);
    const isct::Vec3 nx = isct::transformPoint(inv, ndc + isct::Vec3(2.0 / w, 0, 0));
    const isct::Vec3 ny = isct::transformPoint(inv, ndc + isct::Vec3(0, 2.0 / h, 0));
    worst = std::max({worst, isct::length(nx - at), isct::length(ny - at)});
  }
  return std::isfinite(worst) ? worst : HUGE_VAL;
}

/** Stored voxel (i,j,k) of the fuzzed buffer as a double. */
double storedVoxel(const FuzzVolume &fv, uint64_t i, uint64_t j, uint64_t k) {
  const isc_volume_desc &d = fv.desc;
  const size_t es = voxelBytes(d.type);
  const bool packed = !d.strides[0] && !d.strides[1] && !d.strides[2];
  const int64_t sx = packed ? int64_t(es) : d.strides[0];
  const int64_t sy = packed ? int64_t(es * d.dims[0]) : d.strides[1];
  const int64_t sz =
      packed ? int64_t(es * d.dims[0] * d.dims[1]) : d.strides[2];
  const uint8_t *p = fv.buffer.data() + i * sx + j * sy + k * sz;
  switch (d.type) {
    case ISC_VOXEL_UINT8:
      return *p;
    case ISC_VOXEL_INT16: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case ISC_VOXEL_UINT16: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

/** The fuzzed voxels as the reference's volume, in stored units; false if
 *  one is not finite (the reference assumes finite voxels). */
bool refVolume(const FuzzVolume &fv, isct::RefVolume *rv) {
  const isc_volume_desc &d = fv.desc;
  for (int a = 0; a < 3; ++a) rv->dims[a] = int(d.dims[a]);
  rv->values.resize(size_t(d.dims[0] * d.dims[1] * d.dims[2]));
  size_t n = 0;
  for (uint64_t k = 0; k < d.dims[2]; ++k)
    for (uint64_t j = 0; j < d.dims[1]; ++j)
      for (uint64_t i = 0; i < d.dims[0]; ++i) {
        const double v = storedVoxel(fv, i, j, k);
        if (!std::isfinite(v)) return false;
        rv->values[n++] = v;
      }
  rv->index_to_world = indexToWorld(d);
  return true;
}

/** An isovalue moved off the stored values: if v (rescaled, in double,
 *  as exact mode and the reference compare it) is within 1e-12 of a
 *  voxel's value (relative), the same stored value plus a clear gap
 *  (0.37 for integer types, 1e-3 relative for floats), rescaled back and
 *  rounded to float; the gap doubles until that float still lies half
 *  the gap clear (a rescaled value of -1000 with slope 0.01 rounds a gap
 *  of 1e-5 away). */
float awayFromStoredValues(const FuzzVolume &fv, float v) {
  const isc_volume_desc &d = fv.desc;
  const double stored = (double(v) - d.rescale_intercept) / d.rescale_slope;
  for (uint64_t k = 0; k < d.dims[2]; ++k)
    for (uint64_t j = 0; j < d.dims[1]; ++j)
      for (uint64_t i = 0; i < d.dims[0]; ++i) {
        const double sv = storedVoxel(fv, i, j, k);
        const double tol = 1e-12 * std::max(1.0, std::fabs(sv));
        if (!(std::fabs(sv - stored) <= tol)) continue;
        const double gap0 = d.type == ISC_VOXEL_FLOAT32
                                ? 1e-3 * std::max(1.0, std::fabs(sv))
                                : 0.37;
        const double fmax = std::numeric_limits<float>::max();
        float out = v;
        for (double gap = gap0; gap < 1e6 * gap0; gap *= 2.0) {
          const double moved = (sv + gap) * d.rescale_slope + d.rescale_intercept;
          out = float(std::max(-fmax, std::min(fmax, moved)));
          const double back = (double(out) - d.rescale_intercept) / d.rescale_slope;
          if (std::fabs(back - sv) >= 0.5 * gap0) break;
        }
        return out;
      }
  return v;
}

void setCommon(isc_renderer *r, int method, int mode, float step, int secant,
               int node, float beta) {
  ISC_FUZZ_CHECK(isc_renderer_set_int(r, ISC_PARAM_METHOD, method) == ISC_OK,
                 "method");
  ISC_FUZZ_CHECK(isc_renderer_set_int(r, ISC_PARAM_INTERSECT, mode) == ISC_OK,
                 "intersect");
  ISC_FUZZ_CHECK(isc_renderer_set_float(r, ISC_PARAM_STEP, step) == ISC_OK,
                 "step");
  ISC_FUZZ_CHECK(
      isc_renderer_set_int(r, ISC_PARAM_SECANT_STEPS, secant) == ISC_OK,
      "secant");
  ISC_FUZZ_CHECK(isc_renderer_set_int(r, ISC_PARAM_MINMAX_NODE, node) == ISC_OK,
                 "node");
  ISC_FUZZ_CHECK(
      isc_renderer_set_float(r, ISC_PARAM_MINMAX_BETA, beta) == ISC_OK, "beta");
  ISC_FUZZ_CHECK(isc_renderer_set_int(r, ISC_PARAM_THREADS, 1) == ISC_OK,
                 "threads");
}

void exactAgainstReference(const FuzzVolume &fv, const isc_camera &cam,
                           const std::vector<isc_isosurface> &surfaces,
                           const Image &lib, uint32_t w, uint32_t h) {
  const isc_volume_desc &d = fv.desc;
  // An axis of one voxel makes the box flat: only rays lying exactly in
  // its plane meet it, and whether they do is rounding (not compared).
  if (d.dims[0] < 2 || d.dims[1] < 2 || d.dims[2] < 2) return;
  isct::RefVolume rv;
  if (!refVolume(fv, &rv)) return;  // the reference assumes finite voxels
  // The reference works in stored units, as the library does. Surfaces of
  // opacity 0 are crossed but never shown: only the others set the depth.
  std::vector<double> isoStored;
  for (const isc_isosurface &s : surfaces)
    if (s.rgba[3] > 0.0f)
      isoStored.push_back((double(s.value) - d.rescale_intercept) / d.rescale_slope);
  isct::ReferenceTracer tracer(rv);
  isct::RefCamera rc;
  rc.view = isct::Mat4::fromArray(cam.view);
  rc.proj = isct::Mat4::fromArray(cam.projection);
  rc.width = int(w);
  rc.height = int(h);
  // At most ~128 traces (a regular subset of pixels): the reference is slow.
  const double budget = 128.0 / double(std::max<size_t>(1, isoStored.size()));
  const uint32_t stride = uint32_t(std::ceil(std::sqrt(double(w) * h / budget)));
  for (uint32_t row = 0; row < h; row += stride)
    for (uint32_t x = 0; x < w; x += stride) {
      const isct::RefRay ray = tracer.pixelRay(rc, int(x), int(row));
      isct::RefHit ref;  // the nearest crossing of a shown surface
      // A ray running in the plane of a box face (an orthographic view
      // aligned with the box) meets the box or misses it by rounding, as
      // the flat box above: not compared.
      bool excused = false;
      for (int a = 0; a < 3; ++a) {
        const double tol = 1e-9 * std::max(1.0, std::fabs(ray.o[a]));
        excused = excused || (std::fabs(ray.d[a]) < 1e-9 &&
                              (std::fabs(ray.o[a]) < tol ||
                               std::fabs(ray.o[a] - double(d.dims[a] - 1)) < tol));
      }
      // Whether the surface lies within kEndEps voxel of the ray's end at
      // t, to first order along the ray: |f - iso| against the field's slope
      // there. The library's entry and exit are the reference's up to
      // rounding, and a field as steep as 1e36 a voxel turns that into
      // values far past the isovalue (reliability finding 55).
      auto surfaceAtEnd = [&](double g, double t) {
        const isct::Vec3 grad = tracer.gradient(ray.o + ray.d * t);
        const double slope = grad.x * ray.d.x + grad.y * ray.d.y + grad.z * ray.d.z;
        return std::fabs(g) <= kEndEps * std::fabs(slope);
      };
      double refIso = 0.0;
      for (const double iso : isoStored) {
        const isct::RefHit hit = tracer.trace(rc, ray, iso);
        // The field at the box's entry or exit equal to the isovalue to
        // rounding (2e-13 over it at an exit, found by this target), or the
        // surface within rounding of the entry or exit point: the ray
        // touches the surface on the boundary, and rounding decides.
        const double touch = 1e-12 * std::max(1.0, std::fabs(iso));
        excused = excused || (hit.box_hit && hit.starts_inside) ||
                  hit.clearance < kGrazeEps ||
                  (hit.box_hit && (std::fabs(hit.g_entry) <= touch ||
                                   std::fabs(hit.g_exit) <= touch ||
                                   surfaceAtEnd(hit.g_entry, ray.t_enter) ||
                                   surfaceAtEnd(hit.g_exit, ray.t_exit)));
        if (hit.hit && (!ref.hit || hit.t < ref.t)) {
          ref = hit;
          refIso = iso;
        }
      }
      if (excused) continue;
      const float dl = lib.depth[size_t(row) * w + x];
      const bool hit = std::isfinite(dl);
      // A library crossing before the reference's, or where it has none,
      // at a point where the field is within rounding of an isovalue for
      // voxels a million times larger: the library's cubic on such corners
      // rounds by about 1e-15 of them and may find a root the field does
      // not have (reliability finding 57). Not compared. The crossing is
      // known only from the float depth, so the point is tried at that
      // depth and a float step either side of it: a field rising by 1e37 a
      // voxel is -1e31 at 1e-6 voxel from the face where it is within
      // rounding (finding 63).
      const isct::Mat4 toEye = isct::Mat4::fromArray(cam.view) * rv.index_to_world;
      const double tl = hit ? atEyeDepth(toEye, ray.o, ray.o + ray.d, dl) : HUGE_VAL;
      if (hit) {
        bool early = !ref.hit || tl < ref.t - kExactDepthTol;
        if (early && std::isfinite(tl)) {
          bool rounding = false;
          for (const float dq : {dl, std::nextafter(dl, -HUGE_VALF), std::nextafter(dl, HUGE_VALF)}) {
            const double tq = atEyeDepth(toEye, ray.o, ray.o + ray.d, dq);
            if (!std::isfinite(tq)) continue;
            for (const double iso : isoStored)
              rounding = rounding || rootByCornerRounding(tracer, ray.o + ray.d * tq, iso);
          }
          if (rounding) continue;
        }
      }
      // The mirror case: a reference crossing the library passes (a later
      // crossing, or none) at a point where the field is within rounding of
      // the isovalue for such voxels, with the reference's next crossing
      // within 1e-6 voxel: a sliver of its own rounding (finding 62: the
      // reference's cell beyond a face, with corners of -5.5e36, evaluates
      // the face's field, -3.8e11 against an isovalue of -194, by about
      // 1e21 and flips its state there and back 1e-9 voxel on).
      if (ref.hit && !(tl <= ref.t + kExactDepthTol) && ref.t_next - ref.t <= 1e-6 &&
          rootByCornerRounding(tracer, ray.o + ray.d * ref.t, refIso))
        continue;
      char detail[256];
      std::snprintf(detail, sizeof detail,
                    "pixel (%u,%u): library depth %.9g, reference hit %d depth "
                    "%.9g t %.9g "
                    "clearance %.3g",
                    x, row, dl, int(ref.hit), ref.depth, ref.t, ref.clearance);
      if (hit != ref.hit)
        fail("exact vs reference: hit mask differs at", detail);
      if (!hit) continue;
      const double err = (double(dl) - ref.depth) / ref.ddepth_dt;
      // float depth output: allow its rounding as well.
      const double floatUlp =
          std::fabs(ref.depth) * 1.2e-7 / std::fabs(ref.ddepth_dt);
      if (!(std::fabs(err) <= kExactDepthTol + floatUlp))
        fail("exact vs reference: depth differs at", detail);
    }
}

/** The host's eye depth at pixel i (NaN: no geometry; +inf: none before
 *  the far plane): window z converted under the camera. */
double hostEyeDepth(const isc_camera &cam, const HostDepth &host, size_t i) {
  const float v = host.values[i];
  if (host.mode == ISC_DEPTH_EYE || !(v == v)) return v;
  if (!(v < 1.0f)) return HUGE_VAL;
  const double ndc = 2.0 * v - 1.0, a = cam.projection[10], b = cam.projection[14];
  return isPerspective(cam) ? b / (ndc + a) : (b - ndc) / a;
}

/** The part of the segment a..b inside the axis-aligned box [lo, hi], as
 *  parameters [t0, t1] of a..b; false if none. */
bool clipToBox(const isct::Vec3 &a, const isct::Vec3 &b, const double lo[3], const double hi[3],
               double *t0, double *t1) {
  *t0 = 0.0;
  *t1 = 1.0;
  const double pa[3] = {a.x, a.y, a.z}, pb[3] = {b.x, b.y, b.z};
  for (int k = 0; k < 3; ++k) {
    const double d = pb[k] - pa[k];
    if (d == 0.0) {
      if (pa[k] < lo[k] || pa[k] > hi[k]) return false;
      continue;
    }
    double u = (lo[k] - pa[k]) / d, v = (hi[k] - pa[k]) / d;
    if (u > v) std::swap(u, v);
    *t0 = std::max(*t0, u);
    *t1 = std::min(*t1, v);
  }
  return *t0 <= *t1;
}

/** Whether the segment a..b (index space) meets the box [0, n-1]^3. */
bool segmentMeetsBox(const isct::Vec3 &a, const isct::Vec3 &b, const uint64_t dims[3]) {
  const double lo[3] = {0.0, 0.0, 0.0};
  const double hi[3] = {double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)};
  double t0, t1;
  return clipToBox(a, b, lo, hi, &t0, &t1);
}

/** Whether the clip planes and clip box of x keep every point of the
 *  segment a..b (index space) that lies inside the volume's box. The
 *  planes and a box kept inside keep convex regions, so its two ends
 *  decide; a box kept outside must not meet it. Points on a clip's
 *  boundary count as cut. */
bool keptWholeInBox(const isct::Vec3 &a, const isct::Vec3 &b, const uint64_t dims[3],
                    const isct::Mat4 &toWorld, const Extras &x) {
  const double lo[3] = {0.0, 0.0, 0.0};
  const double hi[3] = {double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)};
  double t0, t1;
  if (!clipToBox(a, b, lo, hi, &t0, &t1)) return true;  // nothing inside
  const auto at = [&](double t) {
    return isct::transformPoint(
        toWorld, isct::Vec3(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.z + t * (b.z - a.z)));
  };
  const isct::Vec3 p = at(t0), q = at(t1);
  for (size_t k = 0; k + 3 < x.planes.size(); k += 4) {
    const double *e = &x.planes[k];
    if (!(e[0] * p.x + e[1] * p.y + e[2] * p.z + e[3] > 0.0) ||
        !(e[0] * q.x + e[1] * q.y + e[2] * q.z + e[3] > 0.0))
      return false;
  }
  if (x.box.mode == ISC_CLIP_BOX_OFF) return true;
  isct::Mat4 toBox;
  if (!isct::invert(isct::Mat4::fromArray(x.box.box_to_world), &toBox)) return false;
  const isct::Vec3 bp = isct::transformPoint(toBox, p), bq = isct::transformPoint(toBox, q);
  if (x.box.mode == ISC_CLIP_BOX_OUTSIDE) {
    double u0, u1;
    return !clipToBox(bp, bq, x.box.lo, x.box.hi, &u0, &u1);
  }
  const auto inside = [&](const isct::Vec3 &v) {
    const double c[3] = {v.x, v.y, v.z};
    for (int k = 0; k < 3; ++k)
      if (!(c[k] > x.box.lo[k] && c[k] < x.box.hi[k])) return false;
    return true;
  };
  return inside(bp) && inside(bq);
}

/** The previous frame of a turntable, as the bounding surface saved it. */
struct PrevFrame {
  isc_camera cam{};
  Image im;                   // its image, from the same renderer
  std::vector<uint8_t> late;  // its late pixels against minmax
};

/** The surface at eye depth `depth` on pixel i of a frame under `cam`,
 *  projected into the previous frame under `prev`: false unless it lies
 *  between that camera's near and far planes and among its pixel centres
 *  (x0, y0 the upper-left of the four around it; prevDepth its eye depth
 *  there). */
bool projectIntoPrev(const isc_camera &cam, const isc_camera &prev, size_t i, float depth,
                     uint32_t w, uint32_t h, int *x0, int *y0, double *prevDepth) {
  if (!std::isfinite(depth)) return false;
  const double a = cam.projection[10], b = cam.projection[14], d = depth;
  const double ndcZ = isPerspective(cam) ? b / d - a : b - a * d;
  const isct::Vec3 ndc(2.0 * (double(i % w) + 0.5) / w - 1.0,
                       1.0 - 2.0 * (double(i / w) + 0.5) / h, ndcZ);
  const isct::Mat4 prevView = isct::Mat4::fromArray(prev.view);
  isct::Mat4 inv;
  if (!isct::invert(isct::Mat4::fromArray(cam.projection) * isct::Mat4::fromArray(cam.view),
                    &inv))
    return false;
  const isct::Vec3 p = isct::transformPoint(inv, ndc);
  const double pw[4] = {p.x, p.y, p.z, 1.0};
  double q[4];
  isct::mul4(isct::Mat4::fromArray(prev.projection) * prevView, pw, q);
  if (!(q[3] > 0.0) || !(std::fabs(q[2] / q[3]) < 1.0)) return false;  // near to far
  const double sx = (q[0] / q[3] + 1.0) * 0.5 * w - 0.5;
  const double sy = (1.0 - q[1] / q[3]) * 0.5 * h - 0.5;
  if (!(sx >= 0.0 && sy >= 0.0 && sx <= w - 1.0 && sy <= h - 1.0)) return false;
  *x0 = int(sx);
  *y0 = int(sy);
  *prevDepth = -isct::transformPoint(prevView, p).z;
  return true;
}

/** Pixel j of the four centres around (x0, y0), clamped to the frame. */
size_t aroundPixel(int x0, int y0, int k, uint32_t w, uint32_t h) {
  const int x = std::min(x0 + (k & 1), int(w) - 1), y = std::min(y0 + (k >> 1), int(h) - 1);
  return size_t(y) * w + size_t(x);
}

/** Pixel j's ray under `cam` from the near plane (a) to the far plane (b),
 *  in index space; false if the transform is singular. */
bool pixelSegment(const isc_volume_desc &vd, const isc_camera &cam, size_t j, uint32_t w,
                  uint32_t h, isct::Vec3 *a, isct::Vec3 *b) {
  isct::Mat4 inv;
  if (!isct::invert(isct::Mat4::fromArray(cam.projection) * isct::Mat4::fromArray(cam.view) *
                        indexToWorld(vd),
                    &inv))
    return false;
  const double cx = 2.0 * (double(j % w) + 0.5) / w - 1.0;
  const double cy = 1.0 - 2.0 * (double(j / w) + 0.5) / h;
  *a = isct::transformPoint(inv, isct::Vec3(cx, cy, -1.0));
  *b = isct::transformPoint(inv, isct::Vec3(cx, cy, 1.0));
  return true;
}

/** Whether a late pixel's surface (eye depth `depth` on pixel i under
 *  `cam`) is excused:
 *  - lost before: one of the four pixel centres around its projection
 *    into the previous frame was late there too, a loss that frame
 *    counted (or, unresolved, did not bound), saved as empty and carried
 *    over (reliability finding 45);
 *  - between passing rays: the four centres' rays met the box, showed
 *    nothing and ended behind it, and (with clipping) the clip kept each
 *    of them whole inside the box up to its depth, so they sampled beside
 *    it (a clip may keep a saved ray from sampling there: finding 56).
 *    Such a feature is thinner than that frame's pixels, which stepped
 *    over it, so the bounding surface may skip it (docs/bsurf.md): its
 *    loss is no gap in the rules. A pixel of at most a voxel does not
 *    rule it out: the trilinear field's solid can be thinner than a voxel
 *    along a ridge (finding 43). */
bool lateExcused(const isc_volume_desc &vd, const isc_camera &cam, const PrevFrame &prev,
                 const Extras &x, size_t i, float depth, uint32_t w, uint32_t h) {
  int x0, y0;
  double prevDepth;
  if (!projectIntoPrev(cam, prev.cam, i, depth, w, h, &x0, &y0, &prevDepth)) return false;
  for (int k = 0; k < 4; ++k)
    if (prev.late[aroundPixel(x0, y0, k, w, h)]) return true;
  const isct::Mat4 toWorld = indexToWorld(vd), prevView = isct::Mat4::fromArray(prev.cam.view);
  for (int k = 0; k < 4; ++k) {
    const size_t j = aroundPixel(x0, y0, k, w, h);
    if (prev.im.rgba[4 * j + 3] != 0 || !(prev.im.depth[j] > prevDepth)) return false;
    isct::Vec3 a, b;
    if (!pixelSegment(vd, prev.cam, j, w, h, &a, &b) || !segmentMeetsBox(a, b, vd.dims))
      return false;
    if (x.clipping()) {
      // The saved ray up to the surface's depth there (eye depth is affine
      // along it), in index space.
      const double u = atEyeDepth(prevView * toWorld, a, b, prevDepth);
      if (!std::isfinite(u)) return false;
      const isct::Vec3 p(a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.z + u * (b.z - a.z));
      if (!keptWholeInBox(a, p, vd.dims, toWorld, x)) return false;
    }
  }
  return true;
}

/** The reference's field of the fuzzed volume and every surface's
 *  isovalue in stored units (opacity 0 too: the library's levels count
 *  them), built on the first call that needs them; not ready when a voxel
 *  is not finite or an axis has one voxel. */
struct LazyField {
  std::unique_ptr<isct::ReferenceTracer> tracer;
  std::vector<double> isoStored;
  bool tried = false;

  bool ready(const FuzzVolume &fv, const std::vector<isc_isosurface> &surfaces) {
    if (!tried) {
      tried = true;
      const isc_volume_desc &d = fv.desc;
      isct::RefVolume rv;
      if (d.dims[0] >= 2 && d.dims[1] >= 2 && d.dims[2] >= 2 && refVolume(fv, &rv)) {
        for (const isc_isosurface &s : surfaces)
          isoStored.push_back((double(s.value) - d.rescale_intercept) / d.rescale_slope);
        tracer = std::make_unique<isct::ReferenceTracer>(std::move(rv));
      }
    }
    return tracer != nullptr;
  }
};

/** The level (how many of the stored isovalues it reaches, as the
 *  library's levelOf) of the field at index point q, or -1 where the
 *  field lies within 1e-5 (relative) of an isovalue, where the library's
 *  float samples and this double field may disagree. */
int levelAt(const isct::ReferenceTracer &tracer, const std::vector<double> &isoStored,
            const isct::Vec3 &q) {
  const double f = tracer.field(q);
  if (!std::isfinite(f)) return -1;
  int level = 0;
  for (const double iso : isoStored) {
    if (std::fabs(f - iso) <= 1e-5 * std::max({1.0, std::fabs(iso), std::fabs(f)})) return -1;
    level += f >= iso;
  }
  return level;
}

/** Whether a late pixel (minmax's surface at eye depth `depth` on pixel
 *  i, isbs's at `isbsDepth` behind it, or none) is the method's limit of a
 *  whole feature skipped (docs/bsurf.md, "A start inside a solid";
 *  findings 65 and 67):
 *  - the four saved rays around the surface's projection into the
 *    previous frame were inside the box at its depth there (entered
 *    before it, left after) and went on past it, hit or miss, so they
 *    sampled the space around it and stepped over what minmax found;
 *  - from minmax's crossing to where isbs's search ended (its crossing,
 *    or the ray's end for a miss) the ray's lattice comes back to the
 *    entry's level once and stays there, and the point before isbs's
 *    crossing (the first lattice point past it in sample mode, one either
 *    side of it in the others; a point just before it in exact mode), or
 *    the ray's end, is at the entry's level. So the space isbs skipped
 *    holds one whole feature (a sheet entered and left, or a dip inside
 *    a solid), which no comparison of levels tells, and nothing behind
 *    it that isbs passed. A start inside a solid the saved rays stepped
 *    over (an odd number of crossings, finding 54) is searched again from
 *    the entry, so a crossing from another level is not excused.
 *  Frames without clipping only (a clip moves the entries). */
bool wholeFeatureSkipped(const isc_volume_desc &vd, const isct::ReferenceTracer &tracer,
                         const std::vector<double> &isoStored, const isc_camera &cam,
                         const PrevFrame &prev, size_t i, float depth, float isbsDepth,
                         int mode, float step, uint32_t w, uint32_t h) {
  int x0, y0;
  double prevDepth;
  if (!(isbsDepth > depth)) return false;
  if (!projectIntoPrev(cam, prev.cam, i, depth, w, h, &x0, &y0, &prevDepth)) return false;
  const isct::Mat4 toWorld = indexToWorld(vd);
  const double lo[3] = {0.0, 0.0, 0.0};
  const double hi[3] = {double(vd.dims[0] - 1), double(vd.dims[1] - 1), double(vd.dims[2] - 1)};
  const isct::Mat4 prevToEye = isct::Mat4::fromArray(prev.cam.view) * toWorld;
  for (int k = 0; k < 4; ++k) {
    const size_t j = aroundPixel(x0, y0, k, w, h);
    if (!(prev.im.depth[j] > prevDepth)) return false;
    isct::Vec3 a, b;
    double u0, u1;
    if (!pixelSegment(vd, prev.cam, j, w, h, &a, &b) || !clipToBox(a, b, lo, hi, &u0, &u1))
      return false;
    // In the box at the surface's depth: entered before it, left after.
    if (!(-isct::transformPoint(prevToEye, a + (b - a) * u0).z <= prevDepth) ||
        !(-isct::transformPoint(prevToEye, a + (b - a) * u1).z >= prevDepth))
      return false;
  }
  isct::Vec3 a, b;
  double u0, u1;
  if (!pixelSegment(vd, cam, i, w, h, &a, &b) || !clipToBox(a, b, lo, hi, &u0, &u1))
    return false;
  const double len = isct::length(b - a);
  if (!(len > 0.0) || !std::isfinite(len)) return false;
  const isct::Vec3 dir = (b - a) * (1.0 / len), entry = a + (b - a) * u0;
  const int entryLevel = levelAt(tracer, isoStored, entry);
  if (entryLevel < 0) return false;
  const isct::Mat4 toEye = isct::Mat4::fromArray(cam.view) * toWorld;
  const double tEnd = (u1 - u0) * len;  // voxels from the entry, as the lattice counts
  const double tFound = (atEyeDepth(toEye, a, b, depth) - u0) * len;  // minmax's crossing
  // Where isbs's search ended: its crossing, or the ray's end for a miss.
  const double tStop =
      std::isfinite(isbsDepth) ? (atEyeDepth(toEye, a, b, isbsDepth) - u0) * len : tEnd;
  if (!std::isfinite(tFound) || !std::isfinite(tStop) || !(tStop > 0.0)) return false;
  // Between them the level comes back to the entry's once and stays
  // there: one whole feature, nothing behind it (a review showed a miss,
  // or a later hit, past a thick surface the saved rays hit excused
  // without this). On the lattice (exact mode: every 1/16 voxel or step).
  const double dt = mode == ISC_INTERSECT_EXACT ? std::min(double(step), 1.0 / 16) : step;
  bool back = false;
  for (double k = std::ceil(tFound / dt); k * dt < tStop - 0.5 * dt; k += 1.0) {
    const int level = levelAt(tracer, isoStored, entry + dir * (k * dt));
    if (level < 0) return false;
    if (level == entryLevel)
      back = true;
    else if (back)
      return false;
  }
  std::vector<double> before;  // where the level before isbs's crossing is taken
  if (!std::isfinite(isbsDepth)) {
    // A miss: the ray's end (in the sampled modes the lattice's last
    // sample is the exit itself) is at the entry's level.
    before.push_back(tEnd - 1e-3);
  } else {
    const double kf = tStop / step;
    const double kr = std::round(kf);
    if (mode == ISC_INTERSECT_EXACT) {
      before.push_back(tStop - 1e-3);
    } else if (mode == ISC_INTERSECT_SAMPLE) {
      if (!(std::fabs(kf - kr) < 1e-3)) return false;  // not on the lattice
      before.push_back((kr - 1.0) * step);
    } else {
      // Between two lattice points; near one, either may be the bracket's.
      before.push_back(std::floor(kf) * step);
      if (std::fabs(kf - kr) < 1e-3) before.push_back((kr - 1.0) * step);
    }
  }
  for (const double t : before)
    if (!(t >= 0.0) || levelAt(tracer, isoStored, entry + dir * t) != entryLevel) return false;
  return true;
}

/** Rays end at the host's geometry: no depth output lies behind it. */
void checkAgainstHost(const Image &im, const HostDepth &host, const isc_camera &cam,
                      uint32_t w, const char *what) {
  if (host.values.empty()) return;
  for (size_t i = 0; i < im.depth.size(); ++i) {
    const double e = hostEyeDepth(cam, host, i);
    if (!std::isfinite(e)) continue;
    if (!(im.depth[i] <= e + kHostDepthRel * std::fabs(e))) {
      std::fprintf(stderr, "%s: pixel (%d,%d): depth %.9g, host %.9g (mode %d, eye %.9g)\n",
                   what, int(i % w), int(i / w), double(im.depth[i]),
                   double(host.values[i]), host.mode, e);
      fail("a depth behind the host's depth:", what);
    }
  }
}

/** An isovalue in the volume's range: a stored value, an end, or any. */
float pickIsovalue(Data &in, double lo, double hi) {
  double v;
  switch (in.range(0, 3)) {
    case 0:
      v = std::round(in.unit(lo, hi));
      break;  // a stored value, often
    case 1:
      v = in.flag() ? lo : hi;
      break;
    default:
      v = in.unit(lo, hi);
      break;
  }
  // Rescaled ranges of float volumes may exceed float: clamp to finite.
  const double fmax = std::numeric_limits<float>::max();
  return float(std::max(-fmax, std::min(fmax, v)));
}

/** A world point of the volume's box at fractions u of its extent. */
void boxPoint(const isc_volume_desc &d, const double u[3], double p[3]) {
  double lo[3], hi[3];
  worldBox(d, lo, hi);
  for (int a = 0; a < 3; ++a) p[a] = lo[a] + u[a] * (hi[a] - lo[a]);
}

/** Surfaces, threshold, clipping, caps and host depth from the input;
 *  zeros give one opaque surface at iso and nothing else. */
Extras makeExtras(Data &in, const FuzzVolume &fv, const isc_camera &cam, float iso,
                  double lo, double hi, int mode, uint32_t w, uint32_t h) {
  Extras x;
  isc_clip_box_init(&x.box);
  const isc_volume_desc &d = fv.desc;
  auto alpha = [&] {
    switch (in.range(0, 3)) {
      case 1:
        return 0.0f;  // crossed, never shown
      case 2:  // at least 0.05: shown surfaces never have alpha 0 (bsurfLatePixels)
        return float(in.unit(0.05, 1));
      default:
        return 1.0f;
    }
  };
  auto stored = [&](float v) { return (double(v) - d.rescale_intercept) / d.rescale_slope; };
  const int more = int(in.range(0, kMaxSurfaces - 1));
  x.surfaces.push_back({iso, {kColors[0][0], kColors[0][1], kColors[0][2], alpha()}});
  for (int k = 1; k <= more; ++k) {
    float v = pickIsovalue(in, lo, hi);
    // As for the first (below): clear of stored values.
    if (mode == ISC_INTERSECT_EXACT)
      v = awayFromStoredValues(fv, v);
    const float a = alpha();
    // Distinct values, also once rounded to stored floats: equal ones are
    // one surface, which capi_sequence covers; here the reference needs
    // each surface to be there.
    bool distinct = true;
    for (const isc_isosurface &s : x.surfaces)
      distinct = distinct && !(std::fabs(stored(v) - stored(s.value)) <=
                               1e-4 * std::max(1.0, std::fabs(stored(s.value))));
    if (distinct)
      x.surfaces.push_back({v, {kColors[k][0], kColors[k][1], kColors[k][2], a}});
  }
  // Given unsorted: the renderer sorts them.
  std::rotate(x.surfaces.begin(),
              x.surfaces.begin() + in.range(0, int64_t(x.surfaces.size()) - 1),
              x.surfaces.end());
  switch (in.range(0, 3)) {
    case 1:
      x.threshold = 0.0f;  // the first visible surface only
      break;
    case 2:
      x.threshold = 1.0f;
      break;
    case 3:
      x.threshold = float(in.unit(0, 1));
      break;
  }
  const int planes = int(in.range(0, 3));
  for (int i = 0; i < planes; ++i) {
    double n[3] = {in.unit(-1, 1), in.unit(-1, 1), in.unit(-1, 1)};
    if (in.range(0, 3) == 0) {  // along an axis: rays parallel to it
      const int64_t a = in.range(0, 2);
      n[0] = n[1] = n[2] = 0.0;
      n[a] = in.flag() ? 1.0 : -1.0;
    }
    if (!(std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]) > 1e-3)) n[0] = 1.0;
    const double u[3] = {in.unit(-0.1, 1.1), in.unit(-0.1, 1.1), in.unit(-0.1, 1.1)};
    double p[3];
    boxPoint(d, u, p);
    x.planes.insert(x.planes.end(),
                    {n[0], n[1], n[2], -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2])});
  }
  x.box.mode = int32_t(in.range(0, 2));
  if (x.box.mode != ISC_CLIP_BOX_OFF) {
    double wlo[3], whi[3], radius = 0.0;
    worldBox(d, wlo, whi);
    for (int a = 0; a < 3; ++a) radius = std::max(radius, 0.5 * (whi[a] - wlo[a]));
    const double u[3] = {in.unit(0, 1), in.unit(0, 1), in.unit(0, 1)};
    double c[3];
    boxPoint(d, u, c);
    for (int a = 0; a < 3; ++a) {
      x.box.hi[a] = std::max(1e-3, radius * in.unit(0.05, 1.0));
      x.box.lo[a] = -x.box.hi[a];
    }
    // box_to_world = translate(c) * rotate(axis, angle); aligned with the
    // world axes half of the time (faces along the rays of axis views).
    double axis[3] = {in.unit(-1, 1), in.unit(-1, 1), in.unit(-1, 1)};
    const double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    const double angle = in.flag() && len > 1e-3 ? in.unit(-M_PI, M_PI) : 0.0;
    if (len > 1e-3)
      for (double &v : axis) v /= len;
    const double co = std::cos(angle), si = std::sin(angle), t = 1 - co;
    const double r[3][3] = {
        {t * axis[0] * axis[0] + co, t * axis[0] * axis[1] - si * axis[2],
         t * axis[0] * axis[2] + si * axis[1]},
        {t * axis[0] * axis[1] + si * axis[2], t * axis[1] * axis[1] + co,
         t * axis[1] * axis[2] - si * axis[0]},
        {t * axis[0] * axis[2] - si * axis[1], t * axis[1] * axis[2] + si * axis[0],
         t * axis[2] * axis[2] + co}};
    for (int col = 0; col < 3; ++col)
      for (int row = 0; row < 3; ++row)
        x.box.box_to_world[4 * col + row] = angle == 0.0 ? double(col == row) : r[row][col];
    for (int row = 0; row < 3; ++row) x.box.box_to_world[12 + row] = c[row];
  }
  if (in.range(0, 3) == 1) x.cap = 0;
  if (in.range(0, 3) == 1) {
    const double span = std::min(1e30, hi - lo);
    x.capLevel = float(std::max(-1e30, std::min(1e30, in.unit(lo, hi))));
    x.capWidth = float(in.unit(0, span));
  }
  const int host = int(in.range(0, 3));
  if (host != 0) {
    x.host.mode = host == 2 ? ISC_DEPTH_WINDOW_Z : ISC_DEPTH_EYE;
    double zn = 0.0, zf = 1.0;
    if (x.host.mode == ISC_DEPTH_EYE) nearFar(cam, &zn, &zf);
    const double a = in.unit(-0.2, 1.2), bx = in.unit(-1, 1), by = in.unit(-1, 1);
    const int holes = int(in.range(0, 64));
    const uint32_t seed = in.u32();
    x.host.values.resize(size_t(w) * h);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t xx = 0; xx < w; ++xx) {
        const uint32_t hash = (xx * 73856093u) ^ (y * 19349663u) ^ seed;
        double f = a + bx * xx / w + by * y / h;
        if (host == 3) f += ((hash >> 8) & 255) / 255.0 - 0.5;  // noise
        f = std::max(0.0, std::min(1.0, f));
        float v = float(zn + (zf - zn) * f);
        if (int(hash & 255) < holes) v = NAN;  // no geometry there
        else if ((hash & 255) == 255 && x.host.mode == ISC_DEPTH_EYE) v = HUGE_VALF;
        x.host.values[size_t(y) * w + xx] = v;
      }
  }
  return x;
}

/** ISC_FUZZ_VERBOSE=1: the case in words, to turn a finding into a test. */
void describe(const FuzzVolume &fv, uint32_t w, uint32_t h, const Orbit &o,
              const Extras &x, int mode, float step, int secant, int node,
              float beta) {
  const isc_volume_desc &d = fv.desc;
  std::fprintf(stderr,
               "traverse_diff: type %d dims %llu %llu %llu strides %lld %lld "
               "%lld flags 0x%x "
               "rescale %.9g %.9g\n",
               int(d.type), (unsigned long long)d.dims[0],
               (unsigned long long)d.dims[1], (unsigned long long)d.dims[2],
               (long long)d.strides[0], (long long)d.strides[1],
               (long long)d.strides[2], d.flags, d.rescale_slope,
               d.rescale_intercept);
  if (d.flags & ISC_VOLUME_MATRIX) {
    std::fprintf(stderr, "  matrix");
    for (double m : d.index_to_world) std::fprintf(stderr, " %.9g", m);
    std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "  spacing %.9g %.9g %.9g origin %.9g %.9g %.9g\n",
                 d.spacing[0], d.spacing[1], d.spacing[2], d.origin[0],
                 d.origin[1], d.origin[2]);
  }
  std::fprintf(stderr, "  voxels:");
  for (uint64_t k = 0; k < d.dims[2]; ++k)
    for (uint64_t j = 0; j < d.dims[1]; ++j)
      for (uint64_t i = 0; i < d.dims[0]; ++i)
        std::fprintf(stderr, " %.9g", storedVoxel(fv, i, j, k));
  std::fprintf(
      stderr,
      "\n  viewport %ux%u orbit az %.9g el %.9g dist %.9g fovy %.9g ortho %d "
      "near %.9g "
      "far %.9g\n  mode %d step %.9g secant %d node %d beta %.9g\n",
      w, h, o.azimuth, o.elevation, o.distance, o.fovy, int(o.ortho),
      o.nearFactor, o.farFactor, mode, double(step), secant, node,
      double(beta));
  for (const isc_isosurface &s : x.surfaces)
    std::fprintf(stderr, "  iso %.9g opacity %.9g\n", double(s.value), double(s.rgba[3]));
  std::fprintf(stderr, "  opacity threshold %.9g cap %d level %.9g width %.9g\n",
               double(x.threshold), x.cap, double(x.capLevel), double(x.capWidth));
  for (size_t i = 0; i < x.planes.size(); i += 4)
    std::fprintf(stderr, "  clip plane %.17g %.17g %.17g %.17g\n", x.planes[i],
                 x.planes[i + 1], x.planes[i + 2], x.planes[i + 3]);
  if (x.box.mode != ISC_CLIP_BOX_OFF) {
    std::fprintf(stderr, "  clip box mode %d lo %.17g %.17g %.17g hi %.17g %.17g %.17g\n  box_to_world",
                 x.box.mode, x.box.lo[0], x.box.lo[1], x.box.lo[2], x.box.hi[0],
                 x.box.hi[1], x.box.hi[2]);
    for (double m : x.box.box_to_world) std::fprintf(stderr, " %.17g", m);
    std::fprintf(stderr, "\n");
  }
  if (!x.host.values.empty()) {
    std::fprintf(stderr, "  host depth (mode %d, rows top-down):", x.host.mode);
    for (float v : x.host.values) std::fprintf(stderr, " %.9g", double(v));
    std::fprintf(stderr, "\n");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  Data in(data, size);
  FuzzVolume fv;
  makeVolume(in, false, &fv);
  isc_volume *vol = isc_volume_create(&fv.desc);
  if (!vol) fail("a valid volume was refused:", isc_last_error_message());
  const uint32_t w = uint32_t(in.range(1, 32)), h = uint32_t(in.range(1, 32));
  Orbit orbit = makeOrbit(in);
  isc_camera cam;
  if (!orbitCamera(fv.desc, orbit, double(w) / h, &cam)) {
    isc_volume_destroy(vol);
    return 0;
  }
  double lo, hi;
  isc_volume_value_range(vol, &lo, &hi);
  float iso = pickIsovalue(in, lo, hi);
  const int mode = int(in.range(0, 3));
  // An isovalue on a stored value (a plateau at it) is ill-posed for the
  // reference check: the field there touches it, and the lerps' rounding
  // decides inside from outside, so exact mode moves it clear. Isovalues
  // within float rounding of a stored value stay: the library carries
  // them in double into exact mode (fuzz/crashes/README.md,
  // "exact-touch-at-isovalue-rescaled").
  if (mode == ISC_INTERSECT_EXACT) iso = awayFromStoredValues(fv, iso);
  float step = float(in.range(0, 3) ? in.unit(0.25, 2) : in.unit(1.0 / 64, 16));
  if (step < 0.25f && w * h > 144)
    step = 0.25f;  // tiny steps on small viewports only
  const int secant = int(in.range(1, 16));
  const int node = int(in.range(2, 16));
  const float beta = in.flag() ? 0.0f : float(in.unit(0.5, 8));
  double dAz = in.unit(-4, 4), dEl = in.unit(-2, 2);
  const Extras x = makeExtras(in, fv, cam, iso, lo, hi, mode, w, h);
  // Read last, so that older inputs keep their meaning: turns of up to
  // half a revolution between frames with the angle limit lifted, so that
  // the bounding surface meets space and faces the previous frame did not
  // see (docs/bsurf.md, "Where each ray starts").
  const bool largeTurns = in.flag();
  if (largeTurns) {
    dAz = in.unit(-180, 180);
    dEl = in.unit(-90, 90);
  }

  if (std::getenv("ISC_FUZZ_VERBOSE")) {
    describe(fv, w, h, orbit, x, mode, step, secant, node, beta);
    std::fprintf(stderr, "  turntable az %+.9g el %+.9g per frame%s\n", dAz, dEl,
                 largeTurns ? ", angle limit 180" : "");
  }
  isc_renderer *r = isc_renderer_create(w, h);
  ISC_FUZZ_CHECK(r, "renderer");
  applyExtras(r, x);
  ISC_FUZZ_CHECK(isc_renderer_set_camera(r, &cam) == ISC_OK, "camera");

  // 1. minmax == brute.
  setCommon(r, ISC_METHOD_MINMAX, mode, step, secant, node, beta);
  const Image minmax = render(r, vol, w, h, x.host);
  checkAgainstHost(minmax, x.host, cam, w, "minmax");
  setCommon(r, ISC_METHOD_BRUTE, mode, step, secant, node, beta);
  const Image brute = render(r, vol, w, h, x.host);
  checkAgainstHost(brute, x.host, cam, w, "brute");
  int first;
  // Float volumes whose voxel differences overflow a float (range of 1e38
  // or more, infinities): a sample's lerp a + f (b - a) can be infinite
  // outside its corners' range, so range-based skipping and bounds and the
  // sampled field disagree, differently in Debug and Release builds.
  // Skipping and the accelerated methods are not compared there
  // (docs/reliability.md); the other checks still run. The differences
  // are those of stored values (a rescale slope below 1 hides them).
  const bool overflowingRange =
      !(std::fabs(hi - lo) / fv.desc.rescale_slope < 1e38);
  if (!overflowingRange && differingPixels(minmax, brute, &first) != 0) {
    reportDiff("minmax vs brute", minmax, brute, first, w);
    fail("minmax and brute differ");
  }

  // 3. exact vs the reference.
  if (mode == ISC_INTERSECT_EXACT && !x.clipping() && x.host.values.empty())
    exactAgainstReference(fv, cam, x.surfaces, minmax, w, h);

  // 2. accelerated methods on a turntable, when this build has them (not
  // on overflowing ranges, above).
  const int methods[] = {ISC_METHOD_PARC, ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL};
  isc_renderer *rb = isc_renderer_create(w, h);
  ISC_FUZZ_CHECK(rb, "renderer");
  applyExtras(rb, x);
  setCommon(rb, ISC_METHOD_BRUTE, mode, step, secant, node, beta);
  for (int method : methods) {
    if (overflowingRange) break;
    isc_renderer *acc = isc_renderer_create(w, h);
    ISC_FUZZ_CHECK(acc, "renderer");
    const isc_status st = isc_renderer_set_int(acc, ISC_PARAM_METHOD, method);
    if (st == ISC_ERROR_UNSUPPORTED) {
      isc_renderer_destroy(acc);
      continue;
    }
    ISC_FUZZ_CHECK(st == ISC_OK, "set method");
    setCommon(acc, method, mode, step, secant, node, beta);
    // The bounding surface in clipped and near-cut views too (isbs-full
    // renders those as minmax frames by default).
    ISC_FUZZ_CHECK(isc_renderer_set_int(acc, ISC_PARAM_BSURF_CUT_VIEWS, 1) == ISC_OK, "cut views");
    setCommon(r, ISC_METHOD_MINMAX, mode, step, secant, node, beta);
    if (largeTurns)
      ISC_FUZZ_CHECK(isc_renderer_set_float(acc, ISC_PARAM_BSURF_MAX_ANGLE, 180.0f) == ISC_OK,
                     "max angle");
    applyExtras(acc, x);
    Orbit o = orbit;
    PrevFrame prev;
    std::vector<uint8_t> late;
    LazyField field;
    for (int frame = 0; frame < 4; ++frame) {
      isc_camera c;
      if (!orbitCamera(fv.desc, o, double(w) / h, &c)) break;
      ISC_FUZZ_CHECK(isc_renderer_set_camera(acc, &c) == ISC_OK, "camera");
      ISC_FUZZ_CHECK(isc_renderer_set_camera(r, &c) == ISC_OK, "camera");
      const Image a = render(acc, vol, w, h, x.host), b = render(r, vol, w, h, x.host);
      // 1 again at the turntable's later cameras, once (the first method's
      // pass): finding 46 showed minmax and brute apart only there.
      if (method == methods[0] && frame > 0) {
        ISC_FUZZ_CHECK(isc_renderer_set_camera(rb, &c) == ISC_OK, "camera");
        const Image bb = render(rb, vol, w, h, x.host);
        if (differingPixels(b, bb, &first) != 0) {
          reportDiff("minmax vs brute, turntable", b, bb, first, w);
          fail("minmax and brute differ on a turntable frame");
        }
      }
      char name[48];
      std::snprintf(name, sizeof name, "method %d, turntable frame %d", method, frame);
      checkAgainstHost(a, x.host, c, w, name);
      checkAgainstHost(b, x.host, c, w, "minmax, turntable");
      if (method != ISC_METHOD_PARC) {
        int violation;
        const int lateCount = bsurfLatePixels(a, b, &violation, &first, &late, [&](size_t i) {
          if (frame == 0) return false;
          if (lateExcused(fv.desc, c, prev, x, i, b.depth[i], w, h)) return true;
          if (x.clipping() || !field.ready(fv, x.surfaces)) return false;
          return wholeFeatureSkipped(fv.desc, *field.tracer, field.isoStored, c, prev, i,
                                     b.depth[i], a.depth[i], mode, step, w, h);
        });
        if (violation >= 0) {
          char what[96];
          std::snprintf(what, sizeof what,
                        "method %d vs minmax, turntable frame %d", method, frame);
          reportDiff(what, a, b, violation, w);
          fail("the bounding surface shows a surface nearer than minmax's, one "
               "minmax lacks, or an empty pixel minmax shows otherwise:", what);
        }
        // Only a frame that resolves the voxels bounds the late pixels: a
        // feature between the previous frame's rays or samples is unseen.
        const bool resolved =
            step <= 1.0f && pixelFootprintVoxels(fv.desc, c, w, h) <= 1.0;
        // At most kBsurfLatePixels, whatever the frame's size: each larger
        // loss found in a resolved frame was a gap in the rules
        // (docs/reliability.md, findings 40 to 42); lateExcused keeps out
        // of the count the features the saved frame stepped over between
        // rays that all passed them (finding 43) and losses carried over
        // from the frame before (finding 45).
        if (resolved && lateCount > kBsurfLatePixels) {
          char what[96];
          std::snprintf(what, sizeof what,
                        "method %d vs minmax, turntable frame %d (%d pixels)",
                        method, frame, lateCount);
          reportDiff(what, a, b, first, w);
          fail("the bounding surface skipped too many surfaces:", what);
        }
      } else if (const int n = differingPixels(a, b, &first); n > kAccelMismatchPixels) {
        char what[96];
        std::snprintf(what, sizeof what,
                      "method %d vs minmax, turntable frame %d (%d pixels)",
                      method, frame, n);
        reportDiff(what, a, b, first, w);
        fail("an accelerated method differs from minmax:", what);
      }
      prev.cam = c;
      prev.im = a;
      prev.late.swap(late);
      o.azimuth += dAz;
      o.elevation = std::max(-89.0, std::min(89.0, o.elevation + dEl));
    }
    isc_renderer_destroy(acc);
  }

  isc_renderer_destroy(rb);
  isc_renderer_destroy(r);
  isc_volume_destroy(vol);
  return 0;
}
