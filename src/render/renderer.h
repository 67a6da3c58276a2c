/// \file renderer.h
/// \brief One view of a volume: its state (viewport, camera, isosurfaces,
/// method and knobs) and the frame orchestration (ray setup per tile,
/// traversal, shading, output).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "accel/parc.h"
#include "bsurf/box_contour.h"
#include "bsurf/bsurf.h"
#include "bsurf/poly_pass.h"
#include "isocast.h"
#include "render/thread_pool.h"
#include "shade/shade.h"
#include "trace/traverse.h"

namespace isc {

class Volume;
class MinMaxMap;
struct PixelRecord;

struct ThreadStats {
  TraceCounters trace;
  uint64_t raysCast = 0;
  uint64_t raysHit = 0;
  char pad[64];  // keep threads' counters on separate cache lines
};

/// What a saved frame's depth depends on: a frame may start from the
/// previous one only if all of it is unchanged.
struct FrameKey {
  uint64_t volume = 0;
  uint64_t state = 0;  // Renderer::mStateVersion: surfaces, clipping, caps
  float step = 0.0f;
  int mode = -1, secantSteps = 0;
  uint32_t width = 0, height = 0;
  bool operator==(const FrameKey& o) const noexcept {
    return volume == o.volume && state == o.state && step == o.step &&
           mode == o.mode && secantSteps == o.secantSteps &&
           width == o.width && height == o.height;
  }
};

class Renderer {
 public:
  Renderer(uint32_t width, uint32_t height);

  void setViewport(uint32_t width, uint32_t height);
  void setCamera(const isc_camera& camera);
  void setIsosurfaces(const isc_isosurface* surfaces, uint32_t count);
  void setBackground(const float rgba[4]);
  /// Validated and normalized; throws before changing anything.
  void setClipPlanes(const double* planes, uint32_t count);
  void setClipBox(const isc_clip_box* box);
  /// param is the caller's isc_param as an int (validated here).
  void setInt(int param, int32_t value);
  void setFloat(int param, float value);
  int32_t getInt(int param) const;
  float getFloat(int param) const;

  /// Renders into fb (validated first; throws isc::Error before writing).
  void render(const Volume& volume, const isc_frame_buffers& fb,
              isc_frame_stats* stats);

  /// The first visible surface under pixel (x, y), rows top-down.
  void pick(const Volume& volume, uint32_t x, uint32_t y,
            isc_pick_result& result);

  uint32_t width() const noexcept { return mWidth; }
  uint32_t height() const noexcept { return mHeight; }

  /// Heap bytes the renderer holds (isc_renderer_memory_bytes): this
  /// object and every buffer it owns, counted by capacity. Not the
  /// volume's structures, and not what Mesa allocates inside its context.
  uint64_t memoryBytes() const noexcept;

  struct PolyFrame;  // what the polygon pass hands to the ray setup

 private:
  /// What a frame derives from the renderer's state and the volume.
  struct FrameInputs {
    TraceParams params;           // isovalues in stored units, ascending
    int sorted[kMaxIsovalues];    // mLevels index of each isovalue
    IsoRanges isos;               // PARC's ranges
    float capLo = 0.0f, capInvWidth = 1.0f;  // caps: grey of a stored value
  };
  FrameInputs frameInputs(const Volume& volume) const;
  void applyThreads();
  /// The sampling step of this renderer's traversal (1 in exact mode).
  float traversalStep() const noexcept;
  /// The min-max map this renderer's traversal needs on vol.
  MinMaxKey mapKey(const Volume& vol) const;
  /// Traces the frame into fb, or only pixel (pickX, pickY) into *pick.
  template <class T, class Smp>
  void renderTyped(const Volume& volume, const MinMaxMap* map,
                   const FrameInputs& in, const isc_frame_buffers& fb,
                   const PolyFrame& poly, PixelRecord* pick, int pickX, int pickY);
  /// Draws the bounding surface from the saved frame, if it may be used.
  bool drawBoundingSurface(const FrameKey& key, const glm::dmat4& fitted,
                           const Volume& vol, isc_frame_stats& s);
  /// The active box of the last frame (activeBounds) if it still holds
  /// for vol and the surfaces: lo/hi, or nulls.
  void activeBox(const Volume& vol, const double*& lo,
                 const double*& hi) const noexcept;
  /// Draws PARC's macrocell faces for the isovalue ranges.
  void drawParc(const Volume& volume, const IsoRanges& isos,
                const glm::dmat4& fitted, isc_frame_stats& s);

  uint32_t mWidth, mHeight;
  glm::dmat4 mView{1.0}, mProjection{1.0};
  glm::dmat4 mClipToWorld{1.0};
  std::vector<isc_isosurface> mSurfaces;  // as the caller gave them
  struct SortedSurface {
    isc_isosurface surface;
    int callerIndex;
  };
  std::vector<SortedSurface> mLevels;  // sorted by value, no equal values
  float mOpacityThreshold = 0.95f;
  // Clipping: unit-normal world planes, kept where n.p + d >= 0, and a box.
  std::vector<glm::dvec4> mClipPlanes;
  isc_clip_box_mode mClipBoxMode = ISC_CLIP_BOX_OFF;
  glm::dmat4 mClipBoxWorldToBox{1.0};
  glm::dvec3 mClipBoxLo{0.0}, mClipBoxHi{0.0};
  bool mCap = true;
  float mCapLevel = 0.0f, mCapWidth = 0.0f;
  // Bumped by every change a saved frame's depth depends on beyond
  // FrameKey's fields (surfaces, clipping, opacity threshold).
  uint64_t mStateVersion = 0;
  glm::vec4 mBackground{0.0f};
  Material mMaterial;
  isc_method mMethod = ISC_METHOD_MINMAX;
  isc_intersect mIntersect = ISC_INTERSECT_EXACT;
  int mSecantSteps = 2;
  float mStep = 1.0f;
  int mNode = 4;
  float mBeta = 0.0f;
  int mThreads = 0;
  isc_brick_mode mBrick = ISC_BRICK_AUTO;
  isc_poly_backend mPolyBackend = ISC_POLY_CPU;
  int mBsurfBlock = 2;
  float mBsurfMargin = 4.0f;
  float mBsurfMaxAngle = 30.0f;
  int mParcCell = 4;
  bool mBsurfCutViews = false;  // ISC_PARAM_BSURF_CUT_VIEWS
  ThreadPool mPool;
  std::vector<ThreadStats> mThreadStats;
  std::vector<int> mSpans;        // per row, the pixel span the box may cover
  std::vector<int> mActiveSpans;  // the same for the active box (saving frames)
  std::vector<int> mInnerSpans;   // and the pixels surely on the box

  // Image-space bounding surface: the frame saved for the next one (two,
  // so that a frame reads one while writing the other).
  SavedFrame mSaved[2];
  int mSavedCurrent = 0;
  FrameKey mSavedKey;
  BlockGrid mGrid;
  PolyPass mPoly;
  std::vector<float> mEntryCover;  // box faces the saved frame saw from behind
  LineVector<float> mEntryZ;      // this frame's entry depths (markLevelWalls)
  std::vector<uint16_t> mLevelScratch;  // markLevelWalls' working memory
  std::vector<uint8_t> mWallScratch;    // markExitContours' working memory
  // PARC: macrocell ranges and the faces for the last isovalue range.
  BoxContour mContour;  // where the surfaces meet the box's faces
  Silhouette mSilhouette;  // the saved view's, for the frame drawBoundingSurface set up
  ParcCells mParc;
  std::vector<float> mParcQuads;
  size_t mParcQuadCount = 0;
  IsoRanges mParcIsos;  // the ranges mParcQuads were made for
  // activeBounds for the map, volume and state (surfaces) it was found
  // for: a scan of up to 32k nodes, done again only when one changes.
  struct ActiveBox {
    const MinMaxMap* map = nullptr;
    uint64_t volume = 0, state = 0;
    bool any = false;
    double lo[3] = {0.0, 0.0, 0.0}, hi[3] = {0.0, 0.0, 0.0};
  };
  ActiveBox mActive;
  // The last frame's host depth, for pick (a copy, rows as given).
  std::vector<float> mHostCopy;  // the last good frame's host depth (pick)
  std::vector<float> mHostNext;  // this frame's, until it is done
  bool mHostValid = false, mHostEye = false, mHostBottomUp = false;
};

}  // namespace isc
