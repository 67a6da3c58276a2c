/// \file raster.cpp
#include "bsurf/raster.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace isc {

namespace {

/// The pixels whose centres (x + 0.5, y + 0.5) may lie in [minX, maxX] x
/// [minY, maxY], clamped to the target; false if none. Conversions stand
/// in for floor and ceil (library calls without SSE4.1) once clamped to
/// the non-negative range, where truncation is floor.
bool pixelBox(const DepthTarget& t, double minX, double maxX, double minY,
              double maxY, int& x0, int& x1, int& y0, int& y1) noexcept {
  if (!(maxX >= 0.5 && minX <= t.width - 0.5 && maxY >= t.yBegin + 0.5 &&
        minY <= t.yEnd - 0.5))
    return false;  // also NaN
  const double lx = std::max(minX - 0.5, 0.0), hx = std::min(maxX - 0.5, t.width - 1.0);
  const double ly = std::max(minY - 0.5, double(t.yBegin));
  const double hy = std::min(maxY - 0.5, t.yEnd - 1.0);
  x0 = int(lx);
  x0 += double(x0) < lx;  // ceil
  y0 = int(ly);
  y0 += double(y0) < ly;
  x1 = int(hx);
  y1 = int(hy);
  return x0 <= x1 && y0 <= y1;
}

}  // namespace

int clipPolygon(const glm::dvec4* in, int n, const glm::dvec4& plane,
                glm::dvec4* out) noexcept {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const glm::dvec4& a = in[i];
    const glm::dvec4& b = in[(i + 1) % n];
    const double da = glm::dot(plane, a), db = glm::dot(plane, b);
    if (da >= 0.0) out[m++] = a;
    if ((da >= 0.0) != (db >= 0.0)) out[m++] = a + (da / (da - db)) * (b - a);
  }
  return m;
}

int rasterPolygon(const DepthTarget& t, const glm::dvec4* clip,
                  int n, int keep) noexcept {
  glm::dvec4 bufA[8], bufB[8];
  bool inside = true;  // the common case: nothing to clip
  for (int i = 0; i < n; ++i) inside &= insideDepth(clip[i]);
  const glm::dvec4* poly = clip;
  if (!inside) {
    n = clipPolygon(clip, n, glm::dvec4(0.0, 0.0, 1.0, 1.0), bufA);  // near
    if (n < 3) return 0;
    n = clipPolygon(bufA, n, glm::dvec4(0.0, 0.0, -1.0, 1.0), bufB);  // far
    if (n < 3) return 0;
    poly = bufB;
  }
  glm::dvec3 win[8];
  for (int i = 0; i < n; ++i) {
    if (!(poly[i].w > 0.0)) return 0;  // only where z = w = 0: the eye itself
    win[i] = toWindow(t, poly[i]);
  }
  if (keep != 0) {
    double area = 0.0;
    for (int i = 0; i < n; ++i)
      area += win[i].x * win[(i + 1) % n].y - win[(i + 1) % n].x * win[i].y;
    if (keep > 0 ? !(area > 0.0) : !(area < 0.0)) return 0;
  }
  return rasterWindowPolygon(t, win, n);
}

/// Polygons whose box is narrower than this (pixels) scan it whole.
constexpr int kSpanMinWidth = 4;
/// How far (pixels) a row's span reaches past its edges' bounds.
constexpr double kSpanPad = 0.25;

namespace {

/// The vertex after i of a polygon of n.
template <class N>
int nextVertex(int i, N n) noexcept {
  return i + 1 == int(n) ? 0 : i + 1;
}

/// rasterWindowPolygon for n vertices, an int or, for the bounding
/// surface's quads, std::integral_constant<int, 4>: its loops then unroll,
/// with the same arithmetic in the same order (the same pixels and z).
template <class N>
int rasterFromNearest(const DepthTarget& t, const glm::dvec3* win, N n, double cx,
                      double cy) noexcept;

template <class N>
int rasterConvex(const DepthTarget& t, const glm::dvec3* win, N n,
                 bool fromNearest = false) noexcept {
  // Most polygons of a bounding surface are slivers between neighbours of
  // nearly equal depth: reject those covering no pixel centre at once.
  double minX = win[0].x, maxX = win[0].x, minY = win[0].y, maxY = win[0].y;
  for (int i = 1; i < n; ++i) {
    minX = std::min(minX, win[i].x);
    maxX = std::max(maxX, win[i].x);
    minY = std::min(minY, win[i].y);
    maxY = std::max(maxY, win[i].y);
  }
  int x0, x1, y0, y1;
  const double slack = 2.0 * kEdgeSlack;
  if (!pixelBox(t, minX - slack, maxX + slack, minY - slack, maxY + slack, x0, x1, y0, y1))
    return 0;
  // The depth plane below is formed and evaluated from the first vertex,
  // which must lie by the pixels (the polygon's box, clamped to the
  // target), as it nearly always does. One clipped at the near plane where
  // w is nearly 0 lies 1e15 pixels away, and z from there is a sum of
  // terms of 1e15 (a PARC face's z came out 0 instead of 0.37: reliability
  // finding 64): the polygon then starts at the vertex nearest the pixels.
  if (!fromNearest && !(win[0].x >= x0 - 1.0 && win[0].x <= x1 + 2.0 &&
                        win[0].y >= y0 - 1.0 && win[0].y <= y1 + 2.0))
    return rasterFromNearest(t, win, n, 0.5 * (x0 + x1) + 0.5, 0.5 * (y0 + y1) + 0.5);
  // One convex polygon, not a fan of triangles: one setup, one scan. Its
  // orientation from the shoelace sum; the depth plane from the larger of
  // two triangles (a planar polygon has window z affine in x and y).
  double area = 0.0;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3& a = win[i];
    const glm::dvec3& b = win[nextVertex(i, n)];
    area += a.x * b.y - b.x * a.y;
  }
  if (!(area != 0.0) || !std::isfinite(area)) return 0;
  const double sign = area > 0.0 ? 1.0 : -1.0;
  auto cross = [&](const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  };
  int pb = 1, pc = 2;
  double best = std::fabs(cross(win[0], win[1], win[2]));
  for (int i = 2; i + 1 < n; ++i) {
    const double ar = std::fabs(cross(win[0], win[i], win[i + 1]));
    if (ar > best) {
      best = ar;
      pb = i;
      pc = i + 1;
    }
  }
  if (!(best > 0.0)) return 0;
  const glm::dvec3 &a = win[0], &b = win[pb], &c = win[pc];
  const double det = cross(a, b, c);
  const double dzdx = ((b.z - a.z) * (c.y - a.y) - (c.z - a.z) * (b.y - a.y)) / det;
  const double dzdy = ((c.z - a.z) * (b.x - a.x) - (b.z - a.z) * (c.x - a.x)) / det;
  double ex[8], ey[8], ec[8];  // edge i: ex * x + ey * y + ec >= 0 inside
  for (int i = 0; i < n; ++i) {
    const glm::dvec3& p = win[i];
    const glm::dvec3& q = win[nextVertex(i, n)];
    ex[i] = -(q.y - p.y) * sign;
    ey[i] = (q.x - p.x) * sign;
    // Widened by the slack: a pixel centre on a vertex or edge shared by
    // several polygons must not fall outside all of them by rounding.
    ec[i] = -(ex[i] * p.x + ey[i] * p.y) + kEdgeSlack * (std::fabs(ex[i]) + std::fabs(ey[i]));
  }
  // Each row scans only the pixels near its span, not the whole box (a
  // wall seen at an angle is a long sliver across it): edge i bounds px
  // from below (ex > 0) or above (ex < 0) at -(ey py + ec) / ex. The
  // per-pixel test below still decides coverage, so the span only has to
  // contain every pixel it accepts. An edge narrows it only where
  // 32 eps mag < |ex| / 4 (not nearly horizontal, no huge coordinates):
  // then the bound and the test's own sum each round by less than 3 eps
  // mag / |ex| < 0.024 pixel, and widening the span by kSpanPad = 0.25
  // pixel keeps every pixel the test accepts. (A whole pixel of widening
  // tested three pixels a row for the one or two most slivers cover.)
  double invEx[8];
  bool bounds[8];
  const bool narrow = x1 - x0 < kSpanMinWidth;  // not worth narrowing
  for (int i = 0; i < n; ++i) {
    if (narrow) {
      bounds[i] = false;
      continue;
    }
    const double mag = std::fabs(ex[i]) * (x1 + 1.0) + std::fabs(ey[i]) * (y1 + 1.0) +
                       std::fabs(ec[i]);
    bounds[i] = std::isfinite(mag) &&
                32.0 * std::numeric_limits<double>::epsilon() * mag < 0.25 * std::fabs(ex[i]);
    invEx[i] = bounds[i] ? 1.0 / ex[i] : 0.0;
  }
  int written = 0;
  for (int y = y0; y <= y1; ++y) {
    const double py = y + 0.5;
    const size_t row = size_t(y) * size_t(t.width);
    double lo = x0, hi = x1;  // pixel indices (centres at + 0.5)
    for (int i = 0; i < n; ++i) {
      if (!bounds[i]) continue;
      const double at = -(ey[i] * py + ec[i]) * invEx[i] - 0.5;
      if (ex[i] > 0.0) lo = std::max(lo, at - kSpanPad);
      else hi = std::min(hi, at + kSpanPad);
    }
    if (!(lo <= hi)) continue;
    // lo, hi in [x0, x1], so non-negative: truncation is floor.
    int xs = int(lo);
    xs += double(xs) < lo;
    const int xe = int(hi);
    for (int x = xs; x <= xe; ++x) {
      const double px = x + 0.5;
      bool in = true;
      for (int i = 0; i < n; ++i) in &= ex[i] * px + ey[i] * py + ec[i] >= 0.0;
      if (!in) continue;
      const double z = a.z + dzdx * (px - a.x) + dzdy * (py - a.y);
      const float zf = float(std::min(1.0, std::max(0.0, z)));
      if (t.nearZ && zf < t.nearZ[row + x]) t.nearZ[row + x] = zf;
      if (t.farZ && zf > t.farZ[row + x]) t.farZ[row + x] = zf;
      ++written;
    }
  }
  return written;
}

/// rasterConvex of the same polygon starting at its vertex nearest (cx, cy).
template <class N>
__attribute__((noinline)) int rasterFromNearest(const DepthTarget& t, const glm::dvec3* win,
                                                N n, double cx, double cy) noexcept {
  int first = 0;
  double nearest = HUGE_VAL;
  for (int i = 0; i < n; ++i) {
    const double d = std::fabs(win[i].x - cx) + std::fabs(win[i].y - cy);
    if (d < nearest) {
      nearest = d;
      first = i;
    }
  }
  glm::dvec3 rotated[8];
  for (int i = 0, j = first; i < n; ++i, j = nextVertex(j, n)) rotated[i] = win[j];
  return rasterConvex(t, rotated, n, true);
}

}  // namespace

int rasterWindowPolygon(const DepthTarget& t, const glm::dvec3* win,
                        int n) noexcept {
  if (n == 4) return rasterConvex(t, win, std::integral_constant<int, 4>());
  return rasterConvex(t, win, n);
}

}  // namespace isc
