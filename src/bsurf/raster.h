/// \file raster.h
/// \brief The CPU polygon backend: convex polygons in clip space, clipped to
/// the near and far planes like OpenGL, rasterized at pixel centres into
/// a nearest (depth test LESS) and/or farthest (GREATER) window-z buffer.
///
/// Coverage is inclusive on edges and reaches kEdgeSlack past them, so
/// polygons sharing an edge or a vertex leave no crack even where rounding
/// puts a pixel centre on it a hair outside each (a pixel centre on the
/// edge is covered by all; for a min or max buffer that is harmless). Arithmetic is in double: at
/// ISC_MAX_VIEWPORT (16384) an edge test rounds to about 1e-8 pixel, far
/// below kEdgeSlack.
#pragma once

#include <glm/glm.hpp>

namespace isc {

/// How far (in pixels, within a factor of sqrt 2) coverage reaches past
/// each edge: far above the rounding of the edge tests, far below a pixel.
constexpr double kEdgeSlack = 1e-6;

/// Window-z buffers of width x height, row 0 at the bottom (as
/// glReadPixels). Either may be null. Cleared by the caller: near to +inf
/// or 1, far to -inf or 0.
struct DepthTarget {
  float* nearZ = nullptr;
  float* farZ = nullptr;
  int width = 0, height = 0;
  int yBegin = 0, yEnd = 0;  // only rows [yBegin, yEnd) are written
};

/// A target of nearZ alone, every row written.
inline DepthTarget nearTarget(float* nearZ, int width, int height) noexcept {
  DepthTarget t;
  t.nearZ = nearZ;
  t.width = width;
  t.height = height;
  t.yEnd = height;
  return t;
}

/// Keeps the part of the convex polygon in[0..n) where dot(plane, v) >= 0
/// (Sutherland-Hodgman) in out, which needs room for n + 1 vertices;
/// returns its vertex count.
int clipPolygon(const glm::dvec4* in, int n, const glm::dvec4& plane,
                glm::dvec4* out) noexcept;

/// Rasterizes the convex polygon clip[0..n) (n <= 4, clip-space xyzw),
/// clipped to -w <= z <= w. Window z = 0.5 z/w + 0.5; window x = (x/w + 1)
/// width / 2. keep > 0 draws it only if, clipped, it turns
/// counter-clockwise on screen (x right, y up), keep < 0 only if
/// clockwise, 0 either way (back-face culling, as OpenGL culls after
/// clipping). Returns the number of pixels written.
int rasterPolygon(const DepthTarget& target, const glm::dvec4* clip,
                  int n, int keep = 0) noexcept;

/// The same for a convex polygon already in window coordinates (in front
/// of the eye and between the near and far planes).
int rasterWindowPolygon(const DepthTarget& target, const glm::dvec3* win,
                        int n) noexcept;

/// Window coordinates of a clip-space point with w > 0.
inline glm::dvec3 toWindow(const DepthTarget& t, const glm::dvec4& p) noexcept {
  const double inv = 1.0 / p.w;
  return glm::dvec3((p.x * inv + 1.0) * 0.5 * t.width,
                    (p.y * inv + 1.0) * 0.5 * t.height, 0.5 * p.z * inv + 0.5);
}

/// Whether a clip-space point needs no clipping: strictly between the near
/// and far planes (so in front of the eye).
inline bool insideDepth(const glm::dvec4& p) noexcept {
  return p.z > -p.w && p.z < p.w;
}

}  // namespace isc
