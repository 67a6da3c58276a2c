/// \file bsurf.cpp
#include "bsurf/bsurf.h"

#include <algorithm>
#include <cmath>

namespace isc {

glm::dmat4 fitDepthToBox(const glm::dmat4& m, const int dims[3]) {
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (int c = 0; c < 8; ++c) {
    const glm::dvec4 p = m * glm::dvec4((c & 1) ? dims[0] - 1 : 0,
                                        (c & 2) ? dims[1] - 1 : 0,
                                        (c & 4) ? dims[2] - 1 : 0, 1.0);
    if (!(p.w > 0.0)) {
      lo = -1.0;  // a corner at or behind the eye: keep the camera's near
      continue;
    }
    lo = std::min(lo, p.z / p.w);
    hi = std::max(hi, p.z / p.w);
  }
  lo = std::max(lo, -1.0);
  hi = std::min(hi, 1.0);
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
  return r;
}

void BlockGrid::build(const SavedFrame& f, int blockSize) {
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
  for (int y = 0; y < height; ++y) {
    const size_t row = size_t(y) * width;
    for (int x = 0; x < width; ++x) {
      float m = HUGE_VALF;
      for (int xx = std::max(0, x - 1); xx <= std::min(width - 1, x + 1); ++xx)
        if (f.kind[row + xx] == kHit) m = std::min(m, f.z[row + xx]);
      rowMin[row + x] = m;
    }
  }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      float m = HUGE_VALF;
      for (int yy = std::max(0, y - 1); yy <= std::min(height - 1, y + 1); ++yy)
        m = std::min(m, rowMin[size_t(yy) * width + x]);
      hitMin[size_t(y) * width + x] = m;
    }
  z.assign(size_t(cols) * rows, 0.0f);
  kind.assign(size_t(cols) * rows, kNoBox);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      float zHit = HUGE_VALF, zMiss = -HUGE_VALF;
      for (int y = r * k; y < std::min((r + 1) * k, height); ++y)
        for (int x = c * k; x < std::min((c + 1) * k, width); ++x) {
          const size_t i = size_t(y) * width + x;
          zHit = std::min(zHit, hitMin[i]);
          if (f.kind[i] == kMiss) zMiss = std::max(zMiss, f.z[i]);
        }
      const size_t b = size_t(r) * cols + c;
      if (zHit < HUGE_VALF) {
        kind[b] = kHit;
        z[b] = zHit;
      } else if (zMiss > -HUGE_VALF) {
        kind[b] = kMiss;
        z[b] = zMiss;
      }
    }
}

bool SurfaceStart::seen(const glm::dvec3& p) const noexcept {
  const glm::dvec4 c = prevIndexToClip * glm::dvec4(p, 1.0);
  if (!(c.w > 0.0)) return false;
  const double px = (c.x / c.w + 1.0) * 0.5 * width;
  const double py = (c.y / c.w + 1.0) * 0.5 * height;
  const double pz = 0.5 * c.z / c.w + 0.5;
  // The four pixel centres around (px, py).
  const double fx = std::floor(px - 0.5), fy = std::floor(py - 0.5);
  if (!(fx >= 0.0 && fy >= 0.0 && fx + 1.0 < width && fy + 1.0 < height))
    return false;
  const size_t i = size_t(fy) * size_t(width) + size_t(fx);
  const size_t idx[4] = {i, i + 1, i + size_t(width), i + size_t(width) + 1};
  for (size_t j : idx)
    if (prevKind[j] == kNoBox || !(pz < double(prevZ[j]))) return false;
  return true;
}

bool SurfaceStart::apply(int x, int y, Ray& ray) const noexcept {
  const glm::dvec3 o(ray.o[0], ray.o[1], ray.o[2]);
  const glm::dvec3 d(ray.d[0], ray.d[1], ray.d[2]);
  if (!seen(o + ray.tEnter * d)) return true;  // unseen space: from entry
  const float zs = nearest(size_t(y) * size_t(width) + size_t(x));
  if (!(zs < 1.0f)) return false;  // only seen-empty space along the ray
  const double t = tAt(x, y, zs, ray) - margin;
  if (!std::isfinite(t)) return true;
  ray.tStart = std::max(ray.tEnter, t);
  return ray.tStart < ray.tExit;
}

}  // namespace isc
