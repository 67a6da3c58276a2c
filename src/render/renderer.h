/// \file renderer.h
/// \brief One view of a volume: its state (viewport, camera, isosurfaces,
/// method and knobs) and the frame orchestration (ray setup per tile,
/// traversal, shading, output).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "isocast.h"
#include "render/thread_pool.h"
#include "shade/shade.h"

namespace isc {

class Volume;
class MinMaxMap;
struct TraceParams;

struct ThreadStats {
  TraceCounters trace;
  uint64_t raysCast = 0;
  uint64_t raysHit = 0;
  char pad[64];  // keep threads' counters on separate cache lines
};

class Renderer {
 public:
  Renderer(uint32_t width, uint32_t height);

  void setViewport(uint32_t width, uint32_t height);
  void setCamera(const isc_camera& camera);
  void setIsosurfaces(const isc_isosurface* surfaces, uint32_t count);
  void setBackground(const float rgba[4]);
  /// param is the caller's isc_param as an int (validated here).
  void setInt(int param, int32_t value);
  void setFloat(int param, float value);
  int32_t getInt(int param) const;
  float getFloat(int param) const;

  /// Renders into fb (validated first; throws isc::Error before writing).
  void render(const Volume& volume, const isc_frame_buffers& fb,
              isc_frame_stats* stats);

  uint32_t width() const noexcept { return mWidth; }
  uint32_t height() const noexcept { return mHeight; }

  struct Frame;  // per-frame shared state, defined in renderer.cpp

 private:
  void applyThreads();
  template <class T, class Smp>
  void renderTyped(const Volume& volume, const MinMaxMap* map,
                   const TraceParams& params, const isc_frame_buffers& fb);

  uint32_t mWidth, mHeight;
  glm::dmat4 mView{1.0}, mProjection{1.0};
  glm::dmat4 mClipToWorld{1.0};
  std::vector<isc_isosurface> mSurfaces;
  glm::vec4 mBackground{0.0f};
  Material mMaterial;
  isc_method mMethod = ISC_METHOD_MINMAX;
  isc_intersect mIntersect = ISC_INTERSECT_LINEAR;
  int mSecantSteps = 2;
  float mStep = 1.0f;
  int mNode = 8;
  float mBeta = 0.0f;
  int mThreads = 0;
  isc_brick_mode mBrick = ISC_BRICK_AUTO;
  isc_poly_backend mPolyBackend = ISC_POLY_CPU;
  int mBsurfBlock = 1;
  float mBsurfMargin = 2.0f;
  float mBsurfMaxAngle = 30.0f;
  int mParcCell = 4;
  ThreadPool mPool;
  std::vector<ThreadStats> mThreadStats;
  std::vector<int> mSpans;  // per row, the pixel span the box may cover
};

}  // namespace isc
