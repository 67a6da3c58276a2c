/// \file spans.cpp
#include "render/spans.h"

#include <algorithm>
#include <cmath>

namespace isc {

void screenSpans(const glm::dmat4& indexToClip, const glm::dvec3& lo, const glm::dvec3& hi,
                 int w, int h, int* spans, int* inner) {
  glm::dvec2 pts[8];
  bool inDepth = true;
  if (inner) std::fill(inner, inner + 2 * size_t(h), 0);
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p = indexToClip * glm::dvec4((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y,
                                                  (c & 4) ? hi.z : lo.z, 1.0);
    if (!(p.w > 1e-12 * (std::fabs(p.x) + std::fabs(p.y) + std::fabs(p.z))) ||
        !std::isfinite(p.x / p.w) || !std::isfinite(p.y / p.w)) {
      for (int y = 0; y < h; ++y) {
        spans[2 * y] = 0;
        spans[2 * y + 1] = w;
      }
      return;
    }
    inDepth &= std::fabs(p.z) <= p.w;
    pts[c] = glm::dvec2((p.x / p.w + 1.0) * 0.5 * w, (p.y / p.w + 1.0) * 0.5 * h);
  }
  // Convex hull (monotone chain), counter-clockwise.
  std::sort(pts, pts + 8, [](const glm::dvec2& a, const glm::dvec2& b) {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
  });
  glm::dvec2 hull[16];
  int n = 0;
  auto cross = [](const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
  };
  for (int i = 0; i < 8; ++i) {
    while (n >= 2 && cross(hull[n - 2], hull[n - 1], pts[i]) <= 0.0) --n;
    hull[n++] = pts[i];
  }
  for (int i = 6, lower = n + 1; i >= 0; --i) {
    while (n >= lower && cross(hull[n - 2], hull[n - 1], pts[i]) <= 0.0) --n;
    hull[n++] = pts[i];
  }
  --n;  // the last point repeats the first
  if (n < 1) n = 1;
  for (int y = 0; y < h; ++y) {
    const double lo = y + 0.5 - 1.5, hi = y + 0.5 + 1.5;
    double x0 = HUGE_VAL, x1 = -HUGE_VAL;
    for (int i = 0; i < n; ++i) {
      const glm::dvec2 a = hull[i], b = hull[(i + 1) % n];
      if (a.y >= lo && a.y <= hi) {
        x0 = std::min(x0, a.x);
        x1 = std::max(x1, a.x);
      }
      for (double yl : {lo, hi})
        if ((a.y - yl) * (b.y - yl) < 0.0) {
          const double x = a.x + (b.x - a.x) * (yl - a.y) / (b.y - a.y);
          x0 = std::min(x0, x);
          x1 = std::max(x1, x);
        }
    }
    if (!(x0 <= x1)) {
      spans[2 * y] = spans[2 * y + 1] = 0;
      continue;
    }
    // Pixel x is traced when its centre x + 0.5 may lie in [x0, x1].
    spans[2 * y] = int(std::max(0.0, std::min(double(w), std::floor(x0 - 0.5) - 1.0)));
    spans[2 * y + 1] =
        int(std::max(0.0, std::min(double(w), std::ceil(x1 - 0.5) + 2.0)));
  }
  if (!inner || !inDepth || n < 3) return;
  // Inside means 1.5 pixels to the left of every counter-clockwise edge;
  // on the centre line of row y each edge bounds x from one side.
  for (int y = 0; y < h; ++y) {
    const double yc = y + 0.5;
    double x0 = 0.0, x1 = w;
    for (int i = 0; i < n && x0 < x1; ++i) {
      const glm::dvec2 a = hull[i], e = hull[(i + 1) % n] - a;
      const double len = std::sqrt(e.x * e.x + e.y * e.y);
      // left of the edge by 1.5: e.x (yc - a.y) - e.y (x - a.x) >= 1.5 len
      const double c = e.x * (yc - a.y) - 1.5 * len;
      if (e.y == 0.0) {
        if (!(c >= 0.0)) x1 = x0;
      } else if (e.y > 0.0) {
        x1 = std::min(x1, a.x + c / e.y);
      } else {
        x0 = std::max(x0, a.x + c / e.y);
      }
    }
    if (!(x0 < x1)) continue;
    // Pixels whose centres x + 0.5 lie in [x0, x1].
    const int ix0 = int(std::ceil(x0 - 0.5)), ix1 = int(std::floor(x1 - 0.5)) + 1;
    if (ix0 >= ix1) continue;
    inner[2 * y] = std::max(ix0, 0);
    inner[2 * y + 1] = std::min(ix1, w);
  }
}

}  // namespace isc
