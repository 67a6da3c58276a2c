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

int rasterTriangle(const DepthTarget& t, glm::dvec3 a, glm::dvec3 b,
                   glm::dvec3 c) noexcept {
  double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (!(area != 0.0) || !std::isfinite(area)) return 0;
  if (area < 0.0) {
    std::swap(b, c);
    area = -area;
  }
  const double minX = std::min({a.x, b.x, c.x}), maxX = std::max({a.x, b.x, c.x});
  const double minY = std::min({a.y, b.y, c.y}), maxY = std::max({a.y, b.y, c.y});
  // Pixel x is sampled at x + 0.5.
  const int x0 = int(std::max(0.0, std::ceil(minX - 0.5)));
  const int x1 = int(std::min(double(t.width - 1), std::floor(maxX - 0.5)));
  const int y0 = int(std::max(double(t.yBegin), std::ceil(minY - 0.5)));
  const int y1 = int(std::min(double(t.yEnd - 1), std::floor(maxY - 0.5)));
  if (x0 > x1 || y0 > y1) return 0;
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
  int written = 0;
  for (int i = 1; i + 1 < n; ++i)
    written += rasterTriangle(t, win[0], win[i], win[i + 1]);
  return written;
}

}  // namespace isc
