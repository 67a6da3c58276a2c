/// \file poly_pass.h
/// \brief The polygon pass shared by the bounding surface and PARC: draws
/// quads into nearest (and farthest) window-z buffers, on the CPU
/// rasterizer (one buffer per raster thread, rows handed out
/// dynamically) or through OpenGL on OSMesa (one buffer, read back).
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "bsurf/bsurf.h"
#include "gl/gl_pass.h"
#include "isocast.h"

namespace isc {

class ThreadPool;

class PolyPass {
 public:
  static constexpr int kMaxParts = 4;

  struct Result {
    double msSurface = 0.0;  // building the polygons
    double msPolygon = 0.0;  // drawing them (and the GL read-back)
    uint64_t polygons = 0;
    uint64_t culled = 0;  // drawMesh, CPU backend: quads seen from behind
  };

  /// Sizes the buffers (allocates; called on the first frame that needs
  /// them after a viewport change).
  void resize(int width, int height, int parts, bool withFar);

  /// The bounding surface of grid, its vertices mapped to clip space by m:
  /// each quad's front only (BlockGrid::emit), unless bothSides (tests).
  Result drawMesh(const BlockGrid& grid, const glm::dmat4& m,
                  isc_poly_backend backend, ThreadPool& pool, bool bothSides = false);
  /// After drawMesh(grid, m): draws at window z 0, into the first buffer,
  /// the part of the near plane (of the view m maps to) that lies behind
  /// the mesh. A ray starting there is in space the saved frame did not
  /// see, and the front it crossed to get there lies in front of the near
  /// plane, clipped (docs/bsurf.md, "The near plane"). Returns the number
  /// of polygons drawn, or -1 if some of the near plane lies behind the
  /// saved eye (its depth there says nothing; no bounding surface then).
  int drawNearCaps(const BlockGrid& grid, const glm::dmat4& m);
  /// After drawMesh(grid, m), for a saved frame whose near plane cut the
  /// box (SavedFrame::nearCut): draws the saved viewport at saved window
  /// z 0, both sides, into the first buffer. The space before it was not
  /// seen, and a ray heading back towards the saved eye leaves seen space
  /// there (docs/bsurf.md, "The near plane"). Returns the polygons drawn.
  int drawSavedNearPlane(const BlockGrid& grid, const glm::dmat4& m);
  /// After drawMesh: draws drawSilhouetteWedges (bsurf.h) of sil into the
  /// first buffer, fitted mapping index space to the new view's clip
  /// space. Returns the polygons drawn, or -1 if sil has no silhouette to
  /// tell (no bounding surface then).
  int drawSilhouetteWedges(const Silhouette& sil, const glm::dmat4& fitted) {
    return isc::drawSilhouetteWedges(sil, fitted, mNear.data(), mWidth, mHeight);
  }
  /// count quads (4 vertices of 3 floats each) mapped by m: nearest and
  /// farthest window z per pixel. nearCut: the near plane of m cuts some
  /// quads, so that OpenGL may open cracks between them (fillCracks).
  Result drawQuads(const float* quads, size_t count, const glm::dmat4& m,
                   isc_poly_backend backend, ThreadPool& pool, bool nearCut);

  int parts() const noexcept { return mUsedParts; }
  const float* nearZ(int part) const noexcept {
    return mNear.data() + size_t(part) * mPixels;
  }
  const float* farZ(int part) const noexcept {
    return mFar.data() + size_t(part) * mPixels;
  }
  int width() const noexcept { return mWidth; }
  int height() const noexcept { return mHeight; }
  bool hasFar() const noexcept { return !mFar.empty(); }
  /// Heap bytes held: the depth buffers, the CPU corner rows, the GL
  /// vertex batch and what the GL pass allocated (capacities).
  uint64_t memoryBytes() const noexcept {
    return (mNear.capacity() + mFar.capacity() + mChunk.capacity()) * sizeof(float) +
           mCorners.capacity() * sizeof(Corner) + mGl.memoryBytes();
  }

 private:
  template <class Work>
  Result runCpu(Work& work, int items, ThreadPool& pool, bool withFar);

  struct Corner {
    glm::dvec4 clip;
    glm::dvec3 win;
    bool inside;
  };

  int mWidth = 0, mHeight = 0, mParts = 0, mUsedParts = 0;
  size_t mPixels = 0;
  std::vector<float> mNear, mFar;
  std::vector<float> mChunk;     // GL vertex batch
  std::vector<Corner> mCorners;  // CPU: two rows of block corners per part
  GlPass mGl;
};

}  // namespace isc
