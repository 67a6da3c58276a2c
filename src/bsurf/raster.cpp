/// \file raster.cpp
#include "bsurf/raster.h"

#include <algorithm>
#include <cmath>

namespace isc {

namespace {

/// Keeps the part of poly with dot(plane, v) >= 0 (Sutherland-Hodgman).
int clipAgainst(const glm::dvec4* in, int n, const glm::dvec4& plane,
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

int rasterTriangle(const DepthTarget& t, glm::dvec3 a, glm::dvec3 b,
                   glm::dvec3 c) noexcept {
  double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (!(area != 0.0) || !std::isfinite(area)) return 0;
  if (area < 0.0) {
    std::swap(b, c);
    area = -area;
  }
  int x0, x1, y0, y1;
  if (!pixelBox(t, std::min({a.x, b.x, c.x}), std::max({a.x, b.x, c.x}),
                std::min({a.y, b.y, c.y}), std::max({a.y, b.y, c.y}), x0, x1, y0, y1))
    return 0;
  const double dzdx = ((b.z - a.z) * (c.y - a.y) - (c.z - a.z) * (b.y - a.y)) / area;
  const double dzdy = ((c.z - a.z) * (b.x - a.x) - (b.z - a.z) * (c.x - a.x)) / area;
  // Edge function of edge p->q at point s: >= 0 on the inner side.
  struct Edge {
    double ex, ey, c;  // e(s) = ex * s.x + ey * s.y + c
  };
  auto edge = [](const glm::dvec3& p, const glm::dvec3& q) {
    Edge e;
    e.ex = -(q.y - p.y);
    e.ey = q.x - p.x;
    e.c = -(e.ex * p.x + e.ey * p.y);
    return e;
  };
  const Edge e0 = edge(a, b), e1 = edge(b, c), e2 = edge(c, a);
  int written = 0;
  for (int y = y0; y <= y1; ++y) {
    const double py = y + 0.5, px0 = x0 + 0.5;
    double f0 = e0.ex * px0 + e0.ey * py + e0.c;
    double f1 = e1.ex * px0 + e1.ey * py + e1.c;
    double f2 = e2.ex * px0 + e2.ey * py + e2.c;
    double z = a.z + dzdx * (px0 - a.x) + dzdy * (py - a.y);
    const size_t row = size_t(y) * size_t(t.width);
    for (int x = x0; x <= x1; ++x) {
      if (f0 >= 0.0 && f1 >= 0.0 && f2 >= 0.0) {
        const float zf = float(std::min(1.0, std::max(0.0, z)));
        if (t.nearZ && zf < t.nearZ[row + x]) t.nearZ[row + x] = zf;
        if (t.farZ && zf > t.farZ[row + x]) t.farZ[row + x] = zf;
        ++written;
      }
      f0 += e0.ex;
      f1 += e1.ex;
      f2 += e2.ex;
      z += dzdx;
    }
  }
  return written;
}

}  // namespace

int rasterPolygon(const DepthTarget& t, const glm::dvec4* clip,
                  int n) noexcept {
  glm::dvec4 bufA[8], bufB[8];
  bool inside = true;  // the common case: nothing to clip
  for (int i = 0; i < n; ++i)
    inside &= clip[i].z > -clip[i].w && clip[i].z < clip[i].w;
  const glm::dvec4* poly = clip;
  if (!inside) {
    n = clipAgainst(clip, n, glm::dvec4(0.0, 0.0, 1.0, 1.0), bufA);  // near
    if (n < 3) return 0;
    n = clipAgainst(bufA, n, glm::dvec4(0.0, 0.0, -1.0, 1.0), bufB);  // far
    if (n < 3) return 0;
    poly = bufB;
  }
  glm::dvec3 win[8];
  for (int i = 0; i < n; ++i) {
    const glm::dvec4& p = poly[i];
    if (!(p.w > 0.0)) return 0;  // only where z = w = 0: the eye itself
    const double inv = 1.0 / p.w;
    win[i] = glm::dvec3((p.x * inv + 1.0) * 0.5 * t.width,
                        (p.y * inv + 1.0) * 0.5 * t.height,
                        0.5 * p.z * inv + 0.5);
  }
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
  if (!pixelBox(t, minX, maxX, minY, maxY, x0, x1, y0, y1)) return 0;
  int written = 0;
  for (int i = 1; i + 1 < n; ++i)
    written += rasterTriangle(t, win[0], win[i], win[i + 1]);
  return written;
}

}  // namespace isc
