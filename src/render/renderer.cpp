/// \file renderer.cpp
/// \brief Frame orchestration: validate, fetch (or lazily build) the
/// min-max map, then trace 256 x 4 pixel tiles (frame.h) on the
/// renderer's threads, taken from an atomic counter so slow tiles do not
/// stall a thread.
#include "render/renderer.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "accel/minmax_map.h"
#include "common/error.h"
#include "common/scaled_vec.h"
#include "render/frame.h"
#include "render/params.h"
#include "render/spans.h"
#include "trace/bricked_sampler.h"
#include "volume/bricked.h"
#include "volume/volume.h"

namespace isc {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// What eye depth is divided by: k for a view whose last row is
/// (0, 0, 0, k), a multiple of an affine one and so the same camera (eye
/// coordinates are homogeneous). A projective view (a raw matrix whose
/// last row is not) keeps -z undivided: near w = 0 the divide would make
/// the depth of two roundings of one point differ without bound.
double eyeDepthDivisor(const glm::dmat4& view) {
  const bool affine = view[0][3] == 0.0 && view[1][3] == 0.0 && view[2][3] == 0.0;
  return affine && view[3][3] != 0.0 ? view[3][3] : 1.0;
}

/// m divided by its largest entry (m is invertible, so that is > 0).
glm::dmat3 unitScaled(const glm::dmat3& m) {
  double big = 0.0;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) big = std::max(big, std::fabs(m[c][r]));
  return m / big;
}

bool finite16(const double* m) {
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(m[i])) return false;
  return true;
}

/// How far (voxels) a frame's ray may pass from a box point that the
/// forward matrix projects onto its pixel (raysFollowProjection).
constexpr double kRayMismatch = 1e-3;

/// Whether the rays a frame builds from clipToIndex (the inverse) pass
/// within kRayMismatch of the box's corners and centre that indexToClip
/// (the forward matrix, which PARC's faces, the bounding surface's mesh
/// and the pixel spans are drawn with) puts on their window position; the
/// points at or behind the eye are not tested. Fails where inverting the
/// camera's product loses the rays: a product singular to rounding
/// (reliability finding 60) or a depth range that dwarfs the scene
/// (finding 58).
bool raysFollowProjection(const glm::dmat4& indexToClip, const glm::dmat4& clipToIndex,
                          const int dims[3]) {
  for (int c = 0; c < 9; ++c) {
    const glm::dvec4 p = c < 8 ? boxCorner(dims, c)
                               : 0.5 * (boxCorner(dims, 0) + boxCorner(dims, 7));
    const glm::dvec4 q = indexToClip * p;
    if (!(q.w > 0.0)) continue;
    const double x = q.x / q.w, y = q.y / q.w;
    const glm::dvec4 hn = clipToIndex * glm::dvec4(x, y, -1.0, 1.0);
    const glm::dvec4 hf = clipToIndex * glm::dvec4(x, y, 1.0, 1.0);
    const glm::dvec3 pn = glm::dvec3(hn) * (1.0 / hn.w);
    const glm::dvec3 d = glm::dvec3(hf) * (1.0 / hf.w) - pn;
    const double dd = glm::dot(d, d);
    if (!(dd > 0.0) || !std::isfinite(dd)) return false;
    const glm::dvec3 v = glm::dvec3(p) - pn;
    const glm::dvec3 e = v - (glm::dot(v, d) / dd) * d;
    if (!(glm::dot(e, e) <= kRayMismatch * kRayMismatch)) return false;  // also NaN
  }
  return true;
}

glm::dmat4 toMat(const double* m) {
  glm::dmat4 r;
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) r[c][row] = m[c * 4 + row];
  return r;
}

}  // namespace

namespace {

/// The trilinear field at index-space point p, stored units, in double.
double storedFieldAt(const Volume& vol, const glm::dvec3& p) {
  Ray at{};
  for (int a = 0; a < 3; ++a) at.o[a] = p[a];
  auto get = [&](auto tag) {
    using T = decltype(tag);
    const Sampler<T> S(vol);
    return fieldAt(S.g, S.cellMax, at, 0.0);
  };
  switch (vol.type()) {
    case ISC_VOXEL_UINT8: return get(uint8_t());
    case ISC_VOXEL_INT16: return get(int16_t());
    case ISC_VOXEL_UINT16: return get(uint16_t());
    default: return get(float());
  }
}

/// Undoes the growth of the per-pixel buffers a frame sizes when one of
/// its allocations fails part way: each buffer tracked goes back to its
/// size and gives back the capacity it gained (a failed first frame at
/// 8192 x 8192 kept 2.7 GB and made later, smaller frames fail too: the
/// header's "a failed call changes nothing"). Contents up to the old size
/// are kept, so a saved frame survives.
class GrowthRollback {
 public:
  template <class V>
  void track(V& v) noexcept {
    assert(mCount < kMax);
    if (mCount < kMax) mEntries[mCount++] = {&v, v.size(), v.capacity(), &undo<V>};
  }
  void commit() noexcept { mCount = 0; }
  ~GrowthRollback() {
    for (int i = 0; i < mCount; ++i) mEntries[i].fn(mEntries[i].v, mEntries[i].size, mEntries[i].cap);
  }

 private:
  template <class V>
  static void undo(void* p, size_t size, size_t cap) noexcept {
    V& v = *static_cast<V*>(p);
    if (v.capacity() <= cap) return;
    v.resize(size);  // never larger: no allocation
    // Back to the old capacity, not the old size: a buffer reserved ahead
    // (the block grid, the scratch) must not have to grow again.
    try {
      V back;
      back.reserve(cap);
      back.assign(v.begin(), v.end());
      v.swap(back);
    } catch (...) {
      v.shrink_to_fit();  // libstdc++ keeps the buffer if this cannot allocate
    }
  }
  struct Entry {
    void* v;
    size_t size, cap;
    void (*fn)(void*, size_t, size_t) noexcept;
  };
  static constexpr int kMax = 24;  // render() tracks 18
  Entry mEntries[kMax];
  int mCount = 0;
};

}  // namespace

Renderer::Renderer(uint32_t width, uint32_t height) {
  mWidth = mHeight = 0;
  setViewport(width, height);
  mSurfaces.reserve(ISC_MAX_ISOSURFACES);
  applyThreads();
}

void Renderer::setViewport(uint32_t width, uint32_t height) {
  if (width < 1 || height < 1 || width > ISC_MAX_VIEWPORT ||
      height > ISC_MAX_VIEWPORT)
    fail(ISC_ERROR_INVALID_ARGUMENT, "viewport %ux%u is outside [1, %u]",
         width, height, ISC_MAX_VIEWPORT);
  // May throw: nothing changed.
  std::vector<int> spans(size_t(height) * 2), activeSpans(spans.size()), inner(spans.size());
  mSpans.swap(spans);
  mActiveSpans.swap(activeSpans);
  mInnerSpans.swap(inner);
  if (width != mWidth || height != mHeight) mHostValid = false;  // another layout
  mWidth = width;
  mHeight = height;
}

uint64_t Renderer::memoryBytes() const noexcept {
  auto bytes = [](const auto& v) -> uint64_t {
    return uint64_t(v.capacity()) * sizeof(typename std::decay_t<decltype(v)>::value_type);
  };
  uint64_t n = sizeof(Renderer);
  n += bytes(mSurfaces) + bytes(mLevels) + bytes(mClipPlanes);
  n += mPool.memoryBytes() + bytes(mThreadStats) + bytes(mSpans) +
       bytes(mActiveSpans) + bytes(mInnerSpans);
  n += mSaved[0].memoryBytes() + mSaved[1].memoryBytes() + mGrid.memoryBytes();
  n += mPoly.memoryBytes() + bytes(mEntryCover) + bytes(mEntryZ) +
       bytes(mLevelScratch) + bytes(mWallScratch);
  n += mParc.memoryBytes() + bytes(mParcQuads) + mContour.memoryBytes();
  n += bytes(mHostCopy) + bytes(mHostNext);
  return n;
}

void Renderer::setCamera(const isc_camera& camera) {
  if (!finite16(camera.view) || !finite16(camera.projection))
    fail(ISC_ERROR_INVALID_ARGUMENT, "camera matrices must be finite");
  const glm::dmat4 v = toMat(camera.view), p = toMat(camera.projection);
  const glm::dmat4 vp = p * v;
  const double det = glm::determinant(vp);
  if (!std::isfinite(det) || det == 0.0)
    fail(ISC_ERROR_INVALID_ARGUMENT, "projection * view is singular");
  const glm::dmat4 inv = glm::inverse(vp);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(inv[c][r]))
        fail(ISC_ERROR_INVALID_ARGUMENT, "projection * view is singular");
  mView = v;
  mProjection = p;
  mClipToWorld = inv;
}

void Renderer::setIsosurfaces(const isc_isosurface* s, uint32_t count) {
  if (count > ISC_MAX_ISOSURFACES)
    fail(ISC_ERROR_INVALID_ARGUMENT, "%u isosurfaces exceed the maximum of %u",
         count, ISC_MAX_ISOSURFACES);
  if (count > 0 && !s)
    fail(ISC_ERROR_INVALID_ARGUMENT, "surfaces is NULL with count %u", count);
  for (uint32_t i = 0; i < count; ++i) {
    if (!std::isfinite(s[i].value))
      fail(ISC_ERROR_INVALID_ARGUMENT, "isosurface %u: value is not finite", i);
    for (int c = 0; c < 4; ++c)
      if (!(s[i].rgba[c] >= 0.0f && s[i].rgba[c] <= 1.0f))
        fail(ISC_ERROR_INVALID_ARGUMENT,
             "isosurface %u: rgba[%d] is outside [0, 1]", i, c);
  }
  // Sorted by value (stable), equal values after the first dropped; built
  // apart, so a failed allocation leaves the old surfaces.
  std::vector<SortedSurface> levels;
  levels.reserve(count);
  for (uint32_t i = 0; i < count; ++i) levels.push_back({s[i], int(i)});
  std::stable_sort(levels.begin(), levels.end(),
                   [](const SortedSurface& a, const SortedSurface& b) {
                     return a.surface.value < b.surface.value;
                   });
  levels.erase(std::unique(levels.begin(), levels.end(),
                           [](const SortedSurface& a, const SortedSurface& b) {
                             return a.surface.value == b.surface.value;
                           }),
               levels.end());
  mSurfaces.assign(s, s + count);  // reserved at create: cannot throw
  mLevels.swap(levels);
  ++mStateVersion;  // new surfaces: no saved frame applies (FrameKey)
}

void Renderer::setClipPlanes(const double* planes, uint32_t count) {
  if (count > ISC_MAX_CLIP_PLANES)
    fail(ISC_ERROR_INVALID_ARGUMENT, "%u clip planes exceed the maximum of %u",
         count, ISC_MAX_CLIP_PLANES);
  std::vector<glm::dvec4> next;
  for (uint32_t i = 0; i < count; ++i) {
    const glm::dvec4 q(planes[4 * i], planes[4 * i + 1], planes[4 * i + 2],
                       planes[4 * i + 3]);
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(q[c]))
        fail(ISC_ERROR_INVALID_ARGUMENT, "clip plane %u: component %d is not finite",
             i, c);
    // Scaled by the largest component first, so that no square over- or
    // underflows for finite planes (1e300 or 1e-200 components).
    const double big = std::max({std::fabs(q.x), std::fabs(q.y), std::fabs(q.z)});
    if (!(big > 0.0))
      fail(ISC_ERROR_INVALID_ARGUMENT, "clip plane %u: (a, b, c) is zero", i);
    const glm::dvec4 u = q / big;
    const double n = std::sqrt(u.x * u.x + u.y * u.y + u.z * u.z);
    const glm::dvec4 unit = u / n;  // unit normal: distances in world units
    if (!std::isfinite(unit.w))
      fail(ISC_ERROR_INVALID_ARGUMENT,
           "clip plane %u: d / |(a, b, c)| is not finite (the plane lies at infinity)", i);
    next.push_back(unit);
  }
  mClipPlanes.swap(next);
  ++mStateVersion;
}

void Renderer::setClipBox(const isc_clip_box* box) {
  // The size first: nothing past it is read from a shorter struct.
  if (box && box->struct_size != sizeof(isc_clip_box))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "box.struct_size = %u, expected %zu (call isc_clip_box_init)",
         box->struct_size, sizeof(isc_clip_box));
  if (!box || box->mode == ISC_CLIP_BOX_OFF) {
    mClipBoxMode = ISC_CLIP_BOX_OFF;
    ++mStateVersion;
    return;
  }
  if (box->mode != ISC_CLIP_BOX_INSIDE && box->mode != ISC_CLIP_BOX_OUTSIDE)
    fail(ISC_ERROR_INVALID_ARGUMENT, "box.mode = %d is not an isc_clip_box_mode",
         int(box->mode));
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(box->lo[a]) || !std::isfinite(box->hi[a]) ||
        !(box->lo[a] <= box->hi[a]))
      fail(ISC_ERROR_INVALID_ARGUMENT,
           "box axis %d: [%g, %g] is not a finite range with lo <= hi", a,
           box->lo[a], box->hi[a]);
  const double* m = box->box_to_world;
  if (!finite16(m) || m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0)
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "box.box_to_world must be finite and affine (last row 0 0 0 1)");
  const glm::dmat4 b = toMat(m);
  const double det = glm::determinant(glm::dmat3(b));
  if (!(std::fabs(det) > 0.0) || !std::isfinite(det))
    fail(ISC_ERROR_INVALID_ARGUMENT, "box.box_to_world is singular");
  const glm::dmat4 inv = glm::inverse(b);
  if (!finite16(&inv[0][0]))
    fail(ISC_ERROR_INVALID_ARGUMENT, "box.box_to_world is singular");
  mClipBoxMode = isc_clip_box_mode(box->mode);
  mClipBoxWorldToBox = inv;
  mClipBoxLo = glm::dvec3(box->lo[0], box->lo[1], box->lo[2]);
  mClipBoxHi = glm::dvec3(box->hi[0], box->hi[1], box->hi[2]);
  ++mStateVersion;
}

void Renderer::setBackground(const float rgba[4]) {
  for (int c = 0; c < 4; ++c)
    if (!(rgba[c] >= 0.0f && rgba[c] <= 1.0f))
      fail(ISC_ERROR_INVALID_ARGUMENT, "background rgba[%d] is outside [0, 1]",
           c);
  mBackground = glm::vec4(rgba[0], rgba[1], rgba[2], rgba[3]);
}

static const ParamInfo& checkParam(int param, bool isFloat) {
  const ParamInfo* info = findParam(param);
  if (!info) fail(ISC_ERROR_INVALID_ARGUMENT, "unknown parameter %d", param);
  if (info->isFloat != isFloat)
    fail(ISC_ERROR_INVALID_ARGUMENT, "parameter %s is %s, not %s", info->name,
         info->isFloat ? "a float" : "an int", isFloat ? "a float" : "an int");
  return *info;
}

void Renderer::setInt(int param, int32_t value) {
  const ParamInfo& info = checkParam(param, false);
  if (value < info.min || value > info.max)
    fail(ISC_ERROR_INVALID_ARGUMENT, "%s = %d is outside [%g, %g]", info.name,
         value, info.min, info.max);
  switch (param) {
    case ISC_PARAM_METHOD: mMethod = isc_method(value); break;
    case ISC_PARAM_INTERSECT: mIntersect = isc_intersect(value); break;
    case ISC_PARAM_SECANT_STEPS: mSecantSteps = value; break;
    case ISC_PARAM_MINMAX_NODE: mNode = value; break;
    case ISC_PARAM_BRICK: mBrick = isc_brick_mode(value); break;
    case ISC_PARAM_POLY_BACKEND:
#ifndef ISC_HAVE_OSMESA
      if (value == ISC_POLY_GL)
        fail(ISC_ERROR_UNSUPPORTED,
             "poly_backend gl: this library was built without OSMesa");
#endif
      mPolyBackend = isc_poly_backend(value);
      break;
    case ISC_PARAM_BSURF_BLOCK: mBsurfBlock = value; break;
    case ISC_PARAM_PARC_CELL: mParcCell = value; break;
    case ISC_PARAM_BSURF_CUT_VIEWS: mBsurfCutViews = value != 0; break;
    case ISC_PARAM_CAP:
      mCap = value != 0;
      ++mStateVersion;
      break;
    case ISC_PARAM_THREADS: {
      const int old = mThreads;
      mThreads = value;
      try {
        applyThreads();
      } catch (...) {
        mThreads = old;
        throw;
      }
      break;
    }
    default: break;
  }
}

void Renderer::setFloat(int param, float value) {
  const ParamInfo& info = checkParam(param, true);
  // Compared in float: the bounds as a float caller can pass them.
  if (!std::isfinite(value) || value < float(info.min) || value > float(info.max))
    fail(ISC_ERROR_INVALID_ARGUMENT, "%s = %g is outside [%g, %g]", info.name,
         double(value), info.min, info.max);
  switch (param) {
    case ISC_PARAM_STEP: mStep = value; break;
    case ISC_PARAM_MINMAX_BETA: mBeta = value; break;
    case ISC_PARAM_BSURF_MARGIN: mBsurfMargin = value; break;
    case ISC_PARAM_BSURF_MAX_ANGLE: mBsurfMaxAngle = value; break;
    case ISC_PARAM_AMBIENT: mMaterial.ambient = value; break;
    case ISC_PARAM_DIFFUSE: mMaterial.diffuse = value; break;
    case ISC_PARAM_SPECULAR: mMaterial.specular = value; break;
    case ISC_PARAM_SHININESS: mMaterial.shininess = value; break;
    case ISC_PARAM_OPACITY_THRESHOLD:
      mOpacityThreshold = value;
      ++mStateVersion;
      break;
    case ISC_PARAM_CAP_LEVEL: mCapLevel = value; break;
    case ISC_PARAM_CAP_WIDTH: mCapWidth = value; break;
    default: break;
  }
}

int32_t Renderer::getInt(int param) const {
  checkParam(param, false);
  switch (param) {
    case ISC_PARAM_METHOD: return mMethod;
    case ISC_PARAM_INTERSECT: return mIntersect;
    case ISC_PARAM_SECANT_STEPS: return mSecantSteps;
    case ISC_PARAM_MINMAX_NODE: return mNode;
    case ISC_PARAM_THREADS: return mThreads;
    case ISC_PARAM_BRICK: return mBrick;
    case ISC_PARAM_POLY_BACKEND: return mPolyBackend;
    case ISC_PARAM_BSURF_BLOCK: return mBsurfBlock;
    case ISC_PARAM_PARC_CELL: return mParcCell;
    case ISC_PARAM_BSURF_CUT_VIEWS: return mBsurfCutViews ? 1 : 0;
    case ISC_PARAM_CAP: return mCap ? 1 : 0;
    default: return 0;
  }
}

float Renderer::getFloat(int param) const {
  checkParam(param, true);
  switch (param) {
    case ISC_PARAM_STEP: return mStep;
    case ISC_PARAM_MINMAX_BETA: return mBeta;
    case ISC_PARAM_BSURF_MARGIN: return mBsurfMargin;
    case ISC_PARAM_BSURF_MAX_ANGLE: return mBsurfMaxAngle;
    case ISC_PARAM_AMBIENT: return mMaterial.ambient;
    case ISC_PARAM_DIFFUSE: return mMaterial.diffuse;
    case ISC_PARAM_SPECULAR: return mMaterial.specular;
    case ISC_PARAM_SHININESS: return mMaterial.shininess;
    case ISC_PARAM_OPACITY_THRESHOLD: return mOpacityThreshold;
    case ISC_PARAM_CAP_LEVEL: return mCapLevel;
    case ISC_PARAM_CAP_WIDTH: return mCapWidth;
    default: return 0.0f;
  }
}

float Renderer::traversalStep() const noexcept {
  // Exact mode walks cells whatever ISC_PARAM_STEP says (the header: unused
  // there), so its map and its node tests are those of step 1; the step
  // set used to widen the map's aprons and lengthen the node tests' segments.
  return mIntersect == ISC_INTERSECT_EXACT ? 1.0f : mStep;
}

MinMaxKey Renderer::mapKey(const Volume& vol) const {
  return MinMaxKey::forTraversal(mNode, mBeta, traversalStep(), vol.dims());
}

void Renderer::applyThreads() {
  int n = mThreads;
  if (n == 0) n = ThreadPool::availableCores();
  std::vector<ThreadStats> stats(static_cast<size_t>(n));
  // The pool keeps its size if it cannot grow. The polygon pass keeps a
  // buffer per raster thread, sized here, in the setter, rather than in the
  // next render; if that fails, the pool goes back, so a failure changes
  // nothing (sized first, the buffers stayed grown).
  const int old = mPool.size();
  mPool.resize(n);
  if (mPoly.width() > 0) {
    try {
      mPoly.resize(mPoly.width(), mPoly.height(), n, mPoly.hasFar());
    } catch (...) {
      mPool.resize(old);  // fewer workers: joins, allocates nothing
      throw;
    }
  }
  mThreadStats.swap(stats);
}

void Renderer::activeBox(const Volume& vol, const double*& lo,
                         const double*& hi) const noexcept {
  // Any map's box holds for the field and the surfaces it was found for.
  static const double none[2][3] = {{HUGE_VAL, HUGE_VAL, HUGE_VAL},
                                    {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}};
  lo = hi = nullptr;
  if (!mActive.map || mActive.volume != vol.id() ||
      mActive.state != mStateVersion)
    return;
  // none: no point reaches an isovalue.
  lo = mActive.any ? mActive.lo : none[0];
  hi = mActive.any ? mActive.hi : none[1];
}

bool Renderer::drawBoundingSurface(const FrameKey& key,
                                   const glm::dmat4& fitted, const Volume& vol,
                                   isc_frame_stats& s) {
  const SavedFrame& prev = mSaved[mSavedCurrent];
  if (!prev.valid || !(key == mSavedKey)) return false;
  // The rotation between the two views, from the trace of R_new R_old^T.
  const glm::dmat3 r = glm::dmat3(mView) * glm::transpose(prev.viewRotation);
  const double c = std::max(-1.0, std::min(1.0, 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0)));
  if (std::acos(c) * (180.0 / M_PI) > double(mBsurfMaxAngle) + 1e-9) return false;
  const auto t0 = Clock::now();
  mGrid.build(prev, mBsurfBlock, mPool);
  s.ms_surface = msSince(t0);
  mPoly.resize(int(mWidth), int(mHeight), mPool.size(), false);
  const glm::dmat4 m = fitted * inverseScaled(prev.indexToClip);
  const PolyPass::Result res = mPoly.drawMesh(mGrid, m, mPolyBackend, mPool);
  s.ms_surface += res.msSurface;
  s.ms_polygon = res.msPolygon;
  s.polygons = res.polygons;
  const auto t1 = Clock::now();
  const int caps = mPoly.drawNearCaps(mGrid, m);
  const int savedNear = prev.nearCut ? mPoly.drawSavedNearPlane(mGrid, m) : 0;
  const double *activeLo, *activeHi;
  activeBox(vol, activeLo, activeHi);
  mSilhouette = savedSilhouette(prev.indexToClip, prev.width, prev.height, vol.dims(),
                                activeLo, activeHi);
  const int wedges = caps < 0 ? 0 : mPoly.drawSilhouetteWedges(mSilhouette, fitted);
  s.ms_polygon += msSince(t1);
  if (caps < 0) return false;  // the near plane reaches behind the saved eye
  // No silhouette to tell (a corner behind the saved eye): a full frame,
  // unless every saved ray met the box (the eye inside it), so no saved
  // pixel lies beside a silhouette.
  const auto prevEnd = prev.kind.begin() + long(prev.width) * prev.height;
  if (wedges < 0 && std::find(prev.kind.begin(), prevEnd, uint8_t(kNoBox)) != prevEnd)
    return false;
  s.polygons += uint64_t(caps) + uint64_t(savedNear) + uint64_t(std::max(wedges, 0));
  return true;
}

void Renderer::drawParc(const Volume& vol, const IsoRanges& isos,
                        const glm::dmat4& fitted, isc_frame_stats& s) {
  const auto t0 = Clock::now();
  // The macrocells and faces are the renderer's, but built for the volume:
  // its ISC_LIMIT_MAX_MEMORY bounds them too (macrocells of 2 on a noisy
  // volume have hundreds of MB of faces), checked before they grow. A new
  // volume's or macrocell size's are built apart, so that a failure keeps
  // the cache of the old ones.
  const bool newCells = mParc.volumeId() != vol.id() || mParc.k() != mParcCell;
  if (newCells) {
    const Volume::Reservation ranges(vol, ParcCells::rangeBytes(vol, mParcCell),
                                     "PARC's macrocell ranges");
    ParcCells cells;
    cells.build(vol, mParcCell);
    const size_t quads = cells.faceCount(isos);
    const Volume::Reservation faces(vol, uint64_t(quads) * 12 * sizeof(float),
                                    "PARC's macrocell ranges and faces");
    std::vector<float> quadVerts;
    cells.faces(isos, quads, quadVerts);
    mParc = std::move(cells);
    mParcQuads.swap(quadVerts);
    mParcQuadCount = quads;
    mParcIsos = isos;
  } else if (!(isos == mParcIsos)) {
    const size_t quads = mParc.faceCount(isos);
    const Volume::Reservation faces(
        vol, mParc.memoryBytes() + uint64_t(quads) * 12 * sizeof(float),
        "PARC's macrocell ranges and faces");
    mParc.faces(isos, quads, mParcQuads);  // throws before writing anything
    mParcQuadCount = quads;
    mParcIsos = isos;
  }
  s.ms_surface = msSince(t0);
  mPoly.resize(int(mWidth), int(mHeight), mPool.size(), true);
  const PolyPass::Result res = mPoly.drawQuads(
      mParcQuads.data(), mParcQuadCount, fitted, mPolyBackend, mPool,
      nearPlaneCutsBox(fitted, vol.dims()));
  s.ms_polygon = res.msPolygon;
  s.polygons = res.polygons;
}

template <class T, class Smp>
void Renderer::renderTyped(const Volume& vol, const MinMaxMap* map,
                           const FrameInputs& in, const isc_frame_buffers& fb,
                           const PolyFrame& poly, PixelRecord* pick, int pickX,
                           int pickY) {
  FrameT<T, Smp> f(vol);
  f.params = in.params;
  f.levelsOrNull = nullptr;
  if (map) {
    f.levels = makeLevelStack<T>(*map, in.params.step);
    chooseTopLevel(f.levels, f.params);
    f.levelsOrNull = &f.levels;
    if (mActive.map != map || mActive.volume != vol.id() || mActive.state != mStateVersion) {
      mActive.any = activeBounds(f.levels, f.params, mActive.lo, mActive.hi,
                                 [&](int n, auto&& body) { mPool.runSplit(n, body); });
      mActive.map = map;
      mActive.volume = vol.id();
      mActive.state = mStateVersion;
    }
    f.activeClip = true;
    f.activeNone = !mActive.any;
    for (int a = 0; a < 3; ++a) {
      f.activeLo[a] = mActive.lo[a];
      f.activeHi[a] = mActive.hi[a];
    }
  }
  for (int a = 0; a < 3; ++a) f.dims[a] = vol.dim(a);
  const double w = mWidth, h = mHeight;
  // Window (x,y) -> ndc (2x/w - 1, 2y/h - 1); clip -> index space.
  const glm::dmat4 clipToIndex = vol.worldToIndex() * mClipToWorld;
  auto plane = [&](double z, glm::dvec4& base, glm::dvec4& dx,
                   glm::dvec4& dy) {
    base = clipToIndex * glm::dvec4(-1.0, -1.0, z, 1.0);
    dx = clipToIndex * glm::dvec4(2.0 / w, 0.0, 0.0, 0.0);
    dy = clipToIndex * glm::dvec4(0.0, 2.0 / h, 0.0, 0.0);
  };
  plane(-1.0, f.nearBase, f.nearDx, f.nearDy);
  plane(1.0, f.farBase, f.farDx, f.farDy);
  f.clipToIndex = clipToIndex;
  f.projection = mProjection;
  f.invProjection = glm::inverse(mProjection);
  f.indexToEye = mView * vol.indexToWorld();
  f.viewW = eyeDepthDivisor(mView);
  f.indexToClip = mProjection * f.indexToEye;
  f.gradToWorld = unitScaled(vol.gradientToWorld());
  f.indexDirToWorld = unitScaled(glm::dmat3(vol.indexToWorld()));
  for (int j = 0; j < in.params.count; ++j) {
    const float* c = mLevels[size_t(in.sorted[j])].surface.rgba;
    f.color[j] = glm::vec3(c[0], c[1], c[2]);
    f.alpha[j] = c[3];
  }
  f.opacityThreshold = mOpacityThreshold;
  // Clip planes as index-space planes (a plane is a row vector: p_world =
  // M p_index gives plane_index = M^T plane_world), the box likewise.
  const glm::dmat4& m = vol.indexToWorld();
  f.planeCount = int(mClipPlanes.size());
  for (int i = 0; i < f.planeCount; ++i) f.planes[i] = glm::transpose(m) * mClipPlanes[size_t(i)];
  f.boxMode = mClipBoxMode;
  f.indexToBox = mClipBoxWorldToBox * m;
  f.boxLo = mClipBoxLo;
  f.boxHi = mClipBoxHi;
  f.clipping = f.planeCount > 0 || f.boxMode != ISC_CLIP_BOX_OFF;
  f.cap = mCap;
  f.capLo = in.capLo;
  f.capInvWidth = in.capInvWidth;
  f.background = mBackground;
  for (int c = 0; c < 4; ++c) f.backgroundBytes[c] = toByte(mBackground[c]);
  f.material = mMaterial;
  f.width = int(mWidth);
  f.height = int(mHeight);
  f.rgba = fb.rgba;
  f.rgbaPitch = fb.rgba_pitch;
  f.depth = fb.depth;
  f.depthPitch = fb.depth_pitch;
  f.depthEye = fb.depth_mode == ISC_DEPTH_EYE;
  f.noDepth = f.depthEye ? std::numeric_limits<float>::infinity() : 1.0f;
  f.bottomUp = (fb.flags & ISC_FRAME_BOTTOM_UP) != 0;
  f.host = fb.host_depth;
  f.hostPitch = fb.host_depth_pitch;
  f.hostEye = fb.host_depth_mode == ISC_DEPTH_EYE;
  f.stats = mThreadStats.data();
  f.poly = &poly;
  // Per row, the pixels whose rays may meet the box (spans) and the active
  // box (activeSpans); the rays of the others cross nothing. A cap may lie
  // outside the active box, so frames that draw caps have no active spans.
  // A frame that saves nothing for the next needs only the active box's
  // pixels. One that saves its depth (isbs, isbs-full) needs the box's too:
  // a pixel outside the active box still saves its kind (miss or no box),
  // and, with clip planes or host depth, its entry level or host geometry,
  // which only its own trace finds.
  const glm::dvec3 boxLo(0.0), boxHi(f.dims[0] - 1, f.dims[1] - 1, f.dims[2] - 1);
  const bool active = f.activeClip && !(f.clipping && f.cap) &&
                      !(poly.saveZ && (f.clipping || f.host));
  glm::dvec3 activeLo = boxLo, activeHi = boxHi;
  bool activeEmpty = false;
  if (active) {
    for (int a = 0; a < 3; ++a) {
      activeLo[a] = std::max(activeLo[a], f.activeLo[a]);
      activeHi[a] = std::min(activeHi[a], f.activeHi[a]);
    }
    activeEmpty = f.activeNone || !(activeLo.x <= activeHi.x && activeLo.y <= activeHi.y &&
                                    activeLo.z <= activeHi.z);
  }
  auto spansOf = [&](const glm::dvec3& lo, const glm::dvec3& hi, bool empty, int* out,
                     int* inner) {
    if (empty)
      std::fill(out, out + 2 * size_t(f.height), 0);
    else
      screenSpans(f.indexToClip, lo, hi, f.width, f.height, out, inner);
  };
  // Both kinds of span: the pixels between them save a miss without a ray
  // where their rays surely meet the box (innerSpans).
  const bool both = active && poly.saveZ;
  if (active && !poly.saveZ)
    spansOf(activeLo, activeHi, activeEmpty, mSpans.data(), nullptr);
  else
    spansOf(boxLo, boxHi, false, mSpans.data(), both ? mInnerSpans.data() : nullptr);
  if (both) spansOf(activeLo, activeHi, activeEmpty, mActiveSpans.data(), nullptr);
  f.activeSpans = both ? mActiveSpans.data() : mSpans.data();
  f.innerSpans = both ? mInnerSpans.data() : nullptr;
  if (pick) {
    // A pixel the frame culls as missing the box shows nothing, so the pick
    // misses too (they differ only where rounding decides, e.g. a volume
    // 1e20 from the origin).
    if (pickX >= mSpans[size_t(2 * pickY)] && pickX < mSpans[size_t(2 * pickY + 1)])
      tracePixel(f, pickX, pickY, nullptr, nullptr, mThreadStats[0], pick);
    return;
  }
  f.spans = mSpans.data();
  f.tilesX = (f.width + kFrameTileX - 1) / kFrameTileX;
  f.tileCount = f.tilesX * ((f.height + kFrameTileY - 1) / kFrameTileY);
  mPool.run(&tileTask<T, Smp>, &f);
  // Misses that left the box beside a surface meeting a face the rays
  // leave through (only back faces are left through).
  if (poly.saveContour && (poly.saveContour->markedFaces() & ~frontFaces(poly.fitted, f.dims))) {
    mWallScratch.resize(2 * size_t(f.width) + 2);  // within what render() reserved
    markExitContours(f, mWallScratch.data());
  }
}

Renderer::FrameInputs Renderer::frameInputs(const Volume& vol) const {
  if (mLevels.empty())
    fail(ISC_ERROR_INVALID_OPERATION,
         "no isosurface set (call isc_renderer_set_isosurfaces first)");
  FrameInputs in;
  // The surfaces in the order of their stored values (the rescale slope
  // is > 0, so the order of the given values); values equal once rounded
  // to float are one.
  struct S {
    float stored;
    double exact;  // before rounding, for exact mode
    int index;
  } order[kMaxIsovalues];
  int n = 0;
  for (size_t i = 0; i < mLevels.size(); ++i) {
    const double v = vol.toStored(mLevels[i].surface.value);
    order[n++] = {float(v), v, int(i)};
  }
  // Insertion sort, stable (std::stable_sort may allocate, and a frame
  // after the first must not).
  for (int i = 1; i < n; ++i)
    for (int k = i; k > 0 && order[k].stored < order[k - 1].stored; --k)
      std::swap(order[k], order[k - 1]);
  float stored[kMaxIsovalues];
  double exact[kMaxIsovalues];
  int kept = 0;
  for (int i = 0; i < n; ++i) {
    if (kept > 0 && order[i].stored == stored[kept - 1]) continue;
    stored[kept] = order[i].stored;
    exact[kept] = order[i].exact;
    in.sorted[kept++] = order[i].index;
  }
  // Lerps round: a sample may lie a few ulps of the data's magnitude past
  // its corners (a + f (b - a) at f = 1 is not b), integer voxels too
  // (reliability finding 46: int16 corners -18 and 485 sampled -18.00002
  // at a face, under the isovalue -18.0000019). Never skip a node whose
  // range comes within that (about 4.5 ulps for three lerps) of an
  // isovalue; for float voxels also within 4 ulps of the isovalue itself.
  const float eps = std::numeric_limits<float>::epsilon();
  // The magnitude of the finite voxels: a lerp with an infinite corner is
  // not near any isovalue (an infinite voxel used to turn the tolerance
  // off, and min-max then skipped finding 46's crossings again).
  const float mag = std::max(1.0f, vol.finiteMagnitude());
  float tol = 8.0f * eps * mag;
  if (vol.type() == ISC_VOXEL_FLOAT32)
    for (int j = 0; j < kept; ++j)
      tol = std::max(tol, 4.0f * eps * std::max(1.0f, std::fabs(stored[j])));
  in.params.setIsovalues(stored, kept, tol, exact);
  in.params.step = traversalStep();
  in.params.secantSteps = mSecantSteps;
  in.params.mode = mIntersect;
  in.isos.count = kept;
  for (int j = 0; j < kept; ++j) {
    in.isos.lo[j] = in.params.isoLo[j];
    in.isos.hi[j] = in.params.isoHi[j];
  }
  // The caps' window in stored units: grey = (rescaled - lo) / width.
  double lo, width;
  if (mCapWidth > 0.0f) {
    lo = double(mCapLevel) - 0.5 * double(mCapWidth);
    width = mCapWidth;
  } else {
    const double a = vol.minStored() * vol.slope() + vol.intercept();
    const double b = vol.maxStored() * vol.slope() + vol.intercept();
    lo = std::min(a, b);
    width = std::fabs(b - a);
  }
  if (!(width > 0.0) || !std::isfinite(width)) width = 1.0;
  // rescaled = slope s + intercept, so grey = (s - (lo - icpt)/slope) * slope/width.
  in.capLo = float((lo - vol.intercept()) / vol.slope());
  in.capInvWidth = float(vol.slope() / width);
  return in;
}

void Renderer::render(const Volume& vol, const isc_frame_buffers& fb,
                      isc_frame_stats* stats) {
  const auto tStart = Clock::now();
  if (fb.struct_size != sizeof(isc_frame_buffers))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "fb.struct_size = %u, expected %zu (call isc_frame_buffers_init)",
         fb.struct_size, sizeof(isc_frame_buffers));
  if (fb.rgba && fb.rgba_pitch < size_t(mWidth) * 4)
    fail(ISC_ERROR_INVALID_ARGUMENT, "rgba_pitch %zu < 4 * width (%u)",
         fb.rgba_pitch, 4 * mWidth);
  if (fb.depth && fb.depth_pitch < size_t(mWidth) * 4)
    fail(ISC_ERROR_INVALID_ARGUMENT, "depth_pitch %zu < 4 * width (%u)",
         fb.depth_pitch, 4 * mWidth);
  if (fb.depth && (fb.depth_pitch % alignof(float) != 0 ||
                   reinterpret_cast<uintptr_t>(fb.depth) % alignof(float) != 0))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "depth buffer and depth_pitch must be 4-byte aligned");
  if (fb.depth_mode != ISC_DEPTH_WINDOW_Z && fb.depth_mode != ISC_DEPTH_EYE)
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown depth_mode %d", fb.depth_mode);
  if (fb.flags & ~uint32_t(ISC_FRAME_BOTTOM_UP))
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown bits in fb.flags (0x%x)",
         fb.flags);
  if (fb.host_depth) {
    if (fb.host_depth_pitch < size_t(mWidth) * 4)
      fail(ISC_ERROR_INVALID_ARGUMENT, "host_depth_pitch %zu < 4 * width (%u)",
           fb.host_depth_pitch, 4 * mWidth);
    if (fb.host_depth_pitch % alignof(float) != 0 ||
        reinterpret_cast<uintptr_t>(fb.host_depth) % alignof(float) != 0)
      fail(ISC_ERROR_INVALID_ARGUMENT,
           "host_depth buffer and host_depth_pitch must be 4-byte aligned");
    if (fb.host_depth_mode != ISC_DEPTH_WINDOW_Z && fb.host_depth_mode != ISC_DEPTH_EYE)
      fail(ISC_ERROR_INVALID_ARGUMENT, "unknown host_depth_mode %d", fb.host_depth_mode);
  }
  // Older callers may pass a shorter struct; only its prefix is written.
  if (stats && stats->struct_size < sizeof(uint32_t))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "stats.struct_size = %u is too small (call isc_frame_stats_init)",
         stats->struct_size);
  const FrameInputs in = frameInputs(vol);
  const TraceParams& params = in.params;

  const MinMaxMap* map = nullptr;
  if (mMethod == ISC_METHOD_MINMAX || mMethod == ISC_METHOD_ISBS_FULL)
    map = &vol.minMaxMap(mapKey(vol), mPool.size());
  // Bricked voxels (built once per volume, before anything is drawn):
  // always with ISC_BRICK_ON; with AUTO for the methods they speed up
  // (minmax and isbs-full, 15-25% on CT: docs/bricking.md) when the copy
  // fits the volume's memory limit, else from the caller's voxels.
  const bool brick =
      mBrick == ISC_BRICK_ON ||
      (mBrick == ISC_BRICK_AUTO &&
       (mMethod == ISC_METHOD_MINMAX || mMethod == ISC_METHOD_ISBS_FULL) && vol.brickedFits());
  if (brick) vol.bricked(mPool.size());
  // The host's depth, kept for isc_renderer_pick (allocated by the first
  // frame of a viewport that has one). Copied before the frame, which may
  // write it if the caller's output is the same buffer, and kept once the
  // frame is done: a failed frame leaves pick the last good one's.
  const size_t pixels = size_t(mWidth) * mHeight;
  GrowthRollback growth;
  growth.track(mHostNext);
  growth.track(mHostCopy);
  if (fb.host_depth) {
    mHostNext.resize(pixels);
    mHostCopy.resize(pixels);  // kept as it was if the size is the same
    for (uint32_t y = 0; y < mHeight; ++y)
      std::memcpy(mHostNext.data() + size_t(y) * mWidth,
                  reinterpret_cast<const uint8_t*>(fb.host_depth) + y * fb.host_depth_pitch,
                  size_t(mWidth) * 4);
  }

  isc_frame_stats s;
  std::memset(&s, 0, sizeof s);
  s.struct_size = sizeof s;
  s.full_frame = 1;
  const glm::dmat4 indexToClip = mProjection * mView * vol.indexToWorld();
  bool nearRaised;
  const bool clipping = !mClipPlanes.empty() || mClipBoxMode != ISC_CLIP_BOX_OFF;
  const bool nearCut = nearPlaneCutsBox(indexToClip, vol.dims());
  // Where rays start inside the box, isbs-full frames are min-max frames
  // unless asked otherwise (ISC_PARAM_BSURF_CUT_VIEWS): every pixel's ray
  // is set up and tested there, which costs more than the surface saves.
  const bool isbs = mMethod == ISC_METHOD_ISBS ||
                    (mMethod == ISC_METHOD_ISBS_FULL && (mBsurfCutViews || !(clipping || nearCut)));
  double farZ;
  bool depthResolved;
  const glm::dmat4 fitted = fitDepthToBox(indexToClip, vol.dims(), &nearRaised,
                                          isbs ? double(mBsurfMargin) : 0.0, &farZ,
                                          &depthResolved);
  // Faces (PARC's, the bounding surface's mesh) bound the rays only where
  // window z tells the box's depths apart and the rays, built from the
  // inverse, follow the forward matrix the faces are drawn with; elsewhere
  // frames search every ray, as min-max frames (reliability findings 58
  // and 60).
  const bool bounded =
      depthResolved &&
      raysFollowProjection(indexToClip, vol.worldToIndex() * mClipToWorld, vol.dims());
  PolyFrame poly;
  poly.fitted = fitted;
  // A miss saw its ray empty to the camera's far plane, where that cuts the
  // box (else to the fitted range's end): rounded towards the eye.
  poly.missZ = float(std::min(1.0, farZ));
  if (double(poly.missZ) > farZ) poly.missZ = std::nextafter(poly.missZ, 0.0f);
  poly.parcIsos = &in.isos;
  SurfaceStart start;
  if (isbs && bounded) {
    FrameKey key;
    key.volume = vol.id();
    key.state = mStateVersion;
    key.step = params.step;
    key.mode = params.mode;
    key.secantSteps = params.secantSteps;
    key.width = mWidth;
    key.height = mHeight;
    SavedFrame& next = mSaved[1 - mSavedCurrent];
    // Everything a bounding-surface frame needs is allocated by the first
    // (full) frame of a viewport, so later frames allocate nothing.
    for (SavedFrame& f : mSaved) {
      growth.track(f.z);
      growth.track(f.kind);
      growth.track(f.level);
      growth.track(f.holeZ);
    }
    growth.track(mEntryZ);
    growth.track(mLevelScratch);
    growth.track(mWallScratch);
    growth.track(mGrid.z);
    growth.track(mGrid.kind);
    growth.track(mGrid.rowMin);
    growth.track(mGrid.hitMin);
    growth.track(mEntryCover);
    // The saved frames' buffers only grow: shrinking them to a smaller
    // viewport would cut short the saved frame a failure below must keep.
    auto growTo = [pixels](auto& v) {
      if (v.size() < pixels) v.resize(pixels);
    };
    for (SavedFrame& f : mSaved) {
      growTo(f.z);
      growTo(f.kind);
    }
    // Entry levels (18 of a pixel's 53 bytes) only where rays enter inside
    // the box; a saved frame has them only if it saved them (levels).
    const bool saveLevels = clipping || nearCut;
    if (saveLevels) {
      for (SavedFrame& f : mSaved) {
        growTo(f.level);
        growTo(f.holeZ);
      }
      mEntryZ.resize(pixels);
      // markLevelWalls' working memory.
      mLevelScratch.reserve((size_t(mWidth) + 2) * (size_t(mHeight) + 2) + mWidth);
    }
    // markExitContours' working memory.
    mWallScratch.reserve(2 * size_t(mWidth) + 2);
    mGrid.reserve(int(mWidth), int(mHeight));
    if (mContour.volumeId() != vol.id()) mContour.build(vol);
    if (!(mContour.selected() == in.isos)) mContour.select(in.isos);
    mEntryCover.resize(pixels);
    // Last: it replaces its buffers whole, so a failure before it leaves
    // them as they were (GrowthRollback undoes the others).
    mPoly.resize(int(mWidth), int(mHeight), mPool.size(), false);
    if (drawBoundingSurface(key, fitted, vol, s)) {
      const SavedFrame& prev = mSaved[mSavedCurrent];
      start.partCount = mPoly.parts();
      for (int p = 0; p < start.partCount; ++p) start.parts[p] = mPoly.nearZ(p);
      // Scaled, so that float holds it at any spacing (its uses divide by w).
      start.prevIndexToClipF = glm::mat4(unitScaled(prev.indexToClip));
      start.prevZ = prev.z.data();
      start.prevKind = prev.kind.data();
      start.prevHitNear = mGrid.hitMin.data();
      start.blockZ = mGrid.z.data();
      start.blockKind = mGrid.kind.data();
      start.blockK = mGrid.k;
      start.blockCols = mGrid.cols;
      // Its entry levels, if it saved them (clipping, which is the same in
      // both frames, or a near plane that cut the box).
      if (prev.levels) {
        start.prevLevel = prev.level.data();
        start.prevHoleZ = prev.holeZ.data();
      }
      // Entries on faces the saved frame saw from the front are seen, if
      // it saw the whole box: only pixels entering through the faces it
      // saw from behind need the per-ray test before being ruled out. Not
      // with clipping or host depth: rays then enter or end elsewhere.
      if (!clipping && !fb.host_depth &&
          boxInsideView(prev.indexToClip, vol.dims(), int(mWidth), int(mHeight)) &&
          start.allRaysMoveAway(fitted, int(mWidth), int(mHeight))) {
        const unsigned exposed = frontFaces(fitted, vol.dims()) &
                                 ~frontFaces(prev.indexToClip, vol.dims());
        drawBoxFaces(fitted, vol.dims(), exposed, mEntryCover.data(),
                     int(mWidth), int(mHeight));
        drawSilhouetteBands(mSilhouette, prev.indexToClip, prev.width, prev.height, fitted,
                            vol.dims(), frontFaces(fitted, vol.dims()) & ~exposed,
                            mEntryCover.data(), int(mWidth), int(mHeight));
        mContour.draw(fitted, frontFaces(fitted, vol.dims()) & ~exposed, mEntryCover.data(),
                      int(mWidth), int(mHeight));
        start.entryMayBeUnseen = mEntryCover.data();
      }
      start.contour = &mContour;
      start.silhouette = mSilhouette.edges;
      start.silhouetteCount = mSilhouette.ok ? mSilhouette.count : 0;
      poly.start = &start;
      s.full_frame = 0;
    }
    mSaved[mSavedCurrent].valid = false;  // until this frame completes
    poly.saveZ = next.z.data();
    poly.saveKind = next.kind.data();
    poly.saveContour = &mContour;
    // Rays that enter inside the box (on a clip plane, or at a near plane
    // cutting it) save their entry levels (markLevelWalls, below).
    if (saveLevels) {
      poly.saveLevel = next.level.data();
      poly.saveEntryZ = mEntryZ.data();
      poly.saveHoleZ = next.holeZ.data();
    }
    mSavedKey = key;
  }
  // A flat volume (an axis of one voxel) has no macrocell faces to bound
  // rays seen edge-on: PARC then samples whole rays, as brute force, as it
  // does where the faces bound no ray (above).
  const bool flat = vol.dim(0) < 2 || vol.dim(1) < 2 || vol.dim(2) < 2;
  if (mMethod == ISC_METHOD_PARC && !flat && bounded) {
    drawParc(vol, in.isos, fitted, s);
    start.partCount = mPoly.parts();
    for (int p = 0; p < start.partCount; ++p) {
      start.parts[p] = mPoly.nearZ(p);
      poly.parcFar[p] = mPoly.farZ(p);
    }
    poly.parc = &start;
    poly.parcPad = params.step;
    poly.parcCells = &mParc;
  }
  if (poly.start || poly.parc) {
    // Index-space point at window (x, y, z) of the fitted projection.
    const glm::dmat4 inv = inverseScaled(fitted);
    start.width = int(mWidth);
    start.height = int(mHeight);
    start.base = inv * glm::dvec4(-1.0, -1.0, -1.0, 1.0);
    start.dx = inv * glm::dvec4(2.0 / mWidth, 0.0, 0.0, 0.0);
    start.dy = inv * glm::dvec4(0.0, 2.0 / mHeight, 0.0, 0.0);
    start.dz = inv * glm::dvec4(0.0, 0.0, 2.0, 0.0);
    start.margin = mBsurfMargin;
    start.nearRaised = nearRaised;
  }

  for (ThreadStats& t : mThreadStats) t = ThreadStats();
  const auto tCast = Clock::now();
  const isc_frame_buffers out = fb;
#define ISC_RENDER_TYPED(T)                                                          \
  (brick ? renderTyped<T, BrickedSampler<T>>(vol, map, in, out, poly, nullptr, 0, 0) \
         : renderTyped<T, Sampler<T>>(vol, map, in, out, poly, nullptr, 0, 0))
  switch (vol.type()) {
    case ISC_VOXEL_UINT8: ISC_RENDER_TYPED(uint8_t); break;
    case ISC_VOXEL_INT16: ISC_RENDER_TYPED(int16_t); break;
    case ISC_VOXEL_UINT16: ISC_RENDER_TYPED(uint16_t); break;
    case ISC_VOXEL_FLOAT32: ISC_RENDER_TYPED(float); break;
  }
#undef ISC_RENDER_TYPED
  const double msCast = msSince(tCast);
  growth.commit();  // the frame is done: its buffers stay for the next
  if (fb.host_depth) mHostCopy.swap(mHostNext);
  mHostValid = fb.host_depth != nullptr;
  mHostEye = fb.host_depth_mode == ISC_DEPTH_EYE;
  mHostBottomUp = (fb.flags & ISC_FRAME_BOTTOM_UP) != 0;
  if (isbs) {
    mSavedCurrent = 1 - mSavedCurrent;
    SavedFrame& saved = mSaved[mSavedCurrent];
    saved.indexToClip = fitted;
    saved.farCut = farPlaneCutsBox(indexToClip, vol.dims());
    saved.nearCut = nearCut;
    saved.viewRotation = glm::dmat3(mView);
    saved.width = int(mWidth);
    saved.height = int(mHeight);
    saved.levels = poly.saveLevel != nullptr;
    if (saved.levels) markLevelWalls(saved, mEntryZ.data(), mLevelScratch);
    saved.valid = true;
  } else {
    // Dropped only once another method's frame is done: a failed one (PARC
    // out of memory for its faces) keeps it, as the header says.
    mSaved[0].valid = mSaved[1].valid = false;
  }

  if (stats) {
    for (const ThreadStats& t : mThreadStats) {
      s.rays_cast += t.raysCast;
      s.rays_hit += t.raysHit;
      s.samples += t.trace.samples;
      s.cells_tested += t.trace.cells;
      s.nodes_skipped += t.trace.skipped;
      s.nodes_descended += t.trace.descended;
    }
    s.rays_ruled_out = uint64_t(mWidth) * mHeight - s.rays_cast;
    s.ms_raycast = msCast;
    s.ms_total = msSince(tStart);
    s.threads = uint32_t(mPool.size());
    s.struct_size = stats->struct_size;
    std::memcpy(stats, &s, std::min<size_t>(stats->struct_size, sizeof s));
  }
}

void Renderer::pick(const Volume& vol, uint32_t x, uint32_t y, isc_pick_result& result) {
  if (result.struct_size < 8)
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "result.struct_size = %u is too small (call isc_pick_result_init)",
         result.struct_size);
  if (x >= mWidth || y >= mHeight)
    fail(ISC_ERROR_INVALID_ARGUMENT, "pixel (%u, %u) is outside the %ux%u viewport", x,
         y, mWidth, mHeight);
  const FrameInputs in = frameInputs(vol);
  // One ray as minmax traces it (every method but the isbs ones agrees).
  const MinMaxMap& map = vol.minMaxMap(mapKey(vol), mPool.size());
  isc_frame_buffers fb;
  std::memset(&fb, 0, sizeof fb);
  fb.struct_size = sizeof fb;
  fb.depth_mode = ISC_DEPTH_EYE;
  if (mHostValid && mHostCopy.size() == size_t(mWidth) * mHeight) {
    fb.host_depth = mHostCopy.data();
    fb.host_depth_pitch = size_t(mWidth) * 4;
    fb.host_depth_mode = mHostEye ? ISC_DEPTH_EYE : ISC_DEPTH_WINDOW_Z;
    if (mHostBottomUp) fb.flags = ISC_FRAME_BOTTOM_UP;
  }
  PolyFrame poly;
  poly.parcIsos = &in.isos;
  PixelRecord rec;
  const int wx = int(x), wy = int(mHeight - 1 - y);  // window rows bottom-up
#define ISC_PICK_TYPED(T) renderTyped<T, Sampler<T>>(vol, &map, in, fb, poly, &rec, wx, wy)
  switch (vol.type()) {
    case ISC_VOXEL_UINT8: ISC_PICK_TYPED(uint8_t); break;
    case ISC_VOXEL_INT16: ISC_PICK_TYPED(int16_t); break;
    case ISC_VOXEL_UINT16: ISC_PICK_TYPED(uint16_t); break;
    case ISC_VOXEL_FLOAT32: ISC_PICK_TYPED(float); break;
  }
#undef ISC_PICK_TYPED
  isc_pick_result r;
  std::memset(&r, 0, sizeof r);
  r.struct_size = result.struct_size;
  if (rec.hit) {
    const glm::dmat4& m = vol.indexToWorld();
    const glm::dvec3 pi = rec.o + rec.t * rec.d;
    const glm::dvec3 pw = glm::dvec3(m * glm::dvec4(pi, 1.0));
    const glm::dvec3 dirW = unitOf(glm::dmat3(m) * rec.d);
    // The normal: the clip face's for a cap, else the field's gradient;
    // either turned to face the eye.
    glm::dvec3 n(0.0);
    if (rec.capFace >= 0 && rec.capFace < int(ISC_MAX_CLIP_PLANES)) {
      n = glm::dvec3(mClipPlanes[size_t(rec.capFace)]);
    } else if (rec.capFace >= 6) {
      const int axis = (rec.capFace - 6) / 2;
      // A box face's normal: row `axis` of world-to-box, as a world vector.
      n = glm::dvec3(mClipBoxWorldToBox[0][axis], mClipBoxWorldToBox[1][axis],
                     mClipBoxWorldToBox[2][axis]);
    } else {
      auto field = [&](glm::dvec3 q) { return storedFieldAt(vol, q); };
      const glm::dvec3 g(
          field(pi + glm::dvec3(1.0, 0, 0)) - field(pi - glm::dvec3(1.0, 0, 0)),
          field(pi + glm::dvec3(0, 1.0, 0)) - field(pi - glm::dvec3(0, 1.0, 0)),
          field(pi + glm::dvec3(0, 0, 1.0)) - field(pi - glm::dvec3(0, 0, 1.0)));
      n = vol.gradientToWorld() * g;
    }
    const double len = scaledLength(n);
    n = len > 0.0 && std::isfinite(len) ? n / len : -dirW;
    if (glm::dot(n, dirW) > 0.0) n = -n;
    const double v = storedFieldAt(vol, pi);
    // The ray's origin: the eye (perspective) or its near-plane point.
    // (A raw view need not be affine: the eye is the homogeneous point,
    // divided; where that is not a point, the near-plane point, found
    // afresh: the traced ray's origin is its box entry.)
    const glm::dvec4 nh = mClipToWorld * glm::dvec4(2.0 * (wx + 0.5) / mWidth - 1.0,
                                                    2.0 * (wy + 0.5) / mHeight - 1.0,
                                                    -1.0, 1.0);
    const glm::dvec3 nearPoint = glm::dvec3(nh) / nh.w;
    glm::dvec3 origin = nearPoint;
    if (mProjection[2][3] != 0.0) {
      const glm::dvec4 e = glm::inverse(mView) * glm::dvec4(0.0, 0.0, 0.0, 1.0);
      const glm::dvec3 eye = glm::dvec3(e) / e.w;
      if (std::isfinite(eye.x) && std::isfinite(eye.y) && std::isfinite(eye.z)) origin = eye;
    }
    r.hit = 1;
    r.surface = mLevels[size_t(in.sorted[rec.surface])].callerIndex;
    r.cap = rec.capFace >= 0 ? 1 : 0;
    for (int a = 0; a < 3; ++a) {
      r.position[a] = pw[a];
      r.normal[a] = n[a];
    }
    r.value = v * vol.slope() + vol.intercept();
    r.t = scaledLength(pw - origin);
    if (!std::isfinite(r.t)) r.t = scaledLength(pw - nearPoint);
    r.depth = -(mView * glm::dvec4(pw, 1.0)).z / eyeDepthDivisor(mView);
  }
  std::memcpy(&result, &r, std::min<size_t>(result.struct_size, sizeof r));
}

}  // namespace isc
