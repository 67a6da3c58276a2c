/// \file bsurf.cpp
#include "bsurf/bsurf.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "bsurf/box_contour.h"
#include "common/scaled_vec.h"
#include "bsurf/raster.h"
#include "render/thread_pool.h"

namespace isc {

glm::dvec4 boxCorner(const int dims[3], int c) {
  return glm::dvec4((c & 1) ? dims[0] - 1 : 0, (c & 2) ? dims[1] - 1 : 0,
                    (c & 4) ? dims[2] - 1 : 0, 1.0);
}

bool farPlaneCutsBox(const glm::dmat4& m, const int dims[3]) {
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p = m * boxCorner(dims, c);
    if (p.w > 0.0 && p.z > p.w) return true;
  }
  return false;
}

bool nearPlaneCutsBox(const glm::dmat4& m, const int dims[3]) {
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p = m * boxCorner(dims, c);
    if (!(p.w > 0.0) || p.z < -p.w) return true;
  }
  return false;
}

int markLevelWalls(SavedFrame& saved, const float* entryZ, std::vector<uint16_t>& scratch) {
  // Each pixel's code in a frame one pixel wider on every side: its
  // levelCode, kUnknown for a miss without one (its ray crossed nothing, so
  // no level was taken: it may have been at another), kNoLevel (no ray, the
  // border) otherwise. A pixel of known level is on a wall when a code
  // around it is another, kNoLevel aside: from its entry on (kFirst) if
  // the first parts' levels differ or only one of the two rays was cut in
  // two (the hole's outline), else (kSecond: rays in two parts whose
  // second parts' levels differ) from the hole's middle: the wall starts
  // behind the hole. Branch-free per row, so it vectorizes.
  constexpr uint16_t kUnknown = kNoLevel - 1;
  constexpr uint16_t kFirst = 1, kSecond = 2;
  const int w = saved.width, h = saved.height, pw = w + 2;
  scratch.assign(size_t(pw) * size_t(h + 2) + size_t(w), kNoLevel);
  uint16_t* code = scratch.data();
  uint16_t* wall = code + size_t(pw) * size_t(h + 2);  // one row's result
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * size_t(w) + size_t(x);
      const uint16_t l = saved.level[i];
      code[size_t(y + 1) * size_t(pw) + size_t(x + 1)] =
          l != kNoLevel ? l : saved.kind[i] == kMiss ? kUnknown : kNoLevel;
    }
  int changed = 0;
  for (int y = 0; y < h; ++y) {
    const uint16_t* r0 = code + size_t(y) * size_t(pw);
    const uint16_t* r1 = r0 + pw;
    const uint16_t* r2 = r1 + pw;
    for (int x = 0; x < w; ++x) {
      const uint16_t c = r1[x + 1];
      uint16_t first = 0, any = 0;
      for (const uint16_t* r : {r0, r1, r2})
        for (int k = 0; k < 3; ++k) {
          const uint16_t n = r[x + k], other = uint16_t((n != c) & (n != kNoLevel));
          any |= other;
          first |= uint16_t(other & ((((n ^ c) & 0xFF) != 0) | ((n >> 8 == 0) != (c >> 8 == 0))));
        }
      wall[x] = uint16_t((first ? kFirst : any ? kSecond : 0) & -uint16_t(c < kUnknown));
    }
    for (int x = 0; x < w; ++x) {
      if (!wall[x]) continue;
      const size_t i = size_t(y) * size_t(w) + size_t(x);
      const float z = wall[x] == kFirst ? entryZ[i] : saved.holeZ[i];
      if (!(z == z)) continue;  // NaN: no depth to bound
      if (saved.kind[i] == kHit && !(z < saved.z[i])) continue;
      saved.kind[i] = kHit;
      saved.z[i] = z;
      ++changed;
    }
  }
  return changed;
}

glm::dmat4 fitDepthToBox(const glm::dmat4& m, const int dims[3], bool* nearRaised,
                         double farPad, double* farZ, bool* resolved) {
  if (nearRaised) *nearRaised = false;
  if (farZ) *farZ = 1.0;
  if (resolved) *resolved = false;
  bool raised = false;
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 corner = boxCorner(dims, c);
    const glm::dvec4 p = m * corner;
    if (!(p.w > 0.0)) {
      lo = -1.0;  // a corner at or behind the eye: keep the camera's near
    } else {
      lo = std::min(lo, p.z / p.w);
      hi = std::max(hi, p.z / p.w);
    }
    glm::dvec4 grown = corner;
    for (int a = 0; a < 3; ++a) grown[a] += (c >> a & 1) ? farPad : -farPad;
    const glm::dvec4 q = m * grown;
    if (q.w > 0.0) hi = std::max(hi, q.z / q.w);
  }
  lo = std::max(lo, -1.0);
  if (!(farPad > 0.0)) hi = std::min(hi, 1.0);
  // Perspective: z_ndc = c0 + c1 / w, c0 its limit far away along the
  // direction w grows in. The near plane at most kMaxDepthRatio times
  // nearer than the farthest corner: (c0 - lo) / (c0 - hi) <= the ratio.
  const glm::dvec3 grow(m[0][3], m[1][3], m[2][3]);
  const double g2 = glm::dot(grow, grow);
  if (g2 > 0.0) {
    const double c0 = (m[0][2] * grow.x + m[1][2] * grow.y + m[2][2] * grow.z) / g2;
    const double nearest = c0 - (c0 - hi) * kMaxDepthRatio;
    if (c0 > hi && std::isfinite(nearest) && nearest > lo) {
      lo = nearest;
      raised = true;
    }
  }
  const double pad = 1e-6 * (hi - lo);
  lo -= pad;
  hi += pad;
  if (!(hi - lo > 1e-9)) return m;  // degenerate: keep the camera's range
  // z_ndc' = a z_ndc + b maps [lo, hi] to [-1, 1]; in clip space the depth
  // row becomes a row2 + b row3 (z_ndc is affine in the same 1/depth or
  // depth for perspective and orthographic cameras alike).
  const double a = 2.0 / (hi - lo), b = -(hi + lo) / (hi - lo);
  glm::dmat4 r = m;
  for (int col = 0; col < 4; ++col) r[col][2] = a * m[col][2] + b * m[col][3];
  if (nearRaised) *nearRaised = raised;
  if (farZ) *farZ = 0.5 * (a + b) + 0.5;  // camera NDC z = 1
  if (resolved) *resolved = true;
  return r;
}

namespace {

/// The corners of face (axis a, side) in outward counter-clockwise order.
void faceCorners(const int dims[3], int a, int side, glm::dvec4 out[4]) {
  const int b = (a + 1) % 3, c = (a + 2) % 3;
  const double hi[3] = {double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)};
  const double uv[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int i = 0; i < 4; ++i) {
    const int j = side ? i : 3 - i;  // the face at 0 looks the other way
    glm::dvec4 p(0.0, 0.0, 0.0, 1.0);
    p[a] = side ? hi[a] : 0.0;
    p[b] = uv[j][0] * hi[b];
    p[c] = uv[j][1] * hi[c];
    out[i] = p;
  }
}

}  // namespace

unsigned frontFaces(const glm::dmat4& m, const int dims[3]) {
  // The eye in homogeneous index space: clip (0, 0, -1, 0) maps back to
  // the eye point (perspective) or to the direction towards the viewer
  // (orthographic, w = 0).
  const glm::dvec4 e = inverseScaled(m) * glm::dvec4(0.0, 0.0, -1.0, 0.0);
  unsigned bits = 0;
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      // Outward plane n.p - d with n = +-e_a.
      const double n = side ? 1.0 : -1.0;
      const double d = side ? double(dims[a] - 1) : 0.0;
      const double value = n * e[a] - d * e.w;  // plane . eye
      const double sign = std::fabs(e.w) > 0.0 ? (e.w > 0.0 ? 1.0 : -1.0) : 1.0;
      if (value * sign > 0.0) bits |= 1u << (2 * a + side);
    }
  return bits;
}

bool boxInsideView(const glm::dmat4& m, const int dims[3], int width,
                   int height) {
  // Pixel centres span NDC [-1 + 1/W, 1 - 1/W] (and likewise in y).
  const double sx = 1.0 - 1.0 / width, sy = 1.0 - 1.0 / height;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p = m * boxCorner(dims, c);
    if (!(p.w > 0.0) || !(std::fabs(p.x) < sx * p.w) || !(std::fabs(p.y) < sy * p.w) ||
        !(p.z > -p.w))
      return false;
  }
  return true;
}

void drawBoxFaces(const glm::dmat4& m, const int dims[3], unsigned faces,
                  float* cover, int width, int height) {
  std::fill(cover, cover + size_t(width) * size_t(height), 2.0f);
  const DepthTarget t = nearTarget(cover, width, height);
  for (int f = 0; f < 6; ++f) {
    if (!(faces & (1u << f))) continue;
    glm::dvec4 corners[4], clip[4];
    faceCorners(dims, f / 2, f % 2, corners);
    for (int i = 0; i < 4; ++i) clip[i] = m * corners[i];
    rasterPolygon(t, clip, 4);
  }
}

namespace {

/// Saved window pixels of index-space point p (w > 0 if in front of the
/// saved eye).
glm::dvec2 savedWindow(const glm::dmat4& prev, int width, int height,
                       const glm::dvec4& p, double& w) {
  const glm::dvec4 q = prev * p;
  w = q.w;
  return glm::dvec2((q.x / q.w + 1.0) * 0.5 * width,
                    (q.y / q.w + 1.0) * 0.5 * height);
}

/// The index-space point at saved window pixels win and window depth
/// ndcZ (-1 near, 1 far); prevInv = inverse(prev).
glm::dvec3 savedPoint(const glm::dmat4& prevInv, int width, int height,
                      glm::dvec2 win, double ndcZ) {
  const glm::dvec4 h = prevInv * glm::dvec4(2.0 * win.x / width - 1.0,
                                            2.0 * win.y / height - 1.0, ndcZ, 1.0);
  return glm::dvec3(h) / h.w;
}

}  // namespace

Silhouette savedSilhouette(const glm::dmat4& prev, int prevWidth, int prevHeight,
                           const int dims[3], const double* activeLo,
                           const double* activeHi) {
  Silhouette s;
  const double hi[3] = {double(dims[0] - 1), double(dims[1] - 1),
                        double(dims[2] - 1)};
  glm::dvec4 corner[8];
  glm::dvec2 win[8], centre;  // saved window pixels of the corners, the centre
  for (int c = 0; c < 9; ++c) {
    const glm::dvec4 p =
        c < 8 ? boxCorner(dims, c) : glm::dvec4(0.5 * hi[0], 0.5 * hi[1], 0.5 * hi[2], 1.0);
    double depth;
    const glm::dvec2 w = savedWindow(prev, prevWidth, prevHeight, p, depth);
    if (!(depth > 0.0)) return s;
    if (c < 8) {
      corner[c] = p;
      win[c] = w;
    } else {
      centre = w;
    }
  }
  const glm::dmat4 prevInv = inverseScaled(prev);
  const unsigned front = frontFaces(prev, dims);
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 8; ++c) {
      if (c & (1 << a)) continue;  // the edge from corner c along axis a
      const int b = (a + 1) % 3, d = (a + 2) % 3;
      const unsigned fb = 1u << (2 * b + ((c >> b) & 1)),
                     fd = 1u << (2 * d + ((c >> d) & 1));
      if (!(front & fb) == !(front & fd)) continue;
      const int c2 = c | (1 << a);
      const glm::dvec2 p = win[c], q = win[c2];
      glm::dvec2 n(-(q.y - p.y), q.x - p.x);
      const double len = std::sqrt(glm::dot(n, n));
      if (!(len > 1e-9) || !std::isfinite(len)) return s;
      n *= kSilhouetteBand / len;
      if (glm::dot(n, centre - p) < 0.0) n = -n;
      const glm::dvec2 along = (q - p) * (kSilhouetteBand / len);
      // The inner side: the saved rays through the inner line, from the
      // saved near plane to the far one (the fitted depth range holds the
      // box), cut to the box.
      const glm::dvec2 ends[2] = {p + n - along, q + n + along};
      glm::dvec4 quad[4];
      const double z[4] = {-1.0, -1.0, 1.0, 1.0};
      for (int i = 0; i < 4; ++i)
        quad[i] = glm::dvec4(savedPoint(prevInv, prevWidth, prevHeight,
                                        ends[i == 1 || i == 2 ? 1 : 0], z[i]),
                             1.0);
      glm::dvec4 buf[2][12];
      int m = 4;
      const glm::dvec4* in = quad;
      for (int k = 0; k < 6 && m >= 3; ++k) {
        glm::dvec4 plane(0.0);
        plane[k / 2] = (k & 1) ? -1.0 : 1.0;
        plane.w = (k & 1) ? hi[k / 2] : 0.0;
        m = clipPolygon(in, m, plane, buf[k % 2]);
        in = buf[k % 2];
      }
      // The wedge: the box's corners on the edge's side of the inner side
      // and the inner side's vertices. Outside the active box, no crossing.
      bool away = activeLo != nullptr;
      if (away) {
        const glm::dvec3 u = glm::dvec3(quad[1] - quad[0]),
                         v = glm::dvec3(quad[3] - quad[0]);
        const glm::dvec3 normal = glm::cross(u, v);
        const glm::dvec3 mid = 0.5 * glm::dvec3(corner[c] + corner[c2]);
        const double edgeSide = glm::dot(normal, mid - glm::dvec3(quad[0]));
        glm::dvec3 pts[20];
        int np = 0;
        for (int k = 0; k < 8; ++k)
          if (glm::dot(normal, glm::dvec3(corner[k]) - glm::dvec3(quad[0])) *
                      edgeSide >=
                  0.0 ||
              k == c || k == c2)
            pts[np++] = glm::dvec3(corner[k]);
        for (int k = 0; k < m; ++k) pts[np++] = glm::dvec3(in[k]);
        bool outside = false;
        for (int k = 0; k < 3 && !outside; ++k) {
          bool below = true, above = true;
          for (int i = 0; i < np; ++i) {
            below &= pts[i][k] < activeLo[k];
            above &= pts[i][k] > activeHi[k];
          }
          outside = below || above;
        }
        away = outside && std::isfinite(edgeSide) && edgeSide != 0.0;
      }
      if (away) continue;
      glm::dvec4* strip = s.strips[s.count];
      strip[0] = glm::dvec4(p, 0.0, 1.0);
      strip[1] = glm::dvec4(q, 0.0, 1.0);
      strip[2] = glm::dvec4(q + n, 0.0, 1.0);
      strip[3] = glm::dvec4(p + n, 0.0, 1.0);
      s.innerCount[s.count] = m >= 3 ? m : 0;
      for (int k = 0; k < m; ++k) s.inner[s.count][k] = in[k];
      const glm::dvec2 u = (q - p) / len, inward = n / kSilhouetteBand;
      s.edges[s.count] = {float(p.x), float(p.y), float(u.x), float(u.y),
                          float(inward.x), float(inward.y), float(len)};
      ++s.count;
    }
  s.ok = true;
  return s;
}

namespace {

/// The point of the plane x_a = d shown at saved window point w (prevInv:
/// inverse(prev)).
glm::dvec4 onPlane(const glm::dmat4& prevInv, int prevWidth, int prevHeight,
                   glm::dvec2 w, int a, double d) {
  const glm::dvec3 o = savedPoint(prevInv, prevWidth, prevHeight, w, -1.0);
  const glm::dvec3 e = savedPoint(prevInv, prevWidth, prevHeight, w, 1.0);
  glm::dvec4 p(o + ((d - o[a]) / (e[a] - o[a])) * (e - o), 1.0);
  p[a] = d;
  return p;
}

/// Rasterizes the convex polygon clip[0..n) as a fan (rasterPolygon takes
/// at most four vertices).
void rasterFan(const DepthTarget& t, const glm::dvec4* clip, int n) {
  for (int i = 1; i + 1 < n; ++i) {
    const glm::dvec4 tri[3] = {clip[0], clip[i], clip[i + 1]};
    rasterPolygon(t, tri, 3);
  }
}

}  // namespace

void drawSilhouetteBands(const Silhouette& sil, const glm::dmat4& prev, int prevWidth,
                         int prevHeight, const glm::dmat4& m, const int dims[3],
                         unsigned faces, float* cover, int width, int height) {
  const DepthTarget t = nearTarget(cover, width, height);
  const glm::dmat4 prevInv = inverseScaled(prev);
  for (int f = 0; f < 6; ++f) {
    if (!(faces & (1u << f))) continue;
    const int a = f / 2;
    glm::dvec4 corner[4], clip[8];
    faceCorners(dims, a, f % 2, corner);
    if (!sil.ok) {  // no silhouette to tell: the whole face
      for (int i = 0; i < 4; ++i) clip[i] = m * corner[i];
      rasterPolygon(t, clip, 4);
      continue;
    }
    glm::dvec2 fw[4], mid(0.0);
    for (int i = 0; i < 4; ++i) {
      double depth;  // > 0: sil.ok
      fw[i] = savedWindow(prev, prevWidth, prevHeight, corner[i], depth);
      mid += 0.25 * fw[i];
    }
    // Each strip's part over the face's projection, mapped back onto the
    // face's plane (every point of it shows a point of the face).
    // The projection's edges as half-planes (x, y, 0, 1) . e >= 0, each
    // facing the projected centre (a strip clipped by them: <= 8 vertices).
    glm::dvec4 edge[4];
    for (int i = 0; i < 4; ++i) {
      const glm::dvec2 u = fw[i], v = fw[(i + 1) % 4];
      glm::dvec4 e(-(v.y - u.y), v.x - u.x, 0.0, 0.0);
      e.w = -(e.x * u.x + e.y * u.y);
      edge[i] = e.x * mid.x + e.y * mid.y + e.w < 0.0 ? -e : e;
    }
    for (int k = 0; k < sil.count; ++k) {
      glm::dvec4 buf[2][8];
      const glm::dvec4* part = sil.strips[k];
      int n = 4;
      for (int i = 0; i < 4 && n >= 3; ++i) {
        n = clipPolygon(part, n, edge[i], buf[i % 2]);
        part = buf[i % 2];
      }
      for (int i = 0; i < n; ++i)
        clip[i] = m * onPlane(prevInv, prevWidth, prevHeight,
                              glm::dvec2(part[i]), a, corner[0][a]);
      rasterFan(t, clip, n);
    }
  }
}

int drawSilhouetteWedges(const Silhouette& sil, const glm::dmat4& m, float* nearZ,
                         int width, int height) {
  if (!sil.ok) return -1;
  const DepthTarget t = nearTarget(nearZ, width, height);
  int drawn = 0;
  for (int k = 0; k < sil.count; ++k) {
    const int n = sil.innerCount[k];
    if (n < 3) continue;
    glm::dvec4 clip[12];
    for (int i = 0; i < n; ++i) clip[i] = m * sil.inner[k][i];
    rasterFan(t, clip, n);
    ++drawn;
  }
  return drawn;
}

namespace {

/// out[x] = kind[x] == want ? z[x] : other, for x < n. With SSE2 sixteen
/// pixels at a time (the compiler does not vectorize a float select on a
/// byte's test).
void selectByKind(const uint8_t* __restrict kind, const float* __restrict z, uint8_t want,
                  float other, float* __restrict out, int n) noexcept {
  int x = 0;
#if defined(__SSE2__)
  const __m128i w = _mm_set1_epi8(char(want));
  const __m128 o = _mm_set1_ps(other);
  for (; x + 16 <= n; x += 16) {
    const __m128i m8 = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(kind + x)), w);
    const __m128i m16[2] = {_mm_unpacklo_epi8(m8, m8), _mm_unpackhi_epi8(m8, m8)};
    for (int h = 0; h < 2; ++h)
      for (int q = 0; q < 2; ++q) {
        const __m128 m = _mm_castsi128_ps(q == 0 ? _mm_unpacklo_epi16(m16[h], m16[h])
                                                 : _mm_unpackhi_epi16(m16[h], m16[h]));
        const int i = x + 8 * h + 4 * q;
        _mm_storeu_ps(out + i, _mm_or_ps(_mm_and_ps(m, _mm_loadu_ps(z + i)), _mm_andnot_ps(m, o)));
      }
  }
#endif
  for (; x < n; ++x) out[x] = kind[x] == want ? z[x] : other;
}

}  // namespace

void BlockGrid::reserve(int w, int h) {
  const size_t pixels = size_t(w) * size_t(h);
  z.reserve(pixels);
  kind.reserve(pixels);
  rowMin.reserve(pixels);
  hitMin.reserve(pixels);
}

void BlockGrid::build(const SavedFrame& f, int blockSize, ThreadPool& pool) {
  k = blockSize;
  width = f.width;
  height = f.height;
  cols = (width + k - 1) / k;
  rows = (height + k - 1) / k;
  // Each pixel's hit depth dilated to the nearest hit of its 3x3
  // neighbourhood (separably): a flat rectangle at its own centre's depth
  // would lie behind a sloped surface over half its footprint, and a
  // surface may reach into a miss pixel's footprint at a silhouette.
  const size_t pixels = size_t(width) * size_t(height);
  rowMin.resize(pixels);
  hitMin.resize(pixels);
  z.resize(size_t(cols) * rows);
  kind.resize(size_t(cols) * rows);
  float* h = hitMin.data();
  // Pass 1, per pixel row: the undilated hit depths (in hitMin), then
  // their minimum along the row (rowMin). Plain loops over shifted rows,
  // so that the compiler vectorizes them.
  pool.runSplit(height, [&](int y0, int y1) {
    for (int y = y0; y < y1; ++y) {
      float* in = h + size_t(y) * width;
      const size_t i0 = size_t(y) * width;
      selectByKind(f.kind.data() + i0, f.z.data() + i0, kHit, HUGE_VALF, in, width);
      float* out = rowMin.data() + i0;
      out[0] = width > 1 ? std::min(in[0], in[1]) : in[0];
      for (int x = 1; x + 1 < width; ++x)
        out[x] = std::min(std::min(in[x - 1], in[x]), in[x + 1]);
      if (width > 1) out[width - 1] = std::min(in[width - 2], in[width - 1]);
    }
  });
  // Where the saved frame's far plane cut the box, its misses saw nothing
  // beyond that plane (their saved z, Renderer::PolyFrame::missZ): they
  // are drawn as rectangles at it, so a new ray that crosses it starts
  // there instead of being ruled out.
  const uint8_t miss = f.farCut ? kHit : kMiss;
  // Pass 2, per block row: the column minimum of its pixel rows (into
  // hitMin, which pass 1 no longer reads), then its blocks.
  pool.runSplit(rows, [&](int r0, int r1) {
    for (int y = r0 * k; y < std::min(r1 * k, height); ++y) {
      const float* mid = rowMin.data() + size_t(y) * width;
      const float* lo = y > 0 ? mid - width : mid;
      const float* hi = y + 1 < height ? mid + width : mid;
      float* out = h + size_t(y) * width;
      for (int x = 0; x < width; ++x) out[x] = std::min(std::min(lo[x], mid[x]), hi[x]);
    }
    if (k == 1) {
      for (size_t i = size_t(r0) * width; i < size_t(r1) * width; ++i) {
        const bool hit = h[i] < HUGE_VALF;
        kind[i] = hit ? uint8_t(kHit) : f.kind[i] == kNoBox ? uint8_t(kNoBox) : miss;
        z[i] = hit ? h[i] : f.z[i];
      }
      return;
    }
    buildBlocks(f, r0, r1, miss);
  });
}

void BlockGrid::buildBlocks(const SavedFrame& f, int r0, int r1, uint8_t miss) {
  for (int r = r0; r < r1; ++r) {
    int c0 = 0;  // blocks [0, c0) done by the default-block path below
    if (k == 2 && 2 * r + 1 < height) {
      // The default block, whole, in chunks of a row pair: each pixel
      // column's nearest hit and farthest miss, then each pair of columns
      // (plain loops that the compiler vectorizes; min and max are exact,
      // so the order does not matter).
      constexpr int kChunk = 128;  // blocks
      const int whole = width / 2;
      for (int cb = 0; cb < whole; cb += kChunk) {
        const int n = std::min(kChunk, whole - cb);
        const size_t i0 = size_t(2 * r) * width + size_t(2 * cb), i1 = i0 + width;
        const float* __restrict h0 = hitMin.data() + i0;
        const float* __restrict h1 = hitMin.data() + i1;
        float hitCol[2 * kChunk], missCol[2 * kChunk], miss1[2 * kChunk];
        selectByKind(f.kind.data() + i0, f.z.data() + i0, kMiss, -HUGE_VALF, missCol, 2 * n);
        selectByKind(f.kind.data() + i1, f.z.data() + i1, kMiss, -HUGE_VALF, miss1, 2 * n);
        for (int x = 0; x < 2 * n; ++x) {
          hitCol[x] = std::min(h0[x], h1[x]);
          missCol[x] = std::max(missCol[x], miss1[x]);
        }
        float* __restrict bz = z.data() + size_t(r) * cols + size_t(cb);
        uint8_t* __restrict bk = kind.data() + size_t(r) * cols + size_t(cb);
        for (int c = 0; c < n; ++c) {
          const float zHit = std::min(hitCol[2 * c], hitCol[2 * c + 1]);
          const float zMiss = std::max(missCol[2 * c], missCol[2 * c + 1]);
          const bool isHit = zHit < HUGE_VALF, isMiss = zMiss > -HUGE_VALF;
          bk[c] = isHit ? uint8_t(kHit) : isMiss ? miss : uint8_t(kNoBox);
          bz[c] = isHit ? zHit : isMiss ? zMiss : 1.0f;
        }
      }
      c0 = whole;
    }
    for (int c = c0; c < cols; ++c) {
      float zHit = HUGE_VALF, zMiss = -HUGE_VALF;
      const int yEnd = std::min((r + 1) * k, height), xEnd = std::min((c + 1) * k, width);
      for (int y = r * k; y < yEnd; ++y)
        for (int x = c * k; x < xEnd; ++x) {
          const size_t i = size_t(y) * width + x;
          zHit = std::min(zHit, hitMin[i]);
          if (f.kind[i] == kMiss) zMiss = std::max(zMiss, f.z[i]);
        }
      const size_t b = size_t(r) * cols + c;
      if (zHit < HUGE_VALF) {
        kind[b] = kHit;
        z[b] = zHit;
      } else if (zMiss > -HUGE_VALF) {
        kind[b] = miss;
        z[b] = zMiss;
      } else {
        kind[b] = kNoBox;
        z[b] = 1.0f;
      }
    }
  }
}

bool SurfaceStart::seen(const glm::dvec3& p, int level) const noexcept {
  // In float: a 4x4 transform and four lookups per ray, where double
  // glm code cost several times more; window units keep float exact
  // enough (z in [0, 1]; a pixel coordinate of 4096 is spaced 5e-4 pixel
  // apart, one of ISC_MAX_VIEWPORT, 16384, 2e-3: under the band's
  // hundredth of a pixel below).
  const glm::vec4 c = prevIndexToClipF * glm::vec4(glm::vec3(p), 1.0f);
  if (!(c.w > 0.0f)) return false;
  const float inv = 1.0f / c.w;
  const float px = (c.x * inv + 1.0f) * 0.5f * float(width);
  const float py = (c.y * inv + 1.0f) * 0.5f * float(height);
  const float pz = 0.5f * c.z * inv + 0.5f;
  if (!(pz >= 0.0f)) return false;  // before the saved frame's near plane
  // In a silhouette edge's wedge (a hundredth of a pixel wider, against
  // rounding at its inner side).
  constexpr float band = float(kSilhouetteBand) + 0.01f;
  for (int k = 0; k < silhouetteCount; ++k) {
    const SilhouetteEdge& e = silhouette[k];
    const float dx = px - e.x, dy = py - e.y;
    const float along = dx * e.ux + dy * e.uy;
    if (dx * e.nx + dy * e.ny < band && along > -band && along < e.len + band) return false;
  }
  // The four pixel centres around (px, py); truncation is floor here.
  if (!(px >= 0.5f && py >= 0.5f && px < float(width) - 0.5f &&
        py < float(height) - 0.5f))
    return false;
  const size_t i = size_t(py - 0.5f) * size_t(width) + size_t(px - 0.5f);
  const size_t idx[4] = {i, i + 1, i + size_t(width), i + size_t(width) + 1};
  // In front of each one's hit, dilated as the mesh is (or else the mesh
  // could put a pixel's shadow where this test says "seen").
  for (size_t j : idx)
    if (prevKind[j] == kNoBox || !(pz < prevZ[j]) || !(pz < prevHitNear[j]))
      return false;
  // A block's rectangle lies at the nearest of its pixels' dilated hits,
  // which may be nearer than the four above: behind it, the mesh's fronts
  // no longer bound where the ray leaves seen space (docs/bsurf.md).
  if (blockZ) {
    const size_t b = size_t(py) / size_t(blockK) * size_t(blockCols) + size_t(px) / size_t(blockK);
    if (blockKind[b] == kNoBox || !(pz < blockZ[b])) return false;
  }
  if (prevLevel && level >= 0)
    for (size_t j : idx) {
      const uint16_t code = prevLevel[j];
      if (code == kNoLevel) return false;
      int saved = code & 0xFF;
      if (code >> 8) {
        const float hole = prevHoleZ[j];
        if (!(hole == hole)) return false;  // no depth to tell the parts by
        if (pz > hole) saved = (code >> 8) - 1;
      }
      if (saved != level) return false;
    }
  return true;
}

bool SurfaceStart::movesAway(const Ray& ray) const noexcept {
  // Saved clip z and w at the origin (a, c) and their rates along d (b,
  // e): z/w = (a + b t) / (c + e t) has the derivative's sign of
  // b c - a e at every t, so it grows along the whole ray where w > 0.
  const glm::mat4& m = prevIndexToClipF;
  const float o[3] = {float(ray.o[0]), float(ray.o[1]), float(ray.o[2])};
  const float d[3] = {float(ray.d[0]), float(ray.d[1]), float(ray.d[2])};
  float a = m[3][2], c = m[3][3], b = 0.0f, e = 0.0f;
  for (int k = 0; k < 3; ++k) {
    a += m[k][2] * o[k];
    c += m[k][3] * o[k];
    b += m[k][2] * d[k];
    e += m[k][3] * d[k];
  }
  // Clearly positive: float rounding must not decide it.
  return b * c - a * e > 1e-4f * (std::fabs(b * c) + std::fabs(a * e));
}

bool SurfaceStart::allRaysMoveAway(const glm::dmat4& m, int w, int h) const noexcept {
  const glm::dmat4 inv = inverseScaled(m);
  for (int corner = 0; corner < 4; ++corner) {
    // Pixel centres span NDC [-1 + 1/w, 1 - 1/w] (and likewise in y).
    const double x = ((corner & 1) ? 1.0 : -1.0) * (1.0 - 1.0 / w);
    const double y = ((corner & 2) ? 1.0 : -1.0) * (1.0 - 1.0 / h);
    const glm::dvec4 hn = inv * glm::dvec4(x, y, -1.0, 1.0), hf = inv * glm::dvec4(x, y, 1.0, 1.0);
    if (!(hn.w > 0.0) || !(hf.w > 0.0)) return false;
    const glm::dvec3 pn = glm::dvec3(hn) / hn.w, d = glm::dvec3(hf) / hf.w - pn;
    Ray r{};
    for (int a = 0; a < 3; ++a) {
      r.o[a] = pn[a];
      r.d[a] = d[a];
    }
    if (!std::isfinite(glm::dot(d, d)) || !movesAway(r)) return false;
  }
  return true;
}

bool SurfaceStart::startT(int x, int y, const Ray& ray, double& t,
                          int entryLevel) const noexcept {
  t = -HUGE_VAL;
  // Unseen space, nearer than anything drawn, or near where a surface
  // meets the box (the saved ray may have entered on its other side):
  // from the entry.
  const size_t i = size_t(y) * size_t(width) + size_t(x);
  if (entersNearerThanDrawn(x, y, ray)) return true;
  // An entry on a face the saved frame saw from the front is seen, as for
  // the quick rule-out. If it lies behind the mesh, the ray crossed a
  // drawn front before it (it cannot have come from beyond the saved far
  // plane: entryMayBeUnseen is set only when every ray moves away from
  // the saved eye), so the start below is still at most the entry
  // (docs/bsurf.md).
  if (!entryOnSeenFace(i)) {
    const glm::dvec3 entry(ray.o[0] + ray.tEnter * ray.d[0], ray.o[1] + ray.tEnter * ray.d[1],
                           ray.o[2] + ray.tEnter * ray.d[2]);
    if (!seen(entry, entryLevel) || (contour && contour->marked(entry))) return true;
  }
  const float zs = nearest(i);
  if (!(zs < 1.0f)) return false;  // only seen-empty space along the ray
  const double ts = tBefore(x, y, zs, ray) - margin;
  if (std::isfinite(ts)) t = ts;
  return true;
}

}  // namespace isc
