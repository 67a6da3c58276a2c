/// \file volume.cpp
/// \brief Volume validation and creation. Every check names the field at
/// fault, so a caller reading isc_last_error_message() can fix the input.
#include "volume/volume.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "accel/minmax_map.h"
#include "volume/bricked.h"
#include "common/enum_bits.h"
#include "common/error.h"
#include "common/huge_pages.h"
#include "render/params.h"
#include "render/thread_pool.h"

namespace isc {

size_t voxelSize(isc_voxel_type type) noexcept {
  switch (type) {
    case ISC_VOXEL_UINT8: return 1;
    case ISC_VOXEL_INT16:
    case ISC_VOXEL_UINT16: return 2;
    case ISC_VOXEL_FLOAT32: return 4;
  }
  return 0;
}

void initVolumeDesc(isc_volume_desc& d) noexcept {
  std::memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  for (int a = 0; a < 3; ++a) d.spacing[a] = 1.0;
  for (int i = 0; i < 4; ++i) d.index_to_world[i * 5] = 1.0;
  d.rescale_slope = 1.0;
  d.max_voxels = ISC_DEFAULT_MAX_VOXELS;
}

Volume::~Volume() = default;

size_t Volume::voxelBytes() const noexcept {
  return size_t(voxelCount()) * voxelSize(mType);
}

namespace {

bool finite3(const double v[3]) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

/// Checks that strides address every voxel exactly once and returns the
/// extent in bytes (offset of the last voxel + its size).
uint64_t checkStrides(const uint64_t dims[3], const int64_t strides[3],
                      size_t esize) {
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3,
            [&](int a, int b) { return strides[a] < strides[b]; });
  uint64_t extent = esize;
  for (int n = 0; n < 3; ++n) {
    const int a = order[n];
    if (dims[a] == 1) continue;
    if (uint64_t(strides[a]) < extent)
      fail(ISC_ERROR_INVALID_ARGUMENT,
           "strides[%d] = %lld makes voxels overlap (needs >= %llu)", a,
           (long long)strides[a], (unsigned long long)extent);
    uint64_t span;
    if (__builtin_mul_overflow(uint64_t(strides[a]), dims[a] - 1, &span) ||
        __builtin_add_overflow(span, extent, &extent) ||
        extent > uint64_t(std::numeric_limits<int64_t>::max()))
      fail(ISC_ERROR_INVALID_ARGUMENT, "strides and dims overflow 63 bits");
  }
  return extent;
}

glm::dmat4 matrixFromDesc(const isc_volume_desc& d) {
  glm::dmat4 m(1.0);
  if (d.flags & ISC_VOLUME_MATRIX) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        const double v = d.index_to_world[c * 4 + r];
        if (!std::isfinite(v))
          fail(ISC_ERROR_INVALID_ARGUMENT,
               "index_to_world[%d] is not finite", c * 4 + r);
        m[c][r] = v;
      }
    if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
      fail(ISC_ERROR_INVALID_ARGUMENT,
           "index_to_world is not affine (last row must be 0 0 0 1)");
  } else {
    if (!finite3(d.spacing) || !finite3(d.origin))
      fail(ISC_ERROR_INVALID_ARGUMENT, "spacing or origin is not finite");
    for (int a = 0; a < 3; ++a) {
      if (!(d.spacing[a] > 0.0))
        fail(ISC_ERROR_INVALID_ARGUMENT, "spacing[%d] = %g must be > 0", a,
             d.spacing[a]);
      m[a][a] = d.spacing[a];
      m[3][a] = d.origin[a];
    }
  }
  // Invertible, relative to the matrix's scale (so 1e-6 mm spacing passes):
  // each column scaled by its largest entry first, so that neither the
  // lengths nor the determinant over- or underflow (spacings of 1e-200 and
  // 1e100 on the other axes used to be called singular).
  glm::dmat3 l(m);
  for (int c = 0; c < 3; ++c) {
    const double big = std::max({std::fabs(l[c][0]), std::fabs(l[c][1]), std::fabs(l[c][2])});
    if (!(big > 0.0)) fail(ISC_ERROR_INVALID_ARGUMENT, "index_to_world is singular");
    l[c] /= big;
  }
  const double scale = glm::length(l[0]) * glm::length(l[1]) * glm::length(l[2]);
  if (!(std::fabs(glm::determinant(l)) > 1e-12 * scale))
    fail(ISC_ERROR_INVALID_ARGUMENT, "index_to_world is singular");
  // And its inverse representable: spacings of 1e-110 on every axis have a
  // determinant of 1e-330, past double's range.
  const glm::dmat4 inv = glm::inverse(m);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(inv[c][r]))
        fail(ISC_ERROR_INVALID_ARGUMENT,
             "index_to_world's inverse is not finite in double precision (spacings or "
             "matrix entries too small or too large together)");
  return m;
}

}  // namespace

std::unique_ptr<Volume> Volume::create(const isc_volume_desc& d) {
  if (d.struct_size != sizeof(isc_volume_desc))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "desc.struct_size = %u, expected %zu (call isc_volume_desc_init)",
         d.struct_size, sizeof(isc_volume_desc));
  const int64_t typeBits = enumBits(d.type);
  if (typeBits < ISC_VOXEL_UINT8 || typeBits > ISC_VOXEL_FLOAT32)
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown voxel type %lld",
         (long long)typeBits);
  const isc_voxel_type type = static_cast<isc_voxel_type>(typeBits);
  const size_t esize = voxelSize(type);
  if (!d.data) fail(ISC_ERROR_INVALID_ARGUMENT, "desc.data is NULL");
  if (d.flags & ~uint32_t(ISC_VOLUME_COPY | ISC_VOLUME_PREBUILD |
                          ISC_VOLUME_MATRIX))
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown bits in desc.flags (0x%x)",
         d.flags);
  for (int a = 0; a < 3; ++a)
    if (d.dims[a] < 1 || d.dims[a] > ISC_MAX_DIM)
      fail(ISC_ERROR_INVALID_ARGUMENT, "dims[%d] = %llu is outside [1, %u]", a,
           (unsigned long long)d.dims[a], ISC_MAX_DIM);
  const uint64_t voxels = d.dims[0] * d.dims[1] * d.dims[2];  // < 2^49
  const uint64_t maxVoxels = d.max_voxels ? d.max_voxels : ISC_DEFAULT_MAX_VOXELS;
  if (voxels > maxVoxels)
    fail(ISC_ERROR_LIMIT, "%llu voxels exceed the limit of %llu (max_voxels)",
         (unsigned long long)voxels, (unsigned long long)maxVoxels);

  int64_t strides[3];
  const bool packed = !d.strides[0] && !d.strides[1] && !d.strides[2];
  if (packed) {
    strides[0] = int64_t(esize);
    strides[1] = strides[0] * int64_t(d.dims[0]);
    strides[2] = strides[1] * int64_t(d.dims[1]);
  } else {
    for (int a = 0; a < 3; ++a) {
      if (d.strides[a] <= 0)
        fail(ISC_ERROR_INVALID_ARGUMENT,
             "strides[%d] = %lld must be > 0 (or all three 0 for packed)", a,
             (long long)d.strides[a]);
      strides[a] = d.strides[a];
    }
  }
  const uint64_t extent = checkStrides(d.dims, strides, esize);
  if (d.data_bytes && extent > d.data_bytes)
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "the volume addresses %llu bytes but data_bytes is %llu",
         (unsigned long long)extent, (unsigned long long)d.data_bytes);
  if (!std::isfinite(d.rescale_slope) || !(d.rescale_slope > 0.0) ||
      !std::isfinite(d.rescale_intercept))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "rescale slope must be finite and > 0 and the intercept finite");

  std::unique_ptr<Volume> v(new Volume());
  static std::atomic<uint64_t> lastId{0};
  v->mId = ++lastId;
  v->mType = type;
  for (int a = 0; a < 3; ++a) v->mDims[a] = int(d.dims[a]);
  v->mIndexToWorld = matrixFromDesc(d);
  v->mWorldToIndex = glm::inverse(v->mIndexToWorld);
  v->mGradToWorld = glm::transpose(glm::inverse(glm::dmat3(v->mIndexToWorld)));
  v->mSlope = d.rescale_slope;
  v->mIntercept = d.rescale_intercept;

  if (d.flags & ISC_VOLUME_COPY) {
    // Packed copy, x fastest, whatever the caller's strides were: not
    // zeroed first (every byte is written), a row at a time where the
    // caller's rows are packed.
    v->mOwnedBytes = size_t(voxels * esize);
    v->mOwned.reset(new unsigned char[v->mOwnedBytes]);
    adviseHugePages(v->mOwned.get(), v->mOwnedBytes);
    const auto* src = static_cast<const unsigned char*>(d.data);
    unsigned char* dst = v->mOwned.get();
    const size_t rowBytes = size_t(d.dims[0]) * size_t(esize);
    for (uint64_t k = 0; k < d.dims[2]; ++k)
      for (uint64_t j = 0; j < d.dims[1]; ++j) {
        const unsigned char* row = src + j * strides[1] + k * strides[2];
        if (strides[0] == int64_t(esize)) {
          std::memcpy(dst, row, rowBytes);
          dst += rowBytes;
        } else {
          for (uint64_t i = 0; i < d.dims[0]; ++i, dst += esize)
            std::memcpy(dst, row + i * strides[0], esize);
        }
      }
    v->mData = v->mOwned.get();
    v->mStrides[0] = int64_t(esize);
    v->mStrides[1] = v->mStrides[0] * int64_t(d.dims[0]);
    v->mStrides[2] = v->mStrides[1] * int64_t(d.dims[1]);
  } else {
    v->mData = static_cast<const unsigned char*>(d.data);
    for (int a = 0; a < 3; ++a) v->mStrides[a] = strides[a];
  }
  v->computeRange();
  if (d.flags & ISC_VOLUME_PREBUILD) {
    // The map a renderer with the default node size, beta and step asks for.
    const float step = float(findParam(ISC_PARAM_STEP)->def);
    const int node = int(findParam(ISC_PARAM_MINMAX_NODE)->def);
    v->minMaxMap(MinMaxKey::forTraversal(node, 0.0f, step, v->mDims));
    // Not the bricked copy: it is as large as the voxels, and a volume
    // rendered only by brute force, PARC or isbs never reads it
    // (docs/bricking.md).
  }
  return v;
}

namespace {
template <class T>
void scanRange(const VoxelGrid<T>& g, float& lo, float& hi) {
  float mn = std::numeric_limits<float>::infinity(), mx = -mn;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j) {
      const unsigned char* row = g.base + j * g.sy + k * g.sz;
      T rlo = std::numeric_limits<T>::max(), rhi = std::numeric_limits<T>::lowest();
      bool any = false;
      for (int i = 0; i < g.nx; ++i) {
        T v;
        std::memcpy(&v, row + i * g.sx, sizeof(T));
        if (v != v) continue;  // NaN
        rlo = v < rlo ? v : rlo;
        rhi = v > rhi ? v : rhi;
        any = true;
      }
      if (any) {
        mn = std::min(mn, float(rlo));
        mx = std::max(mx, float(rhi));
      }
    }
  if (!(mn <= mx)) mn = mx = 0.0f;  // all NaN
  lo = mn;
  hi = mx;
}

/// The largest finite |voxel|: a second scan, only where the range holds
/// an infinite voxel.
template <class T>
float scanFiniteMagnitude(const VoxelGrid<T>& g, float lo, float hi) {
  const float big = std::numeric_limits<float>::max();
  if (std::fabs(lo) <= big && std::fabs(hi) <= big) return std::max(std::fabs(lo), std::fabs(hi));
  float m = 0.0f;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j) {
      const unsigned char* row = g.base + j * g.sy + k * g.sz;
      for (int i = 0; i < g.nx; ++i) {
        T v;
        std::memcpy(&v, row + i * g.sx, sizeof(T));
        const float a = std::fabs(float(v));
        if (a <= big) m = std::max(m, a);
      }
    }
  return m;
}
}  // namespace

void Volume::computeRange() {
  switch (mType) {
    case ISC_VOXEL_UINT8: scanRange(grid<uint8_t>(), mMin, mMax); break;
    case ISC_VOXEL_INT16: scanRange(grid<int16_t>(), mMin, mMax); break;
    case ISC_VOXEL_UINT16: scanRange(grid<uint16_t>(), mMin, mMax); break;
    case ISC_VOXEL_FLOAT32:
      scanRange(grid<float>(), mMin, mMax);
      mFiniteMag = scanFiniteMagnitude(grid<float>(), mMin, mMax);
      return;
  }
  mFiniteMag = std::max(std::fabs(mMin), std::fabs(mMax));
}

// A build that completes adds its structure's bytes to the volume's before
// its reservation is released, so the two are never both counted short.
Volume::Reservation::Reservation(const Volume& v, uint64_t need, const char* what)
    : mV(v), mNeed(need) {
  std::lock_guard<std::mutex> lock(v.mBudgetMutex);
  const uint64_t held = v.memoryBytes(), cap = v.mMaxMemory.load();
  const uint64_t others = v.mReservedBytes;
  if (need > cap || held > cap - need || others > cap - need - held)
    fail(ISC_ERROR_LIMIT,
         "%s needs up to %llu bytes; with the %llu the volume holds and %llu "
         "that builds running now need, that passes its limit of %llu bytes "
         "(ISC_LIMIT_MAX_MEMORY)",
         what, (unsigned long long)need, (unsigned long long)held,
         (unsigned long long)others, (unsigned long long)cap);
  v.mReservedBytes += need;
}

Volume::Reservation::~Reservation() {
  std::lock_guard<std::mutex> lock(mV.mBudgetMutex);
  mV.mReservedBytes -= mNeed;
}

namespace {
int buildThreads(int threads) {
  return threads > 0 ? threads : ThreadPool::availableCores();
}
}  // namespace

const MinMaxMap& Volume::minMaxMap(const MinMaxKey& key, int threads) const {
  std::lock_guard<std::mutex> lock(mMapMutex);
  for (const auto& m : mMaps)
    if (m->key() == key) return *m;
  // ISC_LIMIT_MAX_MEMORY: refuse before allocating anything.
  char what[64];
  std::snprintf(what, sizeof what, "the min-max map (node %d)", key.node);
  const int builders = buildThreads(threads);
  const Reservation budget(*this, MinMaxMap::buildBytes(*this, key, builders), what);
  mMaps.reserve(mMaps.size() + 1);  // so push_back below cannot throw
  std::unique_ptr<MinMaxMap> map = MinMaxMap::build(*this, key, builders);
  mMapBytes += map->memoryBytes();
  mMaps.push_back(std::move(map));
  return *mMaps.back();
}

namespace {
// An upper bound on the bricked copy's bytes: every voxel padded up to
// whole bricks (of min(B, n) voxels along an axis of n, as build() makes
// them: a slab of 2 voxels is not padded to 8), the 64-byte alignment,
// the two offset tables per axis and the object itself
// (BrickedVolume::memoryBytes counts the same).
uint64_t brickedBytes(const int dims[3], isc_voxel_type type, const BrickSpec& spec) {
  uint64_t need = voxelSize(type);
  for (int a = 0; a < 3; ++a) {
    const uint64_t n = uint64_t(dims[a]), b = uint64_t(spec.size);
    need *= (n + b - 1) / b * std::min(b, n);
  }
  for (int a = 0; a < 3; ++a) need += 2 * sizeof(int64_t) * uint64_t(dims[a]);
  return need + 64 + sizeof(BrickedVolume);
}
}  // namespace

bool Volume::brickedFits() const {
  const BrickSpec spec = defaultBrickSpec();
  std::lock_guard<std::mutex> lock(mBrickMutex);
  for (const auto& b : mBricked)
    if (b->spec() == spec) return true;
  const uint64_t need = brickedBytes(mDims, mType, spec);
  std::lock_guard<std::mutex> budget(mBudgetMutex);
  const uint64_t held = memoryBytes() + mReservedBytes, cap = mMaxMemory.load();
  return need <= cap && held <= cap - need;
}

const BrickedVolume& Volume::bricked(const BrickSpec& spec, int threads) const {
  std::lock_guard<std::mutex> lock(mBrickMutex);
  for (const auto& b : mBricked)
    if (b->spec() == spec) return *b;
  // ISC_LIMIT_MAX_MEMORY, as for the map.
  const Reservation budget(*this, brickedBytes(mDims, mType, spec), "the bricked copy");
  mBricked.reserve(mBricked.size() + 1);  // so push_back below cannot throw
  std::unique_ptr<BrickedVolume> b = BrickedVolume::build(*this, spec, buildThreads(threads));
  mBrickBytes += b->memoryBytes();
  mBricked.push_back(std::move(b));
  return *mBricked.back();
}

const BrickedVolume& Volume::bricked(int threads) const {
  return bricked(defaultBrickSpec(), threads);
}

void Volume::setLimit(int limit, uint64_t value) {
  if (limit != ISC_LIMIT_MAX_MEMORY)
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown limit %d", limit);
  mMaxMemory.store(value ? value : ISC_DEFAULT_MAX_MEMORY);
}

uint64_t Volume::limit(int limit) const {
  if (limit != ISC_LIMIT_MAX_MEMORY)
    fail(ISC_ERROR_INVALID_ARGUMENT, "unknown limit %d", limit);
  return mMaxMemory.load();
}

uint64_t Volume::memoryBytes() const noexcept {
  return sizeof(Volume) + mOwnedBytes + mMapBytes.load() +
         mBrickBytes.load();
}

}  // namespace isc
