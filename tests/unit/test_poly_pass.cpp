// The two polygon backends draw the same bounding-surface mesh and PARC
// faces to the same depth: the CPU rasterizer against OpenGL on OSMesa
// (24-bit depth), on several views. Also the rasterizer's own rules.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include "bsurf/bsurf.h"
#include "bsurf/poly_pass.h"
#include "bsurf/raster.h"
#include "render/thread_pool.h"

using namespace isc;

namespace {

const int kDims[3] = {64, 48, 40};

glm::dmat4 view(double azDeg, double elDeg, int w, int h) {
  const glm::dvec3 c(31.5, 23.5, 19.5);
  const double az = glm::radians(azDeg), el = glm::radians(elDeg);
  const glm::dvec3 dir(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
  const glm::dmat4 v = glm::lookAt(c + 150.0 * dir, c, glm::dvec3(0, 0, 1));
  const glm::dmat4 p = glm::perspective(glm::radians(35.0), double(w) / h, 60.0, 260.0);
  return fitDepthToBox(p * v, kDims);
}

/// A saved frame with a smooth surface, a step in it, misses and pixels
/// outside the box.
SavedFrame syntheticFrame(const glm::dmat4& m, int w, int h) {
  SavedFrame f;
  f.width = w;
  f.height = h;
  f.indexToClip = m;
  f.valid = true;
  f.z.resize(size_t(w) * h);
  f.kind.resize(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const double u = (x + 0.5) / w - 0.5, v = (y + 0.5) / h - 0.5;
      if (std::fabs(u) > 0.45 || std::fabs(v) > 0.45) {
        f.kind[i] = kNoBox;
        f.z[i] = 1.0f;
      } else if (u * u + v * v > 0.12) {
        f.kind[i] = kMiss;
        f.z[i] = 1.0f;
      } else {
        f.kind[i] = kHit;
        f.z[i] = float(0.35 + 0.6 * (u * u + v * v) + (x > w / 2 && y > h / 3 ? 0.2 : 0.0));
      }
    }
  return f;
}

// OpenGL (llvmpipe) transforms float vertices with a float matrix: its
// window z is good to about 1e-6 here (a vertex's clip z sums terms a
// hundred times larger, each rounded to 2^-24 relative), which its 24-bit
// buffer then rounds to 2^-24. The CPU computes in double.
const double kDepthTolerance = 4e-6;

struct Comparison {
  size_t both = 0, onlyOne = 0, covered = 0;
  size_t apart = 0;    // both covered, farther apart than kDepthTolerance
  size_t cpuFarther = 0;  // ... with the CPU's depth the farther one
  double maxDiff = 0.0;
};

/// a: the CPU's nearest depth, b: OpenGL's.
Comparison compare(const float* a, const float* b, size_t n) {
  Comparison c;
  for (size_t i = 0; i < n; ++i) {
    const bool ca = a[i] < 1.0f, cb = b[i] < 1.0f;
    if (ca && cb) {
      ++c.both;
      const double d = std::fabs(double(a[i]) - double(b[i]));
      c.maxDiff = std::max(c.maxDiff, d);
      if (d > kDepthTolerance) {
        ++c.apart;
        c.cpuFarther += a[i] > b[i];
      }
    } else if (ca != cb) {
      ++c.onlyOne;
    }
    c.covered += ca || cb;
  }
  return c;
}

/// A view change: the saved view's azimuth and elevation, then the new one's.
using Turn = double[4];

/// For each turn and block size k in {1, 2, 4}: f(grid, m), the block grid
/// of the synthetic saved frame of a w x h view and the map from the saved
/// clip space to the new one.
template <size_t N, class F>
void forEachTurn(const Turn (&turns)[N], int w, int h, ThreadPool& pool, F&& f) {
  for (const Turn& v : turns)
    for (int k : {1, 2, 4}) {
      SCOPED_TRACE(testing::Message() << "view " << v[0] << "," << v[1] << " -> " << v[2] << ","
                                      << v[3] << " k " << k);
      const glm::dmat4 prev = view(v[0], v[1], w, h), next = view(v[2], v[3], w, h);
      const SavedFrame saved = syntheticFrame(prev, w, h);
      BlockGrid grid;
      grid.build(saved, k, pool);
      f(grid, next * glm::inverse(prev), v, k);
    }
}

/// The nearest z per pixel over a CPU pass's buffers.
std::vector<float> nearestZ(const PolyPass& pass, size_t pixels) {
  std::vector<float> z(pass.nearZ(0), pass.nearZ(0) + pixels);
  for (int p = 1; p < pass.parts(); ++p)
    for (size_t i = 0; i < pixels; ++i) z[i] = std::min(z[i], pass.nearZ(p)[i]);
  return z;
}

}  // namespace

// Coverage is inclusive and shared edges leave no crack: two triangles of a
// square cover every pixel centre inside it exactly once or twice, never 0.
TEST(Raster, SharedEdgesLeaveNoCrack) {
  const int w = 32, h = 32;
  std::vector<float> zbuf(size_t(w) * h, 1.0f);
  const DepthTarget t = nearTarget(zbuf.data(), w, h);
  // A rotated square made of 8 fan quads around its centre, in window
  // coordinates through an identity-like clip mapping.
  const glm::dvec2 c(16.2, 15.7);
  for (int k = 0; k < 8; ++k) {
    const double a0 = k * M_PI / 4 + 0.3, a1 = (k + 1) * M_PI / 4 + 0.3;
    const glm::dvec3 win[4] = {{c.x, c.y, 0.5},
                               {c.x + 11 * std::cos(a0), c.y + 11 * std::sin(a0), 0.5},
                               {c.x + 11 * std::cos(0.5 * (a0 + a1)) / std::cos(M_PI / 8),
                                c.y + 11 * std::sin(0.5 * (a0 + a1)) / std::cos(M_PI / 8), 0.5},
                               {c.x + 11 * std::cos(a1), c.y + 11 * std::sin(a1), 0.5}};
    rasterWindowPolygon(t, win, 4);
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = x + 0.5 - c.x, dy = y + 0.5 - c.y;
      if (dx * dx + dy * dy < 10.0 * 10.0) {
        EXPECT_EQ(zbuf[size_t(y) * w + x], 0.5f) << x << "," << y;
      }
    }
}

// Each row scans only the pixels near its span: on random convex quads,
// among them long slivers at every angle, nearly horizontal edges and
// vertices far off screen, a pixel centre farther than 1e-5 pixel inside
// every edge is covered, one farther than that outside an edge is not (an
// independent point-in-polygon test in long double), and the returned
// count is the pixels written.
TEST(Raster, RowSpansCoverExactlyTheInsidePixelCentres) {
  const int w = 61, h = 47;
  std::vector<float> zbuf(size_t(w) * h);
  const DepthTarget t = nearTarget(zbuf.data(), w, h);
  uint32_t seed = 12345;
  auto uniform = [&](double lo, double hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * (seed >> 8) / double(1u << 24);
  };
  int covered = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    // A quad around a centre: a sliver (length up to 4 screens, width down
    // to 1e-3 pixel) or a general convex quad, at any angle; some with an
    // edge turned to within 1e-9 of horizontal, some reaching 1e7 off screen.
    const glm::dvec2 c(uniform(-10, w + 10), uniform(-10, h + 10));
    double angle = uniform(0, 2 * M_PI);
    if (trial % 7 == 0) angle = (trial % 2 ? M_PI : 0.0) + uniform(-1e-9, 1e-9);
    const glm::dvec2 u(std::cos(angle), std::sin(angle)), v(-u.y, u.x);
    const double len = trial % 11 == 0 ? 1e7 : uniform(0.5, 4.0 * w);
    const double wid = trial % 3 == 0 ? uniform(1e-3, 2.0) : uniform(0.5, 30.0);
    const double skew = uniform(-0.4, 0.4);
    glm::dvec3 win[4];
    const double su[4] = {-1, 1, 1 + skew, -1 + skew}, sv[4] = {-1, -1, 1, 1};
    for (int i = 0; i < 4; ++i) {
      const glm::dvec2 p = c + (0.5 * len * su[i]) * u + (0.5 * wid * sv[i]) * v;
      win[i] = glm::dvec3(p.x, p.y, 0.25);
    }
    std::fill(zbuf.begin(), zbuf.end(), 1.0f);
    const int written = rasterWindowPolygon(t, win, 4);
    int count = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool drawn = zbuf[size_t(y) * w + x] < 1.0f;
        count += drawn;
        // Signed distance to each edge, positive inside (either winding).
        long double area = 0;
        for (int i = 0; i < 4; ++i)
          area += (long double)win[i].x * win[(i + 1) % 4].y -
                  (long double)win[(i + 1) % 4].x * win[i].y;
        long double inside = HUGE_VALL;
        for (int i = 0; i < 4; ++i) {
          const glm::dvec3 &a = win[i], &b = win[(i + 1) % 4];
          const long double ex = (long double)b.x - a.x, ey = (long double)b.y - a.y;
          const long double cr = ex * ((long double)(y + 0.5) - a.y) -
                                 ey * ((long double)(x + 0.5) - a.x);
          inside = std::min(inside, (area > 0 ? cr : -cr) / std::sqrt(ex * ex + ey * ey));
        }
        if (inside > 1e-5L) {
          ASSERT_TRUE(drawn) << "trial " << trial << " pixel " << x << "," << y;
        } else if (inside < -1e-5L) {
          ASSERT_FALSE(drawn) << "trial " << trial << " pixel " << x << "," << y;
        }
      }
    ASSERT_EQ(written, count) << "trial " << trial;
    covered += count;
  }
  EXPECT_GT(covered, 100000);  // the quads do reach the screen
}

// Polygons crossing the near or far plane are clipped like OpenGL's.
TEST(Raster, ClipsAtNearAndFar) {
  const int w = 16, h = 16;
  std::vector<float> nearZ(size_t(w) * h, 1.0f), farZ(size_t(w) * h, 0.0f);
  DepthTarget t = nearTarget(nearZ.data(), w, h);
  t.farZ = farZ.data();
  // A quad whose z runs from -2w to +2w across x (clip space, w = 1).
  const glm::dvec4 clip[4] = {{-1, -1, -2, 1}, {1, -1, 2, 1}, {1, 1, 2, 1}, {-1, 1, -2, 1}};
  EXPECT_GT(rasterPolygon(t, clip, 4), 0);
  for (int x = 0; x < w; ++x) {
    const double ndcX = (x + 0.5) / w * 2 - 1, z = 2 * ndcX;
    const bool inside = z > -1 && z < 1;
    EXPECT_EQ(nearZ[8 * w + x] < 1.0f, inside) << x;
    if (inside) {
      EXPECT_NEAR(nearZ[8 * w + x], 0.5 * z + 0.5, 1e-6);
    }
  }
}

// A vertex clipped at the near plane where w is nearly 0 lies 1e15 pixels
// away in window space; the depth plane must still give the pixels near
// the other vertices their z (it came out 0 instead of 0.37 when evaluated
// from the far vertex: reliability finding 64, a PARC face).
TEST(Raster, DepthOfAPolygonWithAVertexFarAway) {
  const int w = 64, h = 64;
  std::vector<float> nearZ(size_t(w) * h, 1.0f), farZ(size_t(w) * h, 0.0f);
  DepthTarget t = nearTarget(nearZ.data(), w, h);
  t.farZ = farZ.data();
  // The triangle of the fuzzer's case, in window coordinates.
  const glm::dvec3 a(-5.6747e15, -3.42805e15, 1.00229), b(39.6602, 50.8311, 0.0),
      c(38.3179, 48.5283, 1.0);
  for (int order = 0; order < 3; ++order) {  // the far vertex first, second, third
    SCOPED_TRACE(order);
    std::fill(nearZ.begin(), nearZ.end(), 1.0f);
    std::fill(farZ.begin(), farZ.end(), 0.0f);
    const glm::dvec3 win[3] = {order == 0 ? a : order == 1 ? c : b,
                               order == 0 ? b : order == 1 ? a : c,
                               order == 0 ? c : order == 1 ? b : a};
    ASSERT_GT(rasterWindowPolygon(t, win, 3), 0);
    int checked = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!(farZ[size_t(y) * w + x] > 0.0f) && !(nearZ[size_t(y) * w + x] < 1.0f)) continue;
        // The plane through the three points, from b and c and the far
        // vertex's direction (it is a point at infinity to double here).
        const double px = x + 0.5, py = y + 0.5;
        const glm::dvec2 u = glm::normalize(glm::dvec2(a.x - b.x, a.y - b.y));
        const glm::dvec2 nrm(u.y, -u.x);
        const double s = glm::dot(glm::dvec2(px - b.x, py - b.y), nrm) /
                         glm::dot(glm::dvec2(c.x - b.x, c.y - b.y), nrm);
        const double along = glm::dot(glm::dvec2(px - b.x, py - b.y), u) -
                             s * glm::dot(glm::dvec2(c.x - b.x, c.y - b.y), u);
        const double z = b.z + s * (c.z - b.z) +
                         along / glm::length(glm::dvec2(a.x - b.x, a.y - b.y)) * (a.z - b.z);
        if (z < 0.0 || z > 1.0) continue;  // clamped by the rasterizer
        EXPECT_NEAR(nearZ[size_t(y) * w + x], z, 1e-6) << x << ", " << y;
        ++checked;
      }
    EXPECT_GT(checked, 5);
  }
}

// fitDepthToBox maps the box's depths onto [0, 1]; with a far pad the far
// plane moves out to the box grown by the pad, so that a mesh front up to
// the margin beyond a ray's exit is drawn (docs/bsurf.md, "The far side
// and the margin"); the near plane stays at the box.
TEST(FitDepth, FarPadMovesOnlyTheFarPlaneOutToTheGrownBox) {
  const double pad = 4.0;
  for (bool ortho : {false, true})
    for (double az : {0.0, 30.0, 135.0, 250.0})
      for (double el : {-89.0, -20.0, 10.0, 60.0}) {
        SCOPED_TRACE(testing::Message() << "ortho " << ortho << " az " << az << " el " << el);
        const glm::dvec3 c(31.5, 23.5, 19.5);
        const double a = glm::radians(az), e = glm::radians(el);
        const glm::dvec3 dir(std::cos(e) * std::sin(a), -std::cos(e) * std::cos(a),
                             std::sin(e));
        const glm::dvec3 up = std::fabs(el) > 80.0 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
        const glm::dmat4 v = glm::lookAt(c + 150.0 * dir, c, up);
        const glm::dmat4 p = ortho ? glm::ortho(-60.0, 60.0, -60.0, 60.0, 60.0, 260.0)
                                   : glm::perspective(glm::radians(35.0), 1.0, 60.0, 260.0);
        auto windowZ = [](const glm::dmat4& m, const glm::dvec3& q) {
          const glm::dvec4 h = m * glm::dvec4(q, 1.0);
          return 0.5 * h.z / h.w + 0.5;
        };
        const glm::dmat4 tight = fitDepthToBox(p * v, kDims);
        const glm::dmat4 padded = fitDepthToBox(p * v, kDims, nullptr, pad);
        double boxNear[2] = {1, 1}, boxFar[2] = {0, 0}, grownFar = 0;
        for (int k = 0; k < 8; ++k) {
          const glm::dvec3 q((k & 1) ? kDims[0] - 1 : 0, (k & 2) ? kDims[1] - 1 : 0,
                             (k & 4) ? kDims[2] - 1 : 0);
          glm::dvec3 g = q;
          for (int i = 0; i < 3; ++i) g[i] += (k >> i & 1) ? pad : -pad;
          for (int f = 0; f < 2; ++f) {
            const double z = windowZ(f ? padded : tight, q);
            boxNear[f] = std::min(boxNear[f], z);
            boxFar[f] = std::max(boxFar[f], z);
          }
          grownFar = std::max(grownFar, windowZ(padded, g));
        }
        EXPECT_NEAR(boxNear[0], 0.0, 1e-5);
        EXPECT_NEAR(boxFar[0], 1.0, 1e-5);
        EXPECT_NEAR(boxNear[1], 0.0, 1e-5);   // the near plane stays at the box
        EXPECT_NEAR(grownFar, 1.0, 1e-5);     // the far plane holds the grown box
        EXPECT_LT(boxFar[1], 1.0 - 1e-3);     // ... beyond the box's far corner
      }
}

// The CPU rasterizer and OpenGL agree on the bounding surface of several
// view changes, within OpenGL's float precision (kDepthTolerance), except
// where a pixel centre lies within rounding of a polygon's edge.
TEST(PolyPass, BackendsAgreeOnTheBoundingSurface) {
  if (!GlPass::available()) GTEST_SKIP() << "built without OSMesa";
  const int w = 96, h = 80;
  ThreadPool pool;
  pool.resize(2);
  PolyPass cpu, gl;
  cpu.resize(w, h, 2, false);
  gl.resize(w, h, 1, false);
  const Turn turns[] = {{30, 20, 35, 25}, {30, 20, 50, 10}, {-20, 40, -10, 35}, {100, 5, 130, -10}};
  forEachTurn(turns, w, h, pool, [&](const BlockGrid& grid, const glm::dmat4& m, const Turn& v, int k) {
    const PolyPass::Result rc = cpu.drawMesh(grid, m, ISC_POLY_CPU, pool);
    const PolyPass::Result rg = gl.drawMesh(grid, m, ISC_POLY_GL, pool);
    EXPECT_EQ(rc.polygons, rg.polygons);
    const std::vector<float> cpuZ = nearestZ(cpu, size_t(w) * h);
    const Comparison c = compare(cpuZ.data(), gl.nearZ(0), cpuZ.size());
    std::printf("view %g,%g -> %g,%g k %d: %zu pixels both, %zu one only, %zu apart (%zu with the CPU "
                "farther), max |dz| %.3g\n",
                v[0], v[1], v[2], v[3], k, c.both, c.onlyOne, c.apart, c.cpuFarther, c.maxDiff);
    EXPECT_GT(c.both, size_t(w) * h / 10);
    EXPECT_LE(c.onlyOne, c.covered / 200 + 2);
    // Only pixel centres within rounding of a steep wall's edge may
    // differ (measured: at most 6 of about 4000 per view).
    EXPECT_LE(c.apart, c.both / 500 + 2);
  });
}

// Each quad of the mesh is drawn from its front only: a ray leaves the
// space the saved frame saw empty through a front, and one that reached a
// back crossed a front first, so the nearest depth is the one of drawing
// both sides (docs/bsurf.md), while turned views skip many walls.
TEST(PolyPass, DrawingFrontsOnlyKeepsTheNearestDepth) {
  const int w = 96, h = 80;
  ThreadPool pool;
  pool.resize(2);
  PolyPass fronts, both;
  fronts.resize(w, h, 2, false);
  both.resize(w, h, 2, false);
  const Turn turns[] = {{30, 20, 35, 25}, {30, 20, 50, 10}, {-20, 40, -10, 35},
                        {100, 5, 130, -10}, {10, -30, 10, -30}};
  forEachTurn(turns, w, h, pool, [&](const BlockGrid& grid, const glm::dmat4& m, const Turn& v, int) {
    const PolyPass::Result rf = fronts.drawMesh(grid, m, ISC_POLY_CPU, pool);
    const PolyPass::Result rb = both.drawMesh(grid, m, ISC_POLY_CPU, pool, true);
    EXPECT_EQ(rf.polygons, rb.polygons);
    EXPECT_EQ(rb.culled, 0u);
    if (v[0] != v[2] || v[1] != v[3]) {
      EXPECT_GT(rf.culled, rf.polygons / 8);
    }
    const std::vector<float> zf = nearestZ(fronts, size_t(w) * h), zb = nearestZ(both, size_t(w) * h);
    size_t covered = 0;
    for (size_t i = 0; i < zb.size(); ++i) {
      ASSERT_EQ(zf[i], zb[i]) << "pixel " << i % w << "," << i / w;
      covered += zb[i] < 1.0f;
    }
    EXPECT_GT(covered, size_t(w) * h / 10);
  });
}

// drawNearCaps marks (window z 0) exactly the pixels whose ray's point on
// the new near plane lies behind the mesh: in the saved viewport, in a hit
// block, at or beyond the block's depth. Checked per pixel, away from
// block edges and within rounding of the depth, on turns that cut the
// near plane through the synthetic surface and one that does not.
TEST(PolyPass, NearCapsCoverThePixelsWhoseNearPointLiesBehindTheMesh) {
  const int w = 96, h = 80;
  ThreadPool pool;
  pool.resize(2);
  PolyPass pass;
  pass.resize(w, h, 2, false);
  const Turn turns[] = {{30, 20, 35, 25}, {30, 20, 120, 20}, {30, 20, 200, 10}, {0, 0, 90, 0},
                        {-20, 40, 100, -20}};
  size_t capped = 0;
  forEachTurn(turns, w, h, pool, [&](const BlockGrid& grid, const glm::dmat4& m, const Turn& v, int k) {
    pass.drawMesh(grid, m, ISC_POLY_CPU, pool);
    const int caps = pass.drawNearCaps(grid, m);
    ASSERT_GE(caps, 0);
    // New window (x, y, 0) to the saved window.
    const glm::dmat4 next = view(v[2], v[3], w, h), prev = view(v[0], v[1], w, h);
    const glm::dmat4 toSaved = prev * glm::inverse(next);
    size_t here = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const glm::dvec4 c = toSaved * glm::dvec4(2.0 * (x + 0.5) / w - 1.0, 2.0 * (y + 0.5) / h - 1.0, -1.0, 1.0);
        ASSERT_GT(c.w, 0.0);
        const double xs = (c.x / c.w + 1.0) * 0.5 * w, ys = (c.y / c.w + 1.0) * 0.5 * h;
        const double zs = 0.5 * c.z / c.w + 0.5;
        const bool isCap = pass.nearZ(0)[size_t(y) * w + x] == 0.0f;
        here += isCap;
        // Hit blocks within 1e-3 pixel of (xs, ys), and whether it is that
        // far inside one block.
        bool behindSome = false, clearOfEdges = true, behindOwn = false;
        for (double dy : {-1e-3, 0.0, 1e-3})
          for (double dx : {-1e-3, 0.0, 1e-3}) {
            const double px = xs + dx, py = ys + dy;
            if (!(px >= 0.0 && py >= 0.0 && px < w && py < h)) {
              clearOfEdges = false;
              continue;
            }
            const size_t b = size_t(int(py) / k) * grid.cols + size_t(int(px) / k);
            const bool behind = grid.kind[b] == kHit && zs >= grid.z[b] - 2e-5;
            behindSome |= behind;
            if (dx == 0.0 && dy == 0.0) behindOwn = grid.kind[b] == kHit && zs > grid.z[b] + 1e-4;
            if (int(px) / k != int(xs) / k || int(py) / k != int(ys) / k) clearOfEdges = false;
          }
        if (isCap) {
          EXPECT_TRUE(behindSome) << "pixel " << x << "," << y << " capped in front of the mesh";
        } else if (clearOfEdges && behindOwn) {
          ADD_FAILURE() << "pixel " << x << "," << y << " behind the mesh, not capped";
        }
      }
    EXPECT_EQ(here > 0, caps > 0);
    capped += here;
  });
  EXPECT_GT(capped, size_t(w) * h) << "some turns must cut the near plane through the surface";
}

// SurfaceStart::movesAway says whether the saved frame's window z grows
// along a ray: rays from eyes turned 0 to 180 degrees about the volume's
// centre, aimed at points of the box, against the z of two points on each.
TEST(SurfaceStart, MovesAwayTellsRaysThatRecedeFromTheSavedEye) {
  const glm::dmat4 prev = view(30, 20, 96, 80);
  SurfaceStart s;
  s.prevIndexToClipF = glm::mat4(prev);
  const glm::dvec3 c(31.5, 23.5, 19.5);
  int away = 0, toward = 0;
  for (double turn : {0.0, 20.0, 45.0, 80.0, 100.0, 135.0, 180.0})
    for (double el : {20.0, -30.0, 70.0}) {
      const double az = glm::radians(30.0 + turn), e = glm::radians(el);
      const glm::dvec3 eye = c + 150.0 * glm::dvec3(std::cos(e) * std::sin(az),
                                                    -std::cos(e) * std::cos(az), std::sin(e));
      for (int corner = 0; corner < 9; ++corner) {
        const glm::dvec3 target = corner == 8 ? c
                                              : glm::dvec3((corner & 1) ? kDims[0] - 1 : 0,
                                                           (corner & 2) ? kDims[1] - 1 : 0,
                                                           (corner & 4) ? kDims[2] - 1 : 0);
        const glm::dvec3 d = glm::normalize(target - eye);
        Ray r;
        for (int a = 0; a < 3; ++a) {
          r.o[a] = eye[a];
          r.d[a] = d[a];
        }
        // Window z at the target and a little before it (both in the box's
        // neighbourhood, in front of the saved eye).
        auto zAt = [&](double t) {
          const glm::dvec4 h = prev * glm::dvec4(eye + t * d, 1.0);
          EXPECT_GT(h.w, 0.0);
          return h.z / h.w;
        };
        const double t1 = glm::length(target - eye);
        const double dz = zAt(t1) - zAt(t1 - 10.0);
        SCOPED_TRACE(testing::Message() << "turn " << turn << " el " << el << " corner " << corner);
        if (dz > 1e-4) {
          EXPECT_TRUE(s.movesAway(r));
          ++away;
        } else if (dz < -1e-4) {
          EXPECT_FALSE(s.movesAway(r));
          ++toward;
        }
      }
    }
  EXPECT_GT(away, 50);
  EXPECT_GT(toward, 20);
}

// BlockGrid::build split over a pool's threads builds the very grid the
// serial build does (every block, every dilated hit), for block sizes
// that do and do not divide the frame, with and without a far cut.
// SurfaceStart::allRaysMoveAway, from the four corner pixels' rays, holds
// only if every pixel's ray moves away from the saved eye: it gates the
// quick rule-out. It holds for small turns and not for a half turn.
TEST(SurfaceStart, AllRaysMoveAwayOnlyIfEveryPixelsRayDoes) {
  const int w = 48, h = 40;
  SurfaceStart s;
  s.prevIndexToClipF = glm::mat4(view(30, 20, w, h));
  int held = 0, failed = 0;
  for (double turn : {0.0, 10.0, 30.0, 60.0, 90.0, 120.0, 180.0})
    for (double el : {20.0, 60.0, -40.0}) {
      SCOPED_TRACE(testing::Message() << "turn " << turn << " el " << el);
      const glm::dmat4 next = view(30 + turn, el, w, h);
      const bool all = s.allRaysMoveAway(next, w, h);
      (all ? held : failed)++;
      if (turn <= 10.0 && el == 20.0) {
        EXPECT_TRUE(all);
      }
      if (turn == 180.0) {
        EXPECT_FALSE(all);
      }
      if (!all) continue;
      const glm::dmat4 inv = glm::inverse(next);
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const double nx = (x + 0.5) / w * 2.0 - 1.0, ny = (y + 0.5) / h * 2.0 - 1.0;
          const glm::dvec4 hn = inv * glm::dvec4(nx, ny, -1.0, 1.0), hf = inv * glm::dvec4(nx, ny, 1.0, 1.0);
          const glm::dvec3 pn = glm::dvec3(hn) / hn.w, d = glm::dvec3(hf) / hf.w - pn;
          Ray r{};
          for (int a = 0; a < 3; ++a) {
            r.o[a] = pn[a];
            r.d[a] = d[a];
          }
          ASSERT_TRUE(s.movesAway(r)) << "pixel " << x << "," << y;
        }
    }
  EXPECT_GT(held, 3);
  EXPECT_GT(failed, 3);
}

// BlockGrid::build against its definition, pixel by pixel: a block is a
// hit at the nearest hit of its pixels' 3 x 3 neighbourhoods, else a miss
// at its farthest miss, else outside the box. Widths odd and even, and one
// wider than the build's chunk of 128 blocks.
TEST(PolyPass, BlockGridHoldsEachBlocksNearestDilatedHitAndFarthestMiss) {
  ThreadPool pool;
  pool.resize(2);
  for (int w : {97, 96, 300})
    for (int k : {1, 2, 3, 4}) {
      const int h = 61;
      SCOPED_TRACE(testing::Message() << "width " << w << ", k " << k);
      SavedFrame f = syntheticFrame(view(30, 20, w, h), w, h);
      for (size_t i = 0; i < f.z.size(); ++i)
        if (f.kind[i] == kMiss) f.z[i] = 0.5f + 0.4f * float(i % 17) / 17.0f;
      BlockGrid g;
      g.build(f, k, pool);
      ASSERT_EQ(g.cols, (w + k - 1) / k);
      ASSERT_EQ(g.rows, (h + k - 1) / k);
      for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.cols; ++c) {
          float zHit = HUGE_VALF, zMiss = -HUGE_VALF;
          for (int y = r * k; y < std::min(h, (r + 1) * k); ++y)
            for (int x = c * k; x < std::min(w, (c + 1) * k); ++x) {
              const size_t i = size_t(y) * w + x;
              if (f.kind[i] == kMiss) zMiss = std::max(zMiss, f.z[i]);
              for (int ny = std::max(0, y - 1); ny <= std::min(h - 1, y + 1); ++ny)
                for (int nx = std::max(0, x - 1); nx <= std::min(w - 1, x + 1); ++nx) {
                  const size_t j = size_t(ny) * w + nx;
                  if (f.kind[j] == kHit) zHit = std::min(zHit, f.z[j]);
                }
            }
          const size_t b = size_t(r) * g.cols + c;
          const uint8_t kind = zHit < HUGE_VALF ? kHit : zMiss > -HUGE_VALF ? kMiss : kNoBox;
          ASSERT_EQ(g.kind[b], kind) << "block " << c << "," << r;
          ASSERT_EQ(g.z[b], kind == kHit ? zHit : kind == kMiss ? zMiss : 1.0f)
              << "block " << c << "," << r;
        }
    }
}

TEST(PolyPass, BlockGridBuiltInParallelEqualsTheSerialBuild) {
  const int w = 97, h = 61;
  SavedFrame f = syntheticFrame(view(30, 20, w, h), w, h);
  // Misses at varied depths, so the blocks' miss maxima matter too.
  for (size_t i = 0; i < f.z.size(); ++i)
    if (f.kind[i] == kMiss) f.z[i] = 0.5f + 0.4f * float(i % 17) / 17.0f;
  ThreadPool oneThread;  // size 1: runSplit calls on the caller's thread
  for (int threads : {2, 3, 7}) {
    ThreadPool pool;
    pool.resize(threads);
    for (bool farCut : {false, true})
      for (int k : {1, 2, 3, 4, 8}) {
        SCOPED_TRACE(testing::Message() << threads << " threads, k " << k << ", far cut " << farCut);
        f.farCut = farCut;
        BlockGrid serial, parallel;
        serial.build(f, k, oneThread);
        parallel.build(f, k, pool);
        ASSERT_EQ(parallel.cols, serial.cols);
        ASSERT_EQ(parallel.rows, serial.rows);
        EXPECT_EQ(parallel.kind, serial.kind);
        EXPECT_EQ(parallel.z, serial.z);
        EXPECT_EQ(parallel.hitMin, serial.hitMin);
        // The dilation really happened: some miss pixel took a hit's depth.
        size_t dilated = 0;
        for (size_t i = 0; i < f.z.size(); ++i)
          dilated += f.kind[i] != kHit && serial.hitMin[i] < HUGE_VALF;
        EXPECT_GT(dilated, 0u);
      }
  }
}

// PARC's faces: nearest and farthest depth agree the same way.
TEST(PolyPass, BackendsAgreeOnParcFaces) {
  if (!GlPass::available()) GTEST_SKIP() << "built without OSMesa";
  const int w = 80, h = 80;
  ThreadPool pool;
  pool.resize(2);
  PolyPass cpu, gl;
  cpu.resize(w, h, 2, true);
  gl.resize(w, h, 1, true);
  // Two boxes' faces in index space.
  std::vector<float> quads;
  auto box = [&](float x0, float y0, float z0, float x1, float y1, float z1) {
    const float f[6][12] = {{x0, y0, z0, x0, y1, z0, x0, y1, z1, x0, y0, z1},
                            {x1, y0, z0, x1, y1, z0, x1, y1, z1, x1, y0, z1},
                            {x0, y0, z0, x1, y0, z0, x1, y0, z1, x0, y0, z1},
                            {x0, y1, z0, x1, y1, z0, x1, y1, z1, x0, y1, z1},
                            {x0, y0, z0, x1, y0, z0, x1, y1, z0, x0, y1, z0},
                            {x0, y0, z1, x1, y0, z1, x1, y1, z1, x0, y1, z1}};
    for (const auto& q : f) quads.insert(quads.end(), q, q + 12);
  };
  box(4, 4, 4, 30, 20, 24);
  box(36, 24, 10, 60, 44, 36);
  for (const auto& v : {glm::dvec2(30, 20), glm::dvec2(-60, 45), glm::dvec2(170, -30)}) {
    SCOPED_TRACE(testing::Message() << "view " << v.x << "," << v.y);
    const glm::dmat4 m = view(v.x, v.y, w, h);
    cpu.drawQuads(quads.data(), quads.size() / 12, m, ISC_POLY_CPU, pool, false);
    gl.drawQuads(quads.data(), quads.size() / 12, m, ISC_POLY_GL, pool, false);
    std::vector<float> nearC(size_t(w) * h), farC(size_t(w) * h);
    for (size_t i = 0; i < nearC.size(); ++i) {
      nearC[i] = cpu.nearZ(0)[i];
      farC[i] = cpu.farZ(0)[i];
      for (int p = 1; p < cpu.parts(); ++p) {
        nearC[i] = std::min(nearC[i], cpu.nearZ(p)[i]);
        farC[i] = std::max(farC[i], cpu.farZ(p)[i]);
      }
    }
    const Comparison cn = compare(nearC.data(), gl.nearZ(0), nearC.size());
    EXPECT_GT(cn.both, size_t(w) * h / 10);
    EXPECT_LE(cn.onlyOne, cn.covered / 200 + 2);
    EXPECT_LE(cn.apart, cn.both / 500 + 2);
    // Far: covered where > 0.
    size_t both = 0, one = 0, apart = 0;
    for (size_t i = 0; i < farC.size(); ++i) {
      const bool a = farC[i] > 0.0f, b = gl.farZ(0)[i] > 0.0f;
      if (a && b) {
        ++both;
        apart += std::fabs(double(farC[i]) - double(gl.farZ(0)[i])) > kDepthTolerance;
      } else if (a != b) {
        ++one;
      }
    }
    EXPECT_GT(both, size_t(w) * h / 10);
    EXPECT_LE(one, cn.covered / 200 + 2);
    EXPECT_LE(apart, both / 500 + 2) << "the faces' farthest depth";
  }
}

namespace {

/// Where the ray through window point (wx, wy) of m enters the box
/// [0, kDims - 1], if it does.
bool boxEntry(const glm::dmat4& m, double wx, double wy, int w, int h,
              glm::dvec3& entry) {
  const glm::dmat4 inv = glm::inverse(m);
  const double nx = 2.0 * wx / w - 1.0, ny = 2.0 * wy / h - 1.0;
  const glm::dvec4 n4 = inv * glm::dvec4(nx, ny, -1.0, 1.0),
                   f4 = inv * glm::dvec4(nx, ny, 1.0, 1.0);
  const glm::dvec3 o = glm::dvec3(n4) / n4.w, d = glm::dvec3(f4) / f4.w - o;
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double hi = kDims[a] - 1;
    if (d[a] == 0.0) {
      if (o[a] < 0.0 || o[a] > hi) return false;
      continue;
    }
    double ta = (0.0 - o[a]) / d[a], tb = (hi - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1)) return false;
  entry = o + t0 * d;
  return true;
}

}  // namespace

// drawSilhouetteBands covers every pixel whose ray enters the box through
// a face both views see from the front at a point whose saved projection
// has, among its four surrounding saved pixel centres (what
// SurfaceStart::seen() reads), one whose ray misses the box: no saved ray
// sampled between it and the silhouette, so the entry is not seen although
// its face is. It draws little else.
TEST(SurfaceStart, SilhouetteBandsCoverEntriesTheSavedRaysMissedBeside) {
  const int w = 96, h = 80;
  const Turn turns[] = {{30, 20, 35, 25},  {30, 20, 100, 20}, {30, 20, 30, 75},
                        {-20, 40, 10, -5}, {0, 4, 70, 4},     {45, 60, 80, 10}};
  // No active box, and two that cut the box: a band beside an edge whose
  // wedge lies outside one is left out, and only entries inside it count.
  const double active[3][2][3] = {
      {{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, {HUGE_VAL, HUGE_VAL, HUGE_VAL}},
      {{-1, -1, -1}, {64, 20, 41}},
      {{30, -1, -1}, {64, 48, 41}}};
  std::vector<float> cover(size_t(w) * h);
  size_t needed = 0, drawnPerBox[3] = {};
  for (int box = 0; box < 3; ++box)
    for (const Turn& v : turns) {
      SCOPED_TRACE(testing::Message()
                   << "turn " << v[0] << "," << v[1] << " -> " << v[2] << ","
                   << v[3] << " active box " << box);
      const glm::dmat4 prev = view(v[0], v[1], w, h),
                       m = view(v[2], v[3], w, h);
      const unsigned faces = frontFaces(m, kDims) & frontFaces(prev, kDims);
      drawBoxFaces(m, kDims, 0u, cover.data(), w, h);  // clears to 2
      const Silhouette sil = savedSilhouette(prev, w, h, kDims, box ? active[box][0] : nullptr,
                                             box ? active[box][1] : nullptr);
      drawSilhouetteBands(sil, prev, w, h, m, kDims, faces, cover.data(), w, h);
      size_t here = 0, covered = 0, onFaces = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          glm::dvec3 e;
          if (!boxEntry(m, x + 0.5, y + 0.5, w, h, e)) continue;
          // The face it enters by, away from the face's edges (1e-6).
          int face = -1, onCount = 0;
          for (int a = 0; a < 3; ++a)
            for (int side = 0; side < 2; ++side)
              if (std::fabs(e[a] - (side ? kDims[a] - 1 : 0)) < 1e-6) {
                face = 2 * a + side;
                ++onCount;
              }
          if (onCount != 1 || !(faces & (1u << face))) continue;
          const bool drawn = cover[size_t(y) * w + x] < 2.0f;
          drawnPerBox[box] += drawn;
          bool inActive = true;
          for (int a = 0; a < 3; ++a)
            inActive &= e[a] >= active[box][0][a] && e[a] <= active[box][1][a];
          if (!inActive) continue;
          ++onFaces;
          covered += drawn;
          const glm::dvec4 c = prev * glm::dvec4(e, 1.0);
          const double xs = (c.x / c.w + 1.0) * 0.5 * w,
                       ys = (c.y / c.w + 1.0) * 0.5 * h;
          bool missBeside = false;
          for (int j = 0; j < 4; ++j) {
            const double cx = std::floor(xs - 0.5) + 0.5 + (j & 1),
                         cy = std::floor(ys - 0.5) + 0.5 + (j >> 1);
            glm::dvec3 unused;
            missBeside |= !boxEntry(prev, cx, cy, w, h, unused);
          }
          if (missBeside) {
            ++here;
            EXPECT_TRUE(drawn)
                << "pixel " << x << "," << y
                << " enters beside the saved silhouette, not drawn";
          } else if (drawn) {
            // Drawn: a saved centre within 2.5 pixels must miss the box.
            bool near = false;
            for (int dy = -2; dy <= 2; ++dy)
              for (int dx = -2; dx <= 2; ++dx) {
                const double cx = std::floor(xs) + 0.5 + dx,
                             cy = std::floor(ys) + 0.5 + dy;
                glm::dvec3 unused;
                near |= std::hypot(cx - xs, cy - ys) <= 2.5 &&
                        !boxEntry(prev, cx, cy, w, h, unused);
              }
            EXPECT_TRUE(near) << "pixel " << x << "," << y
                              << " drawn far from the saved silhouette";
          }
        }
      needed += here;
      EXPECT_LT(covered, onFaces / 2);
    }
  EXPECT_GT(needed, 50u)
      << "the turns must bring entries beside the saved silhouette into view";
  EXPECT_LT(drawnPerBox[1], drawnPerBox[0])
      << "the active boxes must leave some bands out";
  EXPECT_LT(drawnPerBox[2], drawnPerBox[0]);
}

// A saved ray that a clip box kept outside cut in two took one level in
// front of the hole and another behind it: an entry is compared with the
// part nearer its depth (in front of the hole's middle the first, behind
// it the second), never with a level the saved ray did not have there.
TEST(SurfaceStart, SeenComparesThePartOfASavedRayCutInTwo) {
  const int w = 4, h = 4, n = w * h;
  SurfaceStart s;
  s.width = w;
  s.height = h;
  // Orthographic: index x, y in [0, 4] to the viewport, window z = z / 100.
  s.prevIndexToClipF = glm::mat4(0.5f, 0, 0, 0, 0, 0.5f, 0, 0, 0, 0, 0.02f, 0, -1, -1, -1, 1);
  std::vector<float> z(n, 0.9f), hole(n, 0.4f);  // the hole from 0.3 to 0.5
  std::vector<uint8_t> kind(n, kHit);
  std::vector<uint16_t> level(n, levelCode(1, 0));
  s.prevZ = z.data();
  s.prevHitNear = z.data();
  s.prevKind = kind.data();
  s.prevLevel = level.data();
  s.prevHoleZ = hole.data();
  auto seen = [&](double depth, int l) { return s.seen(glm::dvec3(2.0, 2.0, depth), l); };
  EXPECT_TRUE(seen(20, 1));   // window z 0.2: in front of the hole, the first part
  EXPECT_FALSE(seen(20, 0));
  EXPECT_TRUE(seen(45, 0));   // 0.45: behind the hole's middle (0.4), the second
  EXPECT_FALSE(seen(45, 1));
  EXPECT_TRUE(seen(60, 0));   // 0.6: behind the hole
  EXPECT_FALSE(seen(60, 1));
  EXPECT_FALSE(seen(95, 0));  // behind the saved hits
  for (uint16_t &c : level) c = levelCode(1, -1);  // rays in one part
  EXPECT_TRUE(seen(60, 1));
  EXPECT_FALSE(seen(60, 0));
  level[5] = levelCode(1, 0);  // one of the four in two parts, no depth to tell them by
  hole[5] = NAN;
  EXPECT_FALSE(seen(20, 1));
  EXPECT_FALSE(seen(60, 0));
  level[5] = kNoLevel;  // no level known
  EXPECT_FALSE(seen(60, 1));
}
