/// \file frame.h
/// \brief One frame's per-pixel work: the ray of a pixel, its visible
/// segments (clip planes and box), the host's depth, the polygon pass's
/// narrowing, the traversal of each segment with front-to-back compositing
/// of every surface it crosses (and caps where it enters the solid at a
/// clip), and the pixel's outputs. Used by renderer.cpp for tiles and for
/// isc_renderer_pick.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <glm/glm.hpp>

#include "accel/parc.h"
#include "common/scaled_vec.h"
#include "bsurf/box_contour.h"
#include "bsurf/bsurf.h"
#include "bsurf/poly_pass.h"
#include "render/renderer.h"
#include "shade/shade.h"
#include "trace/traverse.h"

namespace isc {

/// What the polygon pass hands to the ray setup, and where a bounding-
/// surface frame saves its depth for the next one.
struct Renderer::PolyFrame {
  const SurfaceStart* start = nullptr;  // isbs: start rays at the surface
  const SurfaceStart* parc = nullptr;   // parc: nearest faces (and far)
  const float* parcFar[PolyPass::kMaxParts] = {};
  double parcPad = 0.0;  // voxels added on both sides of [near, far]
  const ParcCells* parcCells = nullptr;
  const IsoRanges* parcIsos = nullptr;
  float* saveZ = nullptr;  // isbs: this frame's depth, for the next
  uint8_t* saveKind = nullptr;
  // isbs with clipping or a near plane cutting the box: entry levels and
  // the window z of each entry (markLevelWalls).
  uint16_t* saveLevel = nullptr;
  float* saveEntryZ = nullptr;
  float* saveHoleZ = nullptr;  // SavedFrame::holeZ
  // The saved z of a miss: the window z of the camera's far plane where
  // it cuts the box, else 1 (the fitted range's end).
  float missZ = 1.0f;
  // isbs: a miss entering through a marked contour cell is saved as a hit
  // at its entry (docs/bsurf.md, "Contours on the box").
  const BoxContour* saveContour = nullptr;
  glm::dmat4 fitted{1.0};
};

/// The first visible thing along a pixel's ray (isc_renderer_pick).
struct PixelRecord {
  bool hit = false;
  double t = 0.0;     // index-space t along the pixel's ray
  int surface = -1;   // sorted surface index
  int capFace = -1;   // -1, a clip plane 0..5, or 6 + 2 axis + side (box)
  glm::dvec3 o{0.0}, d{0.0};  // the ray
};

/// A ray's visible part: up to two segments of its box range (a clip box
/// kept outside cuts one out of it), each a Ray with its own lattice
/// anchored at its start. capFace[i] names the clip face segment i starts
/// at (-1: the box or the near plane, where no cap is drawn).
struct Segments {
  int n = 0;
  Ray seg[2];
  int capFace[2] = {-1, -1};
  bool live[2] = {true, true};  // false: narrowed to nothing
};

/// The tiles threads take in turn: 256 x 4 pixels (whole rows at 256^2).
/// Two threads take neighbouring tiles, so every cache line a tile edge
/// shares is written by both at once: 16 x 16 tiles shared the one-byte
/// kinds a saving frame writes (16 pixels a quarter of a line), 64 x 4
/// tiles still shared the lines their rows start and end in (malloc
/// aligns to 16 bytes; the saved frame's buffers are LineVectors now), and
/// the caller's images. Frame by frame (tests/bench/ab_frames.py, 2
/// threads) against 64 x 4, on a slow stretch of the host: isbs-full bone
/// 0.90 and 0.91, skin 0.963 and 0.965, bone at 512^2 0.924, min-max skin
/// 0.978 and bone 0.989 (128 x 4: 0.940 bone, 0.980 skin; 256 x 2: 0.953,
/// 0.967; 256 x 8: 0.942, 0.972). On a fast stretch an hour later, 1.00:
/// the shared lines cost most when the host is busy.
constexpr int kFrameTileX = 256, kFrameTileY = 4;

/// Everything a tile task needs, for voxel type T read through Smp
/// (Sampler<T>, or a bricked sampler from trace/bricked_sampler.h).
template <class T, class Smp = Sampler<T>>
struct FrameT {
  Smp sampler;
  LevelStack<T> levels;
  const LevelStack<T>* levelsOrNull;
  // With the map: the box outside which the field holds no isovalue
  // (activeBounds); searches are cut to it. activeNone: no crossing at all.
  bool activeClip = false, activeNone = false;
  double activeLo[3], activeHi[3];
  TraceParams params;
  int dims[3];
  // Homogeneous index-space points of the near and far plane at window
  // (x, y) are base + x*dx + y*dy (before the divide).
  glm::dvec4 nearBase, nearDx, nearDy, farBase, farDx, farDy;
  glm::dmat4 indexToEye, indexToClip, clipToIndex;
  double viewW = 1.0;  // eye depth's divisor (eyeDepthDivisor)
  glm::dmat4 projection, invProjection;
  // Index-space gradients and directions to world directions, each scaled
  // to a largest entry of 1 (shading wants directions only): double, as
  // valid spacings reach past float's range (1e-100, or 1e-200 beside 1e100).
  glm::dmat3 gradToWorld;
  glm::dmat3 indexDirToWorld;
  // Sorted surfaces: colour and opacity.
  glm::vec3 color[kMaxIsovalues];
  float alpha[kMaxIsovalues];
  float opacityThreshold;
  glm::vec4 background;
  uint8_t backgroundBytes[4];
  float noDepth;  // +inf (eye depth) or 1 (window z)
  Material material;
  // Clipping in index space: kept where dot(plane, (p, 1)) >= 0, and the
  // box [boxLo, boxHi] in the coordinates indexToBox maps to.
  int planeCount = 0;
  glm::dvec4 planes[ISC_MAX_CLIP_PLANES];
  isc_clip_box_mode boxMode = ISC_CLIP_BOX_OFF;
  glm::dmat4 indexToBox{1.0};
  glm::dvec3 boxLo{0.0}, boxHi{0.0};
  bool clipping = false;
  bool cap = true;
  float capLo = 0.0f, capInvWidth = 0.0f;  // grey = (v - capLo) * capInvWidth
  // Host depth (rows in output order), or null.
  const float* host = nullptr;
  size_t hostPitch = 0;
  bool hostEye = false;
  int width, height;
  uint8_t* rgba;
  size_t rgbaPitch;
  float* depth;
  size_t depthPitch;
  bool depthEye;
  bool bottomUp;
  int tilesX, tileCount;
  const int* spans;  // per window row y: pixels [spans[2y], spans[2y+1]) may
                     // see the box (screenSpans)
  const int* activeSpans;  // the same for the active box, within spans; the
                           // rays of the pixels between cross nothing
  const int* innerSpans;   // null, or per row the pixels whose rays surely
                           // meet the box
  std::atomic<int> nextTile{0};
  ThreadStats* stats;
  const Renderer::PolyFrame* poly;

  explicit FrameT(const Volume& v) : sampler(v) {}
};

/// The ray of window pixel (x, y) in index space, clipped to the box and to
/// near..far; false if it misses the box.
template <class T, class Smp>
bool setupRay(const FrameT<T, Smp>& f, int x, int y, Ray& ray) noexcept {
  const double wx = x + 0.5, wy = y + 0.5;
  const glm::dvec4 hn = f.nearBase + wx * f.nearDx + wy * f.nearDy;
  const glm::dvec4 hf = f.farBase + wx * f.farDx + wy * f.farDy;
  const glm::dvec3 pn = glm::dvec3(hn) * (1.0 / hn.w);
  glm::dvec3 dir = glm::dvec3(hf) * (1.0 / hf.w) - pn;
  const double len = std::sqrt(glm::dot(dir, dir));
  if (!(len > 0.0) || !std::isfinite(len)) return false;
  dir *= 1.0 / len;
  for (int a = 0; a < 3; ++a) {
    ray.o[a] = pn[a];
    ray.d[a] = dir[a];
  }
  if (!clipToBox(ray, f.dims, 0.0, len)) return false;
  // The origin moves to the box entry (t = 0 there): a near plane far from
  // the volume (1e17 voxels under some raw projections) leaves o + t d no
  // precision at the volume, and every method, pick and mode then reads
  // the same well-conditioned points.
  const double t0 = ray.tEnter;
  for (int a = 0; a < 3; ++a) ray.o[a] += t0 * ray.d[a];
  ray.tEnter = ray.tStart = 0.0;
  ray.tExit = ray.tStop = ray.tExit - t0;
  return true;
}

/// Cuts ray's search [tStart, tStop] to the frame's active box (nothing
/// outside it can be crossed); false if nothing is left to search. A search
/// from a bounding surface is left as it is: it starts near a crossing, and
/// the cut would cost more than it saves (isbs-full skin: 1.9% more
/// instructions).
template <class T, class Smp>
inline bool clipToActive(const FrameT<T, Smp>& f, Ray& ray) noexcept {
  if (!f.activeClip || ray.nearSurface) return true;
  double t0, t1;
  if (f.activeNone ||
      !slabSpan(ray, f.activeLo, f.activeHi, ray.tStart, ray.tStop, t0, t1))
    return false;
  ray.tStart = t0;
  ray.tStop = t1;
  return t0 < t1;
}

/// Cuts [ray.tEnter, ray.tExit] to what the clip planes and box keep.
template <class T, class Smp>
void clipSegments(const FrameT<T, Smp>& f, const Ray& ray, Segments& out) noexcept {
  out.n = 0;
  double t0 = ray.tEnter, t1 = ray.tExit;
  int face0 = -1;
  const glm::dvec4 o(ray.o[0], ray.o[1], ray.o[2], 1.0);
  const glm::dvec4 d(ray.d[0], ray.d[1], ray.d[2], 0.0);
  for (int i = 0; i < f.planeCount; ++i) {
    const double a = glm::dot(f.planes[i], o), b = glm::dot(f.planes[i], d);
    if (b == 0.0) {
      if (!(a >= 0.0)) return;  // parallel and outside
      continue;
    }
    const double tc = -a / b;
    if (b > 0.0) {
      if (tc > t0) {
        t0 = tc;
        face0 = i;
      }
    } else if (tc < t1) {
      t1 = tc;
    }
  }
  if (!(t0 < t1)) return;
  auto push = [&](double a, double b, int face) {
    if (!(a < b)) return;
    Ray& s = out.seg[out.n];
    s = ray;
    s.tEnter = s.tStart = a;
    s.tExit = s.tStop = b;
    out.live[out.n] = true;
    out.capFace[out.n++] = face;
  };
  if (f.boxMode == ISC_CLIP_BOX_OFF) {
    push(t0, t1, face0);
    return;
  }
  // The box's slabs along the ray, in box coordinates.
  const glm::dvec4 ob = f.indexToBox * o, db = f.indexToBox * d;
  double b0 = -HUGE_VAL, b1 = HUGE_VAL;
  int entryFace = -1;
  bool missed = false;
  for (int a = 0; a < 3; ++a) {
    if (db[a] == 0.0) {
      if (ob[a] < f.boxLo[a] || ob[a] > f.boxHi[a]) missed = true;
      continue;
    }
    const double inv = 1.0 / db[a];
    double ta = (f.boxLo[a] - ob[a]) * inv, tb = (f.boxHi[a] - ob[a]) * inv;
    int side = 0;
    if (ta > tb) {
      std::swap(ta, tb);
      side = 1;  // enters through the hi face
    }
    if (ta > b0) {
      b0 = ta;
      entryFace = 6 + 2 * a + side;
    }
    b1 = std::min(b1, tb);
  }
  missed = missed || !(b0 < b1);
  if (f.boxMode == ISC_CLIP_BOX_INSIDE) {
    if (missed) return;
    if (b0 > t0) push(b0, std::min(t1, b1), entryFace);
    else push(t0, std::min(t1, b1), face0);
    return;
  }
  // Kept outside the box: what lies before it and after it.
  if (missed || b1 <= t0 || b0 >= t1) {
    push(t0, t1, face0);
    return;
  }
  push(t0, b0, face0);
  // The exit face of the box, for a cap: the slab that ends at b1.
  int exitFace = -1;
  for (int a = 0; a < 3 && exitFace < 0; ++a) {
    if (db[a] == 0.0) continue;
    const double inv = 1.0 / db[a];
    const double ta = (f.boxLo[a] - ob[a]) * inv, tb = (f.boxHi[a] - ob[a]) * inv;
    if (std::max(ta, tb) == b1) exitFace = 6 + 2 * a + (ta > tb ? 0 : 1);
  }
  push(b1, t1, exitFace);
}

/// The host's depth at pixel (x, y) as NDC z under this frame's camera;
/// NaN where it has none.
template <class T, class Smp>
double hostNdcZ(const FrameT<T, Smp>& f, int x, int y) noexcept {
  const size_t row = size_t(f.bottomUp ? y : f.height - 1 - y);
  const float v = reinterpret_cast<const float*>(
      reinterpret_cast<const uint8_t*>(f.host) + row * f.hostPitch)[x];
  if (!(v == v)) return std::numeric_limits<double>::quiet_NaN();
  if (!f.hostEye) return 2.0 * double(v) - 1.0;
  if (std::isinf(v)) return v > 0.0f ? HUGE_VAL : -HUGE_VAL;
  // The eye-space point of the pixel's ray at depth v, projected.
  const double nx = (x + 0.5) * 2.0 / f.width - 1.0;
  const double ny = (y + 0.5) * 2.0 / f.height - 1.0;
  const glm::dvec4 en = f.invProjection * glm::dvec4(nx, ny, -1.0, 1.0);
  const glm::dvec4 ef = f.invProjection * glm::dvec4(nx, ny, 1.0, 1.0);
  const glm::dvec3 pn = glm::dvec3(en) / en.w, pf = glm::dvec3(ef) / ef.w;
  const double s = (-double(v) - pn.z) / (pf.z - pn.z);
  const glm::dvec4 c = f.projection * glm::dvec4(pn + s * (pf - pn), 1.0);
  // Geometry at or behind a perspective eye hides nothing: none. A
  // positive depth whose projected w rounds to 0 or below (1e-40) lies
  // before the near plane: it hides everything.
  if (!(c.w > 0.0)) return v > 0.0f ? -HUGE_VAL : std::numeric_limits<double>::quiet_NaN();
  return c.z / c.w;
}

/// The t along ray at NDC depth nz of pixel (x, y): +inf past the far
/// plane or without host geometry, -inf before the near plane.
template <class T, class Smp>
double hostT(const FrameT<T, Smp>& f, int x, int y, double nz, const Ray& ray) noexcept {
  if (!(nz == nz) || nz >= 1.0) return HUGE_VAL;
  if (nz <= -1.0) return -HUGE_VAL;
  const double nx = (x + 0.5) * 2.0 / f.width - 1.0;
  const double ny = (y + 0.5) * 2.0 / f.height - 1.0;
  const glm::dvec4 h = f.clipToIndex * glm::dvec4(nx, ny, nz, 1.0);
  const glm::dvec3 p = glm::dvec3(h) / h.w;
  const double t = (p.x - ray.o[0]) * ray.d[0] + (p.y - ray.o[1]) * ray.d[1] +
                   (p.z - ray.o[2]) * ray.d[2];
  return t == t ? t : HUGE_VAL;
}

/// The host's depth at NDC z nz in the output's convention.
template <class T, class Smp>
float hostOutputDepth(const FrameT<T, Smp>& f, int x, int y, double nz) noexcept {
  if (!f.depthEye) return float(std::min(1.0, std::max(0.0, 0.5 * nz + 0.5)));
  if (!(nz < 1.0)) return std::numeric_limits<float>::infinity();
  const double nx = (x + 0.5) * 2.0 / f.width - 1.0;
  const double ny = (y + 0.5) * 2.0 / f.height - 1.0;
  const glm::dvec4 e = f.invProjection * glm::dvec4(nx, ny, std::max(nz, -1.0), 1.0);
  // A projection may send the point to infinity (e.w = 0, either sign):
  // as far as it goes.
  // A finite depth past float's range is the largest float, as for
  // surfaces.
  const double d = -e.z / e.w;
  if (!std::isfinite(d)) return std::numeric_limits<float>::infinity();
  const double big = std::numeric_limits<float>::max();
  return float(std::max(-big, std::min(big, d)));
}

/// Front-to-back compositing of one pixel's surfaces.
struct Composite {
  glm::vec3 rgb{0.0f};  // premultiplied
  float alpha = 0.0f;
  int visible = 0;
  // The first crossing of any surface, visible or not (what the bounding
  // surface saves: a narrowed ray must not start past a change of level).
  bool crossed = false;
  double tCrossed = 0.0;
  glm::vec3 firstRgb{0.0f};
  float firstAlpha = 0.0f;
  double tFirst = 0.0;
  int firstSurface = -1, firstCap = -1;

  /// Adds a surface behind the ones so far; true once the ray may stop.
  bool add(const glm::vec3& c, float a, double t, int surface, int capFace,
           float threshold) noexcept {
    if (!crossed) {
      crossed = true;
      tCrossed = t;
    }
    if (!(a > 0.0f)) return false;
    if (visible++ == 0) {
      firstRgb = c;
      firstAlpha = a;
      tFirst = t;
      firstSurface = surface;
      firstCap = capFace;
    }
    const float w = (1.0f - alpha) * a;
    rgb += w * c;
    alpha += w;
    return alpha >= threshold;
  }
};

/// v scaled to a largest component of 1, in float (0 if v is 0 or not
/// finite): a direction that neither overflows nor underflows.
inline glm::vec3 floatDirection(const glm::dvec3& v) noexcept {
  const double big = largestMagnitude(v);
  if (!(big > 0.0) || !std::isfinite(big)) return glm::vec3(0.0f);
  return glm::vec3(v / big);
}

/// Shades sorted surface j at t along ray and adds it; true once full.
template <class T, class Smp>
bool addSurface(const FrameT<T, Smp>& f, const Ray& ray, double t, int j,
                Composite& acc) noexcept {
  if (!(f.alpha[j] > 0.0f))  // crossed, not shown
    return acc.add(glm::vec3(0.0f), 0.0f, t, j, -1, f.opacityThreshold);
  const glm::dvec3 p = glm::dvec3(ray.o[0], ray.o[1], ray.o[2]) +
                       t * glm::dvec3(ray.d[0], ray.d[1], ray.d[2]);
  const glm::vec3 pf(p);
  const glm::vec3 g = gradientAt(f.sampler, pf.x, pf.y, pf.z);
  const glm::dvec3 dir(ray.d[0], ray.d[1], ray.d[2]);
  const glm::vec3 toEye = -glm::normalize(floatDirection(f.indexDirToWorld * dir));
  const glm::vec3 rgb = shadeHeadlight(floatDirection(f.gradToWorld * glm::dvec3(g)), toEye,
                                       f.color[j], f.material);
  return acc.add(rgb, f.alpha[j], t, j, -1, f.opacityThreshold);
}

/// Composites every surface of a crossing, nearest first; true once full.
template <class T, class Smp>
bool addCrossing(const FrameT<T, Smp>& f, const Ray& ray, const Lattice* lat,
                 const Crossing& x, Composite& acc, TraceCounters& c) noexcept {
  const TraceParams& p = f.params;
  if (!lat) {  // exact mode: one surface at the root
    const int j = x.to > x.from ? x.from : x.to;
    return addSurface(f, ray, x.t, j, acc);
  }
  // Sampled: every isovalue between the two samples' levels, each
  // refined on its own, in the order of t (secant steps may reorder).
  int js[kMaxIsovalues];
  double ts[kMaxIsovalues];
  int n = 0;
  const int step = x.to > x.from ? 1 : -1;
  for (int j = x.to > x.from ? x.from : x.from - 1; j != (x.to > x.from ? x.to : x.to - 1);
       j += step) {
    const double t =
        refineSampled(f.sampler, lat->o, lat->d, x.tLo, x.vLo, x.tHi, x.vHi, p.iso[j], p, c);
    int i = n++;
    for (; i > 0 && ts[i - 1] > t; --i) {
      ts[i] = ts[i - 1];
      js[i] = js[i - 1];
    }
    ts[i] = t;
    js[i] = j;
  }
  for (int i = 0; i < n; ++i)
    if (addSurface(f, ray, ts[i], js[i], acc)) return true;
  return false;
}

/// A cap where segment s starts inside the solid at a clip face; true
/// once full. The level is read as the segment's traversal will read it.
template <class T, class Smp>
bool addCap(const FrameT<T, Smp>& f, const Ray& s, int capFace, Composite& acc) noexcept {
  if (!f.cap || capFace < 0) return false;
  double v;
  if (f.params.mode == ISC_INTERSECT_EXACT) {
    v = fieldAt(f.sampler.g, f.sampler.cellMax, s, s.tEnter);
  } else {
    const Lattice lat(s, f.params.step);
    const RayLanes lanes(lat.o, lat.d);
    v = f.sampler.at(lanes.o + lat.tAt(0) * lanes.d);
  }
  const int band = f.params.mode == ISC_INTERSECT_EXACT ? f.params.levelOfExact(v)
                                                        : f.params.levelOf(float(v));
  if (band == 0) return false;
  const float grey =
      std::min(1.0f, std::max(0.0f, float((v - f.capLo) * f.capInvWidth)));
  // The cap cuts surface band-1's solid and has its opacity (the cut of
  // an invisible surface's solid is invisible too).
  const int j = band - 1;
  return acc.add(glm::vec3(grey), f.alpha[j], s.tEnter, j, capFace, f.opacityThreshold);
}

/// Whether the point at t along ray lies in an active PARC macrocell.
inline bool activeAt(const Renderer::PolyFrame& p, const Ray& ray, double t) noexcept {
  return p.parcCells->activeAt(ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                               ray.o[2] + t * ray.d[2], *p.parcIsos);
}

/// Narrows the segments to what the polygon pass allows; false if it rules
/// the pixel out. Segments left empty get tStart >= tExit.
template <class T, class Smp>
bool narrowSegments(const FrameT<T, Smp>& f, int x, int y, Segments& sg,
                    int entryLevel = -1, int entryLevel2 = -1) noexcept {
  const Renderer::PolyFrame& p = *f.poly;
  if (p.start) {
    // Each segment from its own entry: a second one (a clip box kept
    // outside) enters behind the hole, which no saved ray sampled, so its
    // entry must be seen at its own level.
    const int level[2] = {entryLevel, entryLevel2};
    bool any = false;
    for (int i = 0; i < sg.n; ++i) {
      Ray& r = sg.seg[i];
      double t;
      if (!p.start->startT(x, y, r, t, level[i])) t = r.tExit;
      r.tStart = std::max(r.tEnter, t);
      r.nearSurface = r.tStart > r.tEnter;
      sg.live[i] = r.tStart < r.tExit;
      any |= sg.live[i];
    }
    return any;
  }
  if (!p.parc) return true;
  const size_t i = size_t(y) * size_t(f.width) + size_t(x);
  const float zNear = p.parc->nearest(i);
  float zFar = p.parcFar[0][i];
  for (int k = 1; k < p.parc->partCount; ++k) zFar = std::max(zFar, p.parcFar[k][i]);
  if (!(zNear < 1.0f)) {
    // No face along the ray: ruled out, unless a segment starts or ends
    // inside an active macrocell, or a neighbouring pixel is covered (a
    // face's edge may pass within rounding of this pixel's centre): then
    // the part of each segment between the first and the last active
    // macrocell it passes through (a walk of the macrocells, not the
    // whole segment, which sampling without skipping would cost).
    bool near = false;
    for (int s = 0; s < sg.n && !near; ++s)
      near = activeAt(p, sg.seg[s], sg.seg[s].tEnter) ||
             activeAt(p, sg.seg[s], sg.seg[s].tExit) ||
             p.parc->entersNearerThanDrawn(x, y, sg.seg[s]);
    for (int dy = -1; dy <= 1 && !near; ++dy)
      for (int dx = -1; dx <= 1 && !near; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= f.width || yy >= f.height) continue;
        near = p.parc->nearest(size_t(yy) * size_t(f.width) + size_t(xx)) < 1.0f;
      }
    if (!near) return false;
    bool any = false;
    for (int s = 0; s < sg.n; ++s) {
      Ray& r = sg.seg[s];
      double a, b;
      if (sg.live[s] &&
          p.parcCells->activeSpan(r.o, r.d, r.tEnter, r.tExit, *p.parcIsos, a, b)) {
        r.tStart = std::max(r.tEnter, a - p.parcPad);
        r.tStop = std::min(r.tExit, b + p.parcPad);
        any = true;
      } else {
        r.tStart = r.tExit;  // nothing active along it
        sg.live[s] = false;
      }
    }
    return any;
  }
  const double t0 = p.parc->tBefore(x, y, zNear, sg.seg[0]) - p.parcPad;
  const double t1 = p.parc->tAfter(x, y, zFar, sg.seg[0]) + p.parcPad;
  for (int s = 0; s < sg.n; ++s) {
    Ray& r = sg.seg[s];
    double a = t0, b = t1;
    // A segment that starts (or ends) inside an active macrocell - the eye,
    // the near or far plane or a clip inside the volume - has no face
    // there: search from its start (to its end).
    if (activeAt(p, r, r.tEnter)) a = r.tEnter;
    if (activeAt(p, r, r.tExit)) b = r.tExit;
    // Faces nearer than the near plane were not drawn: the part of the
    // segment before it is walked instead.
    double na, nb;
    if (p.parc->entersNearerThanDrawn(x, y, r) &&
        p.parcCells->activeSpan(r.o, r.d, r.tEnter,
                                std::min(r.tExit, p.parc->tNearPlane(x, y, r)),
                                *p.parcIsos, na, nb)) {
      a = std::min(a, na - p.parcPad);
      b = std::max(b, nb + p.parcPad);
    }
    if (std::isfinite(a)) r.tStart = std::max(r.tEnter, std::min(a, r.tExit));
    if (std::isfinite(b)) r.tStop = std::min(r.tExit, std::max(b, r.tStart));
  }
  return true;
}

/// Traces segment s, compositing into acc; true once acc is full.
template <class T, class Smp>
bool traceSegment(const FrameT<T, Smp>& f, const Ray& s, Composite& acc,
                  TraceCounters& c) noexcept {
  if (f.params.mode == ISC_INTERSECT_EXACT) {
    // Every crossing up to the end, however many: a long ray through an
    // invisible surface crosses it hundreds of times before what it shows
    // (a bound of 256 lost the slab behind 699). The bound only guards
    // against a solver repeating a root: a cubic has at most 3 per cell, and
    // a segment of length L meets at most L sqrt(3) + 3 cells.
    const double cells = std::ceil((s.tStop - s.tStart) * 1.7320508075688772) + 3.0;
    const int64_t bound = cells < 1e15 ? 3 * int64_t(cells) + 16 : INT64_MAX;
    auto exact = [&](auto&& r) {
      for (int64_t n = 0; n < bound && r.next(c); ++n) {
        if (addCrossing(f, s, nullptr, r.crossing, acc, c)) return true;
        r.resume();
      }
      return false;
    };
    if (f.params.count > 1)
      return exact(ExactRay<T, Smp, true>(f.sampler, s, f.levelsOrNull, f.params));
    return exact(ExactRay<T, Smp, false>(f.sampler, s, f.levelsOrNull, f.params));
  }
  if (f.levelsOrNull) {
    auto skip = [&](auto&& r) {
      for (;;) {
        while (r.step(c)) {
        }
        if (!r.hit) return false;
        if (addCrossing(f, s, &r.lat, r.crossing, acc, c)) return true;
        r.resume();
      }
    };
    if (f.params.count == 1) return skip(SkipRay<T, Smp, 1>(f.sampler, f.levels, f.params, s));
    if (f.params.count == 2) return skip(SkipRay<T, Smp, 2>(f.sampler, f.levels, f.params, s));
    return skip(SkipRay<T, Smp, 0>(f.sampler, f.levels, f.params, s));
  }
  auto brute = [&](auto&& r) {
    for (;;) {
      r.step(c);
      if (!r.hit) return false;
      if (addCrossing(f, s, &r.lat, r.crossing, acc, c)) return true;
      r.resume();
    }
  };
  if (f.params.count == 1) return brute(StepRay<Smp, 1>(f.sampler, f.params, s));
  if (f.params.count == 2) return brute(StepRay<Smp, 2>(f.sampler, f.params, s));
  return brute(StepRay<Smp, 0>(f.sampler, f.params, s));
}

/// Whether the point at t along ray (its box entry or exit) lies in a
/// marked cell of contour (a far plane that cuts the box is on no face).
inline bool contourMarkedAt(const BoxContour& contour, const Ray& ray, double t) noexcept {
  return contour.marked(glm::dvec3(ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                                   ray.o[2] + t * ray.d[2]));
}

/// Window z of the fitted projection at t along ray.
inline float fittedZ(const Renderer::PolyFrame& p, const Ray& ray, double t) noexcept {
  const glm::dvec4 c = p.fitted * glm::dvec4(ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                                            ray.o[2] + t * ray.d[2], 1.0);
  return float(0.5 * c.z / c.w + 0.5);
}

/// Output depth of the point at t along ray.
template <class T, class Smp>
float outputDepth(const FrameT<T, Smp>& f, const Ray& ray, double t) noexcept {
  const glm::dvec4 ph(ray.o[0] + t * ray.d[0], ray.o[1] + t * ray.d[1],
                      ray.o[2] + t * ray.d[2], 1.0);
  if (f.depthEye) {
    // A visible point's eye depth is > 0, also below float's range.
    const double e = -(f.indexToEye * ph).z / f.viewW;
    const float d = float(e);
    return d == 0.0f && e > 0.0 ? std::numeric_limits<float>::denorm_min() : d;
  }
  const glm::dvec4 c = f.indexToClip * ph;
  return float(0.5 * c.z / c.w + 0.5);
}

/// What a pixel's ray came to, for its outputs.
struct PixelOut {
  const Ray* ray = nullptr;  // null: the ray missed the box
  double hostNdcZ = std::numeric_limits<double>::quiet_NaN();
  double tHost = HUGE_VAL;   // the host's geometry along the ray
  int entryLevel = -1;       // with saveLevel: the level at the first segment's start
  double tEntry = 0.0;       // and that start
  int entryLevel2 = -1;      // the level at the second segment's start, if any
  double tHole = 0.0;        // with it: the middle of the gap between the segments
};

/// Whether a frame's pixels need their rays' entry levels: to save them,
/// or for the saved frame's entry-level rule (SurfaceStart::seen).
inline bool needsEntryLevel(const Renderer::PolyFrame& p) noexcept {
  return p.saveLevel || (p.start && p.start->prevLevel);
}

/// A ray's level at t, where it enters what the clip keeps (or at the near
/// plane), for the bounding surface's entry-level rules: one float sample,
/// as the sampled modes take theirs (near an isovalue it may differ from
/// exact mode's own level only where the surface touches that point).
template <class T, class Smp>
int entryLevelAt(const FrameT<T, Smp>& f, const Ray& r, double t) noexcept {
  const float tf = float(t);
  return f.params.levelOf(f.sampler(float(r.o[0]) + tf * float(r.d[0]),
                                    float(r.o[1]) + tf * float(r.d[1]),
                                    float(r.o[2]) + tf * float(r.d[2])));
}

/// Writes pixel x of a row from its composite: colour over the background,
/// depth of the first visible surface (else the host's, else none), and
/// the saved frame's depth.
template <class T, class Smp>
void writePixel(const FrameT<T, Smp>& f, uint8_t* rgba, float* depth, int x, int y,
                const PixelOut& px, const Composite& acc, ThreadStats& st) noexcept {
  bool hit = acc.visible > 0 && px.ray;
  float d = f.noDepth;
  if (hit) {
    d = outputDepth(f, *px.ray, acc.tFirst);
    // Extreme cameras (eye depths past float's range): a NaN depth is no
    // hit at all, an infinite one the largest float, so that a hit always
    // has a finite depth.
    if (!(d == d)) {
      hit = false;
      d = f.noDepth;
    } else if (std::isinf(d)) {
      d = std::copysign(std::numeric_limits<float>::max(), d);
    }
  }
  const bool host = px.hostNdcZ == px.hostNdcZ;
  if (!hit && host) {
    // The nearer of the two is the host's: its own value when the
    // conventions agree, else converted.
    const size_t row = size_t(f.bottomUp ? y : f.height - 1 - y);
    if (f.hostEye == f.depthEye) {
      d = reinterpret_cast<const float*>(
          reinterpret_cast<const uint8_t*>(f.host) + row * f.hostPitch)[x];
      if (!f.depthEye) d = std::min(1.0f, std::max(0.0f, d));  // window z is in [0, 1]
    } else {
      d = hostOutputDepth(f, x, y, px.hostNdcZ);
    }
  }
  if (hit) ++st.raysHit;
  if (rgba) {
    uint8_t out[4];
    if (!hit) {
      std::memcpy(out, f.backgroundBytes, 4);
    } else {
      // One surface: exactly "surface over background", as always.
      const glm::vec4 c = acc.visible == 1
                              ? compositeOver(glm::vec4(acc.firstRgb, acc.firstAlpha), f.background)
                              : compositeOver(glm::vec4(acc.rgb / acc.alpha, acc.alpha), f.background);
      for (int k = 0; k < 4; ++k) out[k] = toByte(c[k]);
    }
    std::memcpy(rgba + size_t(x) * 4, out, 4);
  }
  if (depth) depth[x] = d;
  if (f.poly->saveZ) {
    // The first crossing (visible or not) at its depth; the host's
    // geometry as a hit (nothing behind it was seen; at the box's entry if
    // it lies before it); a miss saw its whole ray empty, which missZ (the
    // far end of the depth range, or the camera's far plane where that
    // cuts the box) says as well as its exit and costs nothing. A crossing
    // whose depth is not a number counts as a miss, as it does in the
    // outputs.
    const size_t i = size_t(y) * size_t(f.width) + size_t(x);
    uint8_t kind = px.ray ? kMiss : kNoBox;
    float z = px.ray ? f.poly->missZ : 1.0f;
    if (acc.crossed && px.ray) {
      const float zc = fittedZ(*f.poly, *px.ray, acc.tCrossed);
      if (zc == zc) {
        kind = kHit;
        z = zc;
      }
    } else if (px.ray && px.tHost < px.ray->tExit) {
      kind = kHit;
      z = fittedZ(*f.poly, *px.ray, std::max(px.tHost, px.ray->tEnter));
    }
    if (px.ray && f.poly->saveContour &&
        !(f.poly->start && f.poly->start->entryOnSeenFace(i)) &&
        contourMarkedAt(*f.poly->saveContour, *px.ray, px.ray->tEnter)) {
      // Its neighbours may have entered on the surface's other side: the
      // space beside it, in front of their hits and of its own, was not
      // seen, hit or miss (a ray beside a wall of the surface that runs
      // along the rays, on either side of it, crosses nothing up to its
      // far end; reliability finding 59). (An entry the coverage buffer
      // puts on a seen face is off the marked cells.)
      const float ze = fittedZ(*f.poly, *px.ray, px.ray->tEnter);
      if (kind != kHit || ze < z) z = ze;
      kind = kHit;
    }
    f.poly->saveKind[i] = kind;
    f.poly->saveZ[i] = z;
    if (f.poly->saveLevel) {
      f.poly->saveLevel[i] =
          px.entryLevel < 0 ? kNoLevel : levelCode(px.entryLevel, px.entryLevel2);
      f.poly->saveEntryZ[i] =
          px.entryLevel < 0 ? 1.0f : fittedZ(*f.poly, *px.ray, px.tEntry);
      if (px.entryLevel2 >= 0) f.poly->saveHoleZ[i] = fittedZ(*f.poly, *px.ray, px.tHole);
    }
  }
}

/// A pixel with nothing on it and no host depth: the background, no
/// depth, and `kind` (kMiss or kNoBox) for the next frame. What most pixels
/// of a bounding-surface frame get, so it is kept apart from writePixel.
template <class T, class Smp>
inline void writeEmpty(const FrameT<T, Smp>& f, uint8_t* rgba, float* depth, int x, int y,
                       uint8_t kind) noexcept {
  if (rgba) std::memcpy(rgba + size_t(x) * 4, f.backgroundBytes, 4);
  if (depth) depth[x] = f.noDepth;
  if (f.poly->saveZ) {
    const size_t i = size_t(y) * size_t(f.width) + size_t(x);
    f.poly->saveKind[i] = kind;
    f.poly->saveZ[i] = kind == kMiss ? f.poly->missZ : 1.0f;
    if (f.poly->saveLevel) f.poly->saveLevel[i] = kNoLevel;
  }
}

/// writeEmpty for pixels [xa, xb) of row y, a buffer at a time. (writeEmpty
/// stays a separate one-pixel copy: calling this with xb = xa + 1 cost 0.5%
/// of an isbs-full bone frame's instructions.) Forced inline: two copies of
/// traceRow (traceRowWith) made GCC call it, 0.2 M instructions a bone frame.
template <class T, class Smp>
__attribute__((always_inline)) inline void writeEmptyRun(const FrameT<T, Smp>& f, uint8_t* rgba,
                                                         float* depth, int xa, int xb, int y,
                                                         uint8_t kind) noexcept {
  if (rgba)
    for (int x = xa; x < xb; ++x) std::memcpy(rgba + size_t(x) * 4, f.backgroundBytes, 4);
  if (depth) std::fill(depth + xa, depth + xb, f.noDepth);
  if (f.poly->saveZ) {
    const size_t i = size_t(y) * size_t(f.width) + size_t(xa), n = size_t(xb - xa);
    std::memset(f.poly->saveKind + i, kind, n);
    std::fill(f.poly->saveZ + i, f.poly->saveZ + i + n, kind == kMiss ? f.poly->missZ : 1.0f);
    if (f.poly->saveLevel) std::fill(f.poly->saveLevel + i, f.poly->saveLevel + i + n, kNoLevel);
  }
}

/// Everything about pixel (x, y) but the batched fast path: segments,
/// host depth, narrowing, caps and every segment's traversal.
template <class T, class Smp>
void tracePixel(const FrameT<T, Smp>& f, int x, int y, uint8_t* rgba, float* depth,
                ThreadStats& st, PixelRecord* rec) noexcept {
  Ray ray;
  Composite acc;
  PixelOut px;
  if (f.host) px.hostNdcZ = hostNdcZ(f, x, y);
  if (!setupRay(f, x, y, ray)) {
    if (!rec) writePixel(f, rgba, depth, x, y, px, acc, st);
    return;
  }
  px.ray = &ray;
  Segments sg;
  if (f.clipping) {
    clipSegments(f, ray, sg);
  } else {
    sg.n = 1;
    sg.seg[0] = ray;
  }
  if (f.host) {
    px.tHost = hostT(f, x, y, px.hostNdcZ, ray);
    int kept = 0;
    for (int i = 0; i < sg.n; ++i) {
      Ray& s = sg.seg[i];
      if (!(s.tEnter < px.tHost)) continue;
      s.tExit = s.tStop = std::min(s.tExit, px.tHost);
      sg.capFace[kept] = sg.capFace[i];
      sg.seg[kept++] = s;
    }
    sg.n = kept;
  }
  // Where the clip (or the near plane) lets the ray in, its level: saved
  // for the next frame and compared with the saved one (SurfaceStart::seen).
  if (needsEntryLevel(*f.poly) && sg.n > 0) {
    px.tEntry = sg.seg[0].tEnter;
    px.entryLevel = entryLevelAt(f, sg.seg[0], px.tEntry);
    if (sg.n == 2) {
      px.entryLevel2 = entryLevelAt(f, sg.seg[1], sg.seg[1].tEnter);
      px.tHole = 0.5 * (sg.seg[0].tExit + sg.seg[1].tEnter);
    }
  }
  // Ruled out: nothing to search, but caps lie at segment starts whatever
  // the polygon pass says (PARC's macrocells inside the solid are
  // inactive, yet a clip through them shows a cap).
  if (sg.n > 0 && !narrowSegments(f, x, y, sg, px.entryLevel, px.entryLevel2))
    for (int i = 0; i < sg.n; ++i) sg.live[i] = false;
  for (int i = 0; i < sg.n; ++i)
    if (sg.live[i] && !clipToActive(f, sg.seg[i])) sg.live[i] = false;
  bool cast = false;
  for (int i = 0; i < sg.n; ++i) cast |= sg.live[i];
  for (int i = 0; i < sg.n; ++i) {
    // A cap lies at its segment's start, which the previous frame saved
    // as a hit: drawn even where the bounding surface narrowed the search.
    if (addCap(f, sg.seg[i], sg.capFace[i], acc)) break;
    if (sg.live[i] && traceSegment(f, sg.seg[i], acc, st.trace)) break;
  }
  // A ruled-out pixel that shows a cap was traced too (rays_hit counts it,
  // and rays_hit <= rays_cast).
  if (cast || acc.visible > 0) ++st.raysCast;
  if (rec) {
    rec->hit = acc.visible > 0;
    rec->t = acc.tFirst;
    rec->surface = acc.firstSurface;
    rec->capFace = acc.firstCap;
    rec->o = glm::dvec3(ray.o[0], ray.o[1], ray.o[2]);
    rec->d = glm::dvec3(ray.d[0], ray.d[1], ray.d[2]);
    return;
  }
  writePixel(f, rgba, depth, x, y, px, acc, st);
}

/// After a bounding-surface frame: saves as a hit at its exit each miss
/// beside a hit (among the 8 around it) whose ray left the box through a
/// marked contour cell. The surface meets that face beside the exit, and
/// between the two rays it may come nearer than the neighbour's hit where
/// neither sampled (rising to the face between them); the exit's depth,
/// dilated into the neighbour's block, bounds that space for the mesh
/// (docs/bsurf.md, "What a frame saves"). scratch: 2 width + 2 bytes of
/// working memory. Returns the number of pixels changed.
template <class T, class Smp>
int markExitContours(const FrameT<T, Smp>& f, uint8_t* scratch) noexcept {
  const Renderer::PolyFrame& p = *f.poly;
  // Changed pixels hold this until the scan is done: they are no hits for
  // the pixels after them.
  constexpr uint8_t kExitHit = kHit + 1;
  const int w = f.width, h = f.height;
  uint8_t* kind = p.saveKind;
  // A hit in the column (one pixel of padding on either side), then the
  // misses beside one: branch-free, so that both vectorize; memchr finds
  // the few candidates.
  uint8_t *nearHit = scratch, *candidate = scratch + w + 2;
  nearHit[0] = nearHit[w + 1] = 0;
  int changed = 0;
  for (int y = 0; y < h; ++y) {
    uint8_t* r1 = kind + size_t(y) * size_t(w);
    const uint8_t* r0 = y > 0 ? r1 - w : r1;
    const uint8_t* r2 = y + 1 < h ? r1 + w : r1;
    for (int x = 0; x < w; ++x)
      nearHit[x + 1] = uint8_t((r0[x] == kHit) | (r1[x] == kHit) | (r2[x] == kHit));
    for (int x = 0; x < w; ++x)
      candidate[x] = uint8_t((nearHit[x] | nearHit[x + 1] | nearHit[x + 2]) & (r1[x] == kMiss));
    for (const uint8_t* c = candidate;
         (c = static_cast<const uint8_t*>(std::memchr(c, 1, size_t(candidate + w - c))));
         ++c) {
      const int x = int(c - candidate);
      Ray ray;
      if (!setupRay(f, x, y, ray) || !contourMarkedAt(*p.saveContour, ray, ray.tExit)) continue;
      r1[x] = kExitHit;
      p.saveZ[size_t(y) * size_t(w) + size_t(x)] = fittedZ(p, ray, ray.tExit);
      ++changed;
    }
  }
  if (changed > 0)
    for (size_t i = 0, n = size_t(w) * size_t(h); i < n; ++i)
      kind[i] = kind[i] == kExitHit ? uint8_t(kHit) : kind[i];
  return changed;
}

/// Traces one row of a tile. Sampled rays with min-max skipping and
/// nothing but one segment go in batches (traceSampledBatch), so that
/// several rays' dependency chains overlap; the others one by one. A
/// clipped ray goes in as what the clip keeps of it, after its cap (one
/// thread, instructions per frame of the clipped turntables: minmax bone
/// 38.23 M -> 39.53 M, yet 6% faster; isbs-full bone 48.80 M -> 48.40 M).
/// Levels: the frame needs its rays' entry levels (needsEntryLevel); a
/// template parameter, so that frames without them run the same code as
/// before they existed (Table 1's instruction counts).
template <bool Levels, class T, class Smp>
void traceRowWith(FrameT<T, Smp>& f, int y, int x0, int x1, ThreadStats& st) noexcept {
  const size_t row = size_t(f.bottomUp ? y : f.height - 1 - y);
  uint8_t* rgba = f.rgba ? f.rgba + row * f.rgbaPitch : nullptr;
  float* depth = f.depth ? reinterpret_cast<float*>(
                               reinterpret_cast<uint8_t*>(f.depth) +
                               row * f.depthPitch)
                         : nullptr;
  const bool batched = f.levelsOrNull && f.params.mode != ISC_INTERSECT_EXACT && !f.host;
  const int sx0 = f.spans[2 * y], sx1 = f.spans[2 * y + 1];
  const int ax0 = f.activeSpans[2 * y], ax1 = f.activeSpans[2 * y + 1];
  const int ix0 = f.innerSpans ? f.innerSpans[2 * y] : 0;
  const int ix1 = f.innerSpans ? f.innerSpans[2 * y + 1] : 0;
  Ray batch[kBatch];
  int batchX[kBatch];
  int batchLevel[kBatch];
  double boxEnter[kBatch], boxExit[kBatch];  // with clipping: the box's range
  Composite acc[kBatch];
  int queued = 0;
  const int surfaces = f.params.count;
  auto flush = [&] {
    auto onCrossing = [&](int i, const auto& r) {
      return !addCrossing(f, batch[i], &r.lat, r.crossing, acc[i], st.trace);
    };
    if (surfaces == 1)
      traceSampledBatch<T, Smp, 1>(f.sampler, batch, queued, f.levels, f.params, st.trace,
                                   onCrossing);
    else if (surfaces == 2)
      traceSampledBatch<T, Smp, 2>(f.sampler, batch, queued, f.levels, f.params, st.trace,
                                   onCrossing);
    else
      traceSampledBatch<T, Smp, 0>(f.sampler, batch, queued, f.levels, f.params, st.trace,
                                   onCrossing);
    for (int i = 0; i < queued; ++i) {
      PixelOut px;
      px.ray = &batch[i];
      if constexpr (Levels) {
        px.entryLevel = batchLevel[i];
        px.tEntry = batch[i].tEnter;
      }
      if (f.clipping) {  // the pixel's outputs take the ray's whole box range
        batch[i].tEnter = boxEnter[i];
        batch[i].tExit = boxExit[i];
      }
      writePixel(f, rgba, depth, batchX[i], y, px, acc[i], st);
      acc[i] = Composite();
    }
    queued = 0;
  };
  const SurfaceStart* start = f.poly->start;
  const size_t rowStart = size_t(y) * size_t(f.width);
  for (int x = x0; x < x1; ++x) {
    if (start && x >= sx0 && x < sx1 && start->quickRuledOut(rowStart + size_t(x))) {
      // Met the box, nothing on it: the whole run of such pixels at once.
      const int xEnd = std::min(x1, sx1);
      int xb = x + 1;
      while (xb < xEnd && start->quickRuledOut(rowStart + size_t(xb))) ++xb;
      writeEmptyRun(f, rgba, depth, x, xb, y, kMiss);
      x = xb - 1;
      continue;
    }
    if (x < sx0 || x >= sx1) {  // misses the box: the host's depth, if any
      if (!f.host) {
        const int xb = x < sx0 ? std::min(x1, sx0) : x1;
        writeEmptyRun(f, rgba, depth, x, xb, y, kNoBox);
        x = xb - 1;
        continue;
      }
      PixelOut px;
      px.hostNdcZ = hostNdcZ(f, x, y);
      writePixel(f, rgba, depth, x, y, px, Composite(), st);
      continue;
    }
    if (x < ax0 || x >= ax1) {  // crosses nothing: only its kind to save
      const int xEnd = x < ax0 ? std::min(x1, ax0) : x1;
      if (x >= ix0 && x < ix1) {  // surely meets the box: a miss, no ray needed
        const int xb = std::min(xEnd, ix1);
        writeEmptyRun(f, rgba, depth, x, xb, y, kMiss);
        x = xb - 1;
        continue;
      }
      Ray r;
      writeEmpty(f, rgba, depth, x, y, setupRay(f, x, y, r) ? kMiss : kNoBox);
      continue;
    }
    if (!batched) {
      tracePixel(f, x, y, rgba, depth, st, nullptr);
      continue;
    }
    Ray& ray = batch[queued];
    if (!setupRay(f, x, y, ray)) {
      writeEmpty(f, rgba, depth, x, y, kNoBox);
      continue;
    }
    if (f.clipping) {
      // What the clip keeps of the ray: tracePixel's steps up to the
      // traversal, which the batch does (same results, bit for bit).
      Segments sg;
      clipSegments(f, ray, sg);
      if (sg.n != 1) {
        if (sg.n == 0) {  // clipped away: nothing on it
          PixelOut px;
          px.ray = &ray;
          writePixel(f, rgba, depth, x, y, px, Composite(), st);
        } else {  // a clip box kept outside cut the ray in two
          tracePixel(f, x, y, rgba, depth, st, nullptr);
        }
        continue;
      }
      Ray& seg = sg.seg[0];
      int level = -1;
      if constexpr (Levels) level = entryLevelAt(f, seg, seg.tEnter);
      const bool live = narrowSegments(f, x, y, sg, level) && sg.live[0] && clipToActive(f, seg);
      Composite& a = acc[queued];
      // A cap lies at the segment's start, even where the search is ruled out.
      if (addCap(f, seg, sg.capFace[0], a) || !live) {
        if (live || a.visible > 0) ++st.raysCast;
        PixelOut px;
        px.ray = &ray;
        px.entryLevel = level;
        px.tEntry = seg.tEnter;
        writePixel(f, rgba, depth, x, y, px, a, st);
        a = Composite();
        continue;
      }
      ++st.raysCast;
      boxEnter[queued] = ray.tEnter;
      boxExit[queued] = ray.tExit;
      ray = seg;
      batchLevel[queued] = level;
      batchX[queued++] = x;
      if (queued == kBatch) flush();
      continue;
    }
    // A ray that enters inside the box (the near plane cuts it): its level
    // there, saved and compared as tracePixel does.
    int level = -1;
    if constexpr (Levels) level = entryLevelAt(f, ray, ray.tEnter);
    auto writeRuledOut = [&] {
      if constexpr (Levels) {
        PixelOut px;
        px.ray = &ray;
        px.entryLevel = level;
        px.tEntry = ray.tEnter;
        writePixel(f, rgba, depth, x, y, px, Composite(), st);
      } else {
        writeEmpty(f, rgba, depth, x, y, kMiss);
      }
    };
    if (start) {  // one segment: the bounding surface's start directly
      double t;
      const bool live = start->startT(x, y, ray, t, level);
      ray.tStart = std::max(ray.tEnter, t);
      ray.nearSurface = ray.tStart > ray.tEnter;
      if (!live || !(ray.tStart < ray.tExit)) {  // ruled out
        writeRuledOut();
        continue;
      }
    } else if (f.poly->parc) {
      Segments sg;
      sg.n = 1;
      sg.seg[0] = ray;
      if (!narrowSegments(f, x, y, sg) || !sg.live[0]) {  // ruled out
        writeEmpty(f, rgba, depth, x, y, kMiss);
        continue;
      }
      ray = sg.seg[0];
    }
    if (!clipToActive(f, ray)) {  // nothing it could cross
      writeRuledOut();
      continue;
    }
    ++st.raysCast;
    if constexpr (Levels) batchLevel[queued] = level;
    batchX[queued++] = x;
    if (queued == kBatch) flush();
  }
  if (queued > 0) flush();
}

template <class T, class Smp>
void traceRow(FrameT<T, Smp>& f, int y, int x0, int x1, ThreadStats& st) noexcept {
  if (needsEntryLevel(*f.poly))
    traceRowWith<true>(f, y, x0, x1, st);
  else
    traceRowWith<false>(f, y, x0, x1, st);
}

template <class T, class Smp>
void tileTask(void* context, int thread) {
  FrameT<T, Smp>& f = *static_cast<FrameT<T, Smp>*>(context);
  ThreadStats& st = f.stats[thread];
  for (;;) {
    const int tile = f.nextTile.fetch_add(1, std::memory_order_relaxed);
    if (tile >= f.tileCount) return;
    const int x0 = (tile % f.tilesX) * kFrameTileX, y0 = (tile / f.tilesX) * kFrameTileY;
    const int x1 = std::min(x0 + kFrameTileX, f.width);
    const int y1 = std::min(y0 + kFrameTileY, f.height);
    for (int y = y0; y < y1; ++y) traceRow(f, y, x0, x1, st);
  }
}

}  // namespace isc
