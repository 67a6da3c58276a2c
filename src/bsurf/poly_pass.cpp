/// \file poly_pass.cpp
#include "bsurf/poly_pass.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bsurf/raster.h"
#include "common/scaled_vec.h"
#include "render/thread_pool.h"

namespace isc {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr size_t kChunkQuads = 16384;  // GL vertex batch
constexpr int kRowsPerItem = 8;        // block rows per CPU work item
constexpr size_t kQuadsPerItem = 1024;

/// One CPU raster job: items handed out from an atomic counter to the
/// first `parts` threads, each drawing into its own buffers.
template <class Work>
struct CpuJob {
  Work* work;
  float* nearBase;
  float* farBase;
  size_t pixels;
  int width, height, parts, items;
  std::atomic<int> next{0};
  std::atomic<uint64_t> polygons{0};

  static void run(void* context, int thread) {
    CpuJob& j = *static_cast<CpuJob*>(context);
    if (thread >= j.parts) return;
    DepthTarget t;
    t.nearZ = j.nearBase + size_t(thread) * j.pixels;
    t.farZ = j.farBase ? j.farBase + size_t(thread) * j.pixels : nullptr;
    t.width = j.width;
    t.height = j.height;
    t.yBegin = 0;
    t.yEnd = j.height;
    std::fill(t.nearZ, t.nearZ + j.pixels, 1.0f);
    if (t.farZ) std::fill(t.farZ, t.farZ + j.pixels, 0.0f);
    uint64_t drawn = 0;
    for (;;) {
      const int item = j.next.fetch_add(1, std::memory_order_relaxed);
      if (item >= j.items) break;
      drawn += (*j.work)(item, t);
    }
    j.polygons.fetch_add(drawn, std::memory_order_relaxed);
  }
};

void toClip(const glm::dmat4& m, const float* v, glm::dvec4* clip) {
  for (int i = 0; i < 4; ++i)
    clip[i] = m * glm::dvec4(v[3 * i], v[3 * i + 1], v[3 * i + 2], 1.0);
}

}  // namespace

void PolyPass::resize(int width, int height, int parts, bool withFar) {
  parts = std::max(1, std::min(parts, kMaxParts));
  const size_t pixels = size_t(width) * size_t(height);
  if (width == mWidth && height == mHeight && parts <= mParts &&
      (!withFar || !mFar.empty()))
    return;
  std::vector<float> nearZ(pixels * parts);
  std::vector<float> farZ(withFar || !mFar.empty() ? pixels * parts : 0);
  // Two rows of block corners per part, for blocks of 1 pixel or more.
  std::vector<Corner> corners(size_t(kMaxParts) * 2 * size_t(width) * 5);
  mNear.swap(nearZ);
  mFar.swap(farZ);
  mCorners.swap(corners);
  mWidth = width;
  mHeight = height;
  mParts = parts;
  mPixels = pixels;
}

template <class Work>
PolyPass::Result PolyPass::runCpu(Work& work, int items, ThreadPool& pool,
                                  bool withFar) {
  CpuJob<Work> job;
  job.work = &work;
  job.nearBase = mNear.data();
  job.farBase = withFar ? mFar.data() : nullptr;
  job.pixels = mPixels;
  job.width = mWidth;
  job.height = mHeight;
  job.parts = std::min(mParts, pool.size());
  job.items = items;
  const auto t0 = Clock::now();
  pool.run(&CpuJob<Work>::run, &job);
  mUsedParts = job.parts;
  Result r;
  r.msPolygon = msSince(t0);
  r.polygons = job.polygons.load();
  return r;
}

namespace {

/// The saved frame's window coordinates to clip space.
glm::dmat4 windowToClip(int width, int height) {
  glm::dmat4 w(1.0);
  w[0][0] = 2.0 / width;
  w[1][1] = 2.0 / height;
  w[2][2] = 2.0;
  w[3] = glm::dvec4(-1.0, -1.0, -1.0, 1.0);
  return w;
}

}  // namespace

int PolyPass::drawNearCaps(const BlockGrid& grid, const glm::dmat4& m) {
  const glm::dmat4 full = m * windowToClip(grid.width, grid.height);
  const glm::dmat4 inv = inverseScaled(full);
  // The new viewport's near-plane corners in the saved window, where the
  // near plane is z = a x + b y + c (counter-clockwise in the new view).
  const double ndc[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  glm::dvec3 q[4];
  for (int i = 0; i < 4; ++i) {
    const glm::dvec4 h = inv * glm::dvec4(ndc[i][0], ndc[i][1], -1.0, 1.0);
    if (!(h.w > 0.0)) return -1;  // behind the saved eye (or not finite)
    q[i] = glm::dvec3(h) / h.w;
  }
  const glm::dvec3 e1 = q[1] - q[0], e2 = q[3] - q[0];
  const double det = e1.x * e2.y - e1.y * e2.x;
  if (!(std::fabs(det) > 1e-9 * (glm::dot(e1, e1) + glm::dot(e2, e2)))) return -1;  // edge-on
  const double a = (e1.z * e2.y - e2.z * e1.y) / det, b = (e2.z * e1.x - e1.z * e2.x) / det;
  const double c = q[0].z - a * q[0].x - b * q[0].y;
  const double orient = det > 0.0 ? 1.0 : -1.0;
  double x0 = q[0].x, x1 = x0, y0 = q[0].y, y1 = y0;
  for (const glm::dvec3& p : q) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  x0 = std::max(x0, 0.0);
  y0 = std::max(y0, 0.0);
  x1 = std::min(x1, double(grid.width));
  y1 = std::min(y1, double(grid.height));
  if (!(x0 < x1 && y0 < y1)) return 0;
  const DepthTarget t = nearTarget(mNear.data(), mWidth, mHeight);
  const int k = grid.k;
  const int c0 = int(x0) / k, c1 = std::min(grid.cols - 1, int(x1) / k);
  const int r0 = int(y0) / k, r1 = std::min(grid.rows - 1, int(y1) / k);
  // A window z read back is within kDepthSlack of the face's own depth.
  const double slack = 1e-5;
  int drawn = 0;
  for (int r = r0; r <= r1; ++r)
    for (int col = c0; col <= c1; ++col) {
      const size_t i = size_t(r) * size_t(grid.cols) + size_t(col);
      if (grid.kind[i] != kHit) continue;
      const double bx0 = double(col) * k, bx1 = std::min(double(col + 1) * k, double(grid.width));
      const double by0 = double(r) * k, by1 = std::min(double(r + 1) * k, double(grid.height));
      // Largest z of the plane over the block, at one of its corners.
      const double zMax = c + a * (a > 0.0 ? bx1 : bx0) + b * (b > 0.0 ? by1 : by0);
      if (zMax + slack < double(grid.z[i])) continue;
      // The block's square as points (x, y, 0, 1), cut by half-planes
      // (a, b, 0, c): within the new viewport's near rectangle...
      glm::dvec4 bufA[9] = {{bx0, by0, 0, 1}, {bx1, by0, 0, 1}, {bx1, by1, 0, 1}, {bx0, by1, 0, 1}};
      glm::dvec4 bufB[9];
      int n = 4;
      for (int e = 0; e < 4 && n >= 3; ++e) {
        const glm::dvec3 &u = q[e], &v = q[(e + 1) % 4];
        const double ea = -(v.y - u.y) * orient, eb = (v.x - u.x) * orient;
        n = clipPolygon(bufA, n, glm::dvec4(ea, eb, 0.0, -(ea * u.x + eb * u.y)), bufB);
        std::copy(bufB, bufB + n, bufA);
      }
      // ...and behind the block's rectangle.
      if (n >= 3) n = clipPolygon(bufA, n, glm::dvec4(a, b, 0.0, c - double(grid.z[i]) + slack), bufB);
      if (n < 3) continue;
      glm::dvec3 win[9];
      for (int v = 0; v < n; ++v) {
        const glm::dvec4 h = full * glm::dvec4(bufB[v].x, bufB[v].y, c + a * bufB[v].x + b * bufB[v].y, 1.0);
        win[v] = toWindow(t, h);
        win[v].z = 0.0;
      }
      // A square cut by five lines has at most 9 corners; the rasterizer
      // takes 8.
      rasterWindowPolygon(t, win, std::min(n, 8));
      if (n > 8) {
        const glm::dvec3 rest[3] = {win[0], win[7], win[8]};
        rasterWindowPolygon(t, rest, 3);
      }
      ++drawn;
    }
  return drawn;
}

int PolyPass::drawSavedNearPlane(const BlockGrid& grid, const glm::dmat4& m) {
  const glm::dmat4 full = m * windowToClip(grid.width, grid.height);
  const double w = grid.width, h = grid.height;
  const glm::dvec4 clip[4] = {full * glm::dvec4(0, 0, 0, 1), full * glm::dvec4(w, 0, 0, 1),
                              full * glm::dvec4(w, h, 0, 1), full * glm::dvec4(0, h, 0, 1)};
  return rasterPolygon(nearTarget(mNear.data(), mWidth, mHeight), clip, 4) > 0 ? 1 : 0;
}

namespace {

/// OpenGL has no edge slack: where several faces meet at a pixel centre
/// (T-junctions that llvmpipe's snapping opens, or two faces clipped at
/// the near plane, each rounding their shared edge's new vertex its own
/// way) it may draw none of them there, and the pixel keeps the clear
/// depth or shows a face behind, though the faces cover it (isbs lost up
/// to 26 pixels of 512^2 on GL where the CPU rasterizer lost 0 or 1; PARC
/// 1 pixel of 160 x 120 with the eye inside the volume). Such a crack is
/// a pixel or a line one pixel wide. A pixel at the clear depth between
/// two drawn ones (left and right, or above and below) takes the nearest
/// depth among its 8 neighbours as they were read back (for a GREATER
/// buffer the farthest): an earlier start or a later end, always safe.
/// With anyDepth, so does a pixel farther (nearer) than both neighbours
/// across, which a crack showing a face behind is; not for the bounding
/// surface, whose steps make such pixels common (a third of a view's
/// pixels at block 2), but for PARC's faces cut by the near plane. The
/// outline, drawn on one side only, stays as the CPU backend draws it.
/// `scratch` holds width * height floats.
template <bool Greater>
void fillCracks(float* z, float* scratch, int width, int height, bool anyDepth) {
  const size_t pixels = size_t(width) * size_t(height);
  std::copy(z, z + pixels, scratch);
  const float clear = Greater ? 0.0f : 1.0f;
  auto before = [](float a, float b) { return Greater ? a > b : a < b; };  // a drawn in front of b
  for (int y = 1; y + 1 < height; ++y)
    for (int x = 1; x + 1 < width; ++x) {
      const size_t i = size_t(y) * width + x;
      const float c = scratch[i];
      if (!anyDepth && c != clear) continue;
      const bool across = before(scratch[i - 1], c) && before(scratch[i + 1], c);
      const bool down = before(scratch[i - width], c) && before(scratch[i + width], c);
      if (!across && !down) continue;
      float m = c;
      for (int yy = y - 1; yy <= y + 1; ++yy)
        for (int xx = x - 1; xx <= x + 1; ++xx) {
          const float v = scratch[size_t(yy) * width + xx];
          m = before(v, m) ? v : m;
        }
      z[i] = m;
    }
}

}  // namespace

PolyPass::Result PolyPass::drawMesh(const BlockGrid& grid, const glm::dmat4& m,
                                    isc_poly_backend backend, ThreadPool& pool,
                                    bool bothSides) {
  // Vertices come in the saved frame's window coordinates; fold the
  // window-to-clip step into m.
  const glm::dmat4 full = m * windowToClip(grid.width, grid.height);
  // Only the side of each quad facing the space the saved frame saw empty
  // is drawn (the border walls both): a ray leaves that space through a
  // quad's front, and one that reached a back had crossed a front before
  // (docs/bsurf.md). The map keeps orientation iff det(full) > 0 (its
  // Jacobian's determinant is det(full) / w^4), so the fronts turn
  // counter-clockwise on screen then (BlockGrid::emit), clockwise if not.
  const double det = glm::determinant(full);
  const int front = bothSides ? 0 : det > 0.0 ? 1 : det < 0.0 ? -1 : 0;
  if (backend == ISC_POLY_GL) {
    Result r;
    const auto t0 = Clock::now();
    const GlBinding binding{mGl};
    mGl.begin(mWidth, mHeight, &full[0][0], 1.0, false);
    mGl.cullBack(front);
    const double beginMs = msSince(t0);
    double flushMs = 0.0;
    mChunk.resize(kChunkQuads * 12);
    size_t n = 0;
    auto flush = [&] {
      const auto t1 = Clock::now();
      mGl.drawQuads(mChunk.data(), n);
      flushMs += msSince(t1);
      n = 0;
    };
    auto sink = [&](const glm::dvec3 (&v)[4]) {
      float* q = mChunk.data() + n * 12;
      for (int i = 0; i < 4; ++i)
        for (int a = 0; a < 3; ++a) q[3 * i + a] = float(v[i][a]);
      if (++n == kChunkQuads) flush();
    };
    const auto tEmit = Clock::now();
    r.polygons = uint64_t(grid.emit(0, grid.rows, sink));
    flush();
    const double emitMs = msSince(tEmit);
    const auto tRead = Clock::now();
    mGl.readDepth(mNear.data());
    mChunk.resize(std::max(mChunk.size(), mPixels));
    fillCracks<false>(mNear.data(), mChunk.data(), mWidth, mHeight, false);
    r.msPolygon = beginMs + flushMs + msSince(tRead);
    r.msSurface = std::max(0.0, emitMs - flushMs);  // the draws it triggered
                                                      // count as polygon time
    mUsedParts = 1;
    return r;
  }
  // CPU: each block's four corners are transformed once, at the depth its
  // walls meet it (BlockGrid::wallDepth), and shared by its rectangle and
  // the walls to its right and upper neighbours.
  std::atomic<uint64_t> culledTotal{0};
  Corner* const cornerBase = mCorners.data();
  const size_t perPart = size_t(2) * grid.cols * 5;
  auto work = [&, cornerBase, perPart](int item, const DepthTarget& t) -> uint64_t {
    const int part = int((t.nearZ - mNear.data()) / ptrdiff_t(mPixels));
    Corner* rowsBuf[2] = {cornerBase + part * perPart,
                          cornerBase + part * perPart + size_t(grid.cols) * 5};
    const int r0 = item * kRowsPerItem;
    const int r1 = std::min(grid.rows, r0 + kRowsPerItem);
    // Corner slot 4 of each block holds its stamp (the row + 1) in w.
    for (Corner* rb : rowsBuf)
      for (int c = 0; c < grid.cols; ++c) rb[c * 5 + 4].clip.w = 0.0;
    auto corners = [&](int r, int c) -> const Corner* {
      Corner* q = rowsBuf[r & 1] + size_t(c) * 5;
      if (q[4].clip.w != double(r + 1)) {
        const double z = grid.wallDepth(size_t(r) * grid.cols + c);
        const double x0 = double(c) * grid.k, x1 = std::min(double(c + 1) * grid.k, double(grid.width));
        const double y0 = double(r) * grid.k, y1 = std::min(double(r + 1) * grid.k, double(grid.height));
        const double xy[4][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
        for (int i = 0; i < 4; ++i) {
          q[i].clip = full * glm::dvec4(xy[i][0], xy[i][1], z, 1.0);
          q[i].inside = insideDepth(q[i].clip);
          if (q[i].inside) q[i].win = toWindow(t, q[i].clip);
        }
        q[4].clip.w = double(r + 1);
      }
      return q;
    };
    uint64_t culled = 0;
    // keep: the sign of the front's signed area on screen (0: both
    // sides); a clipped quad's after clipping.
    auto draw = [&](const Corner& a, const Corner& b, const Corner& c, const Corner& d,
                    int keep) {
      if (a.inside && b.inside && c.inside && d.inside) {
        const double area = (a.win.x - c.win.x) * (b.win.y - d.win.y) -
                            (b.win.x - d.win.x) * (a.win.y - c.win.y);  // twice it
        if (keep != 0 && (keep > 0 ? !(area > 0.0) : !(area < 0.0))) {
          ++culled;
          return;
        }
        const glm::dvec3 win[4] = {a.win, b.win, c.win, d.win};
        rasterWindowPolygon(t, win, 4);
      } else {
        const glm::dvec4 clip[4] = {a.clip, b.clip, c.clip, d.clip};
        rasterPolygon(t, clip, 4, keep);
      }
    };
    uint64_t quads = 0;
    for (int r = r0; r < r1; ++r) {
      // The border walls and anything unusual go through the generic path.
      auto border = [&](const glm::dvec3 (&v)[4]) {
        glm::dvec4 clip[4];
        for (int i = 0; i < 4; ++i) clip[i] = full * glm::dvec4(v[i], 1.0);
        rasterPolygon(t, clip, 4);
      };
      for (int c = 0; c < grid.cols; ++c) {
        const size_t b = size_t(r) * grid.cols + c;
        const bool hit = grid.kind[b] == kHit;
        const bool right = c + 1 < grid.cols && (hit || grid.kind[b + 1] == kHit) &&
                           grid.wallDepth(b) != grid.wallDepth(b + 1);
        const bool up = r + 1 < grid.rows && (hit || grid.kind[b + grid.cols] == kHit) &&
                        grid.wallDepth(b) != grid.wallDepth(b + grid.cols);
        if (hit || right || up) {
          const Corner* q = corners(r, c);
          // The rectangle and the upper wall in emit()'s winding, the
          // right wall in the opposite one (running up).
          if (hit) {
            draw(q[0], q[1], q[2], q[3], front);
            ++quads;
          }
          if (right) {
            const Corner* n = corners(r, c + 1);
            draw(q[1], q[2], n[3], n[0], -front);
            ++quads;
          }
          if (up) {
            const Corner* n = corners(r + 1, c);
            draw(q[3], q[2], n[1], n[0], front);
            ++quads;
          }
        }
        if (grid.kind[b] != kNoBox)
          quads += uint64_t(grid.emitBorder(r, c, border));
      }
    }
    culledTotal.fetch_add(culled, std::memory_order_relaxed);
    return quads;
  };
  Result r = runCpu(work, (grid.rows + kRowsPerItem - 1) / kRowsPerItem, pool,
                false);
  r.culled = culledTotal.load();
  return r;
}

PolyPass::Result PolyPass::drawQuads(const float* quads, size_t count,
                                     const glm::dmat4& m,
                                     isc_poly_backend backend,
                                     ThreadPool& pool, bool nearCut) {
  if (backend == ISC_POLY_GL) {
    Result r;
    const auto t0 = Clock::now();
    const GlBinding binding{mGl};
    mGl.begin(mWidth, mHeight, &m[0][0], 1.0, false);
    mGl.drawQuads(quads, count);
    mGl.readDepth(mNear.data());
    mGl.begin(mWidth, mHeight, &m[0][0], 0.0, true);
    mGl.drawQuads(quads, count);
    mGl.readDepth(mFar.data());
    // Macrocells' faces share whole edges, which OpenGL draws without
    // cracks until the near plane cuts them: only then are they filled
    // (filling every frame cost PARC on GL 4 to 7% more samples in Table
    // 1's scenes, whose eye is outside the volume).
    if (nearCut) {
      mChunk.resize(std::max(mChunk.size(), mPixels));
      fillCracks<false>(mNear.data(), mChunk.data(), mWidth, mHeight, true);
      fillCracks<true>(mFar.data(), mChunk.data(), mWidth, mHeight, true);
    }
    r.msPolygon = msSince(t0);
    r.polygons = 2 * count;
    mUsedParts = 1;
    return r;
  }
  auto work = [&](int item, const DepthTarget& t) -> uint64_t {
    const size_t q0 = size_t(item) * kQuadsPerItem;
    const size_t q1 = std::min(count, q0 + kQuadsPerItem);
    for (size_t q = q0; q < q1; ++q) {
      glm::dvec4 clip[4];
      toClip(m, quads + q * 12, clip);
      rasterPolygon(t, clip, 4);
    }
    return q1 - q0;
  };
  return runCpu(work, int((count + kQuadsPerItem - 1) / kQuadsPerItem), pool,
                true);
}

}  // namespace isc
