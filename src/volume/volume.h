/// \file volume.h
/// \brief The immutable voxel volume: typed strided access, the
/// index-to-world matrix, and caches of the min-max maps and bricked copies
/// built for it.
///
/// A Volume never changes after create, so many renderers on many threads
/// may read it; the only mutable parts are the caches, guarded by mutexes.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <vector>

#include <glm/glm.hpp>

#include "isocast.h"

namespace isc {

class MinMaxMap;
struct MinMaxKey;
class BrickedVolume;
struct BrickSpec;

/// Strided read access to voxels of type T, returning floats.
/// Out-of-range indices are the caller's responsibility.
template <class T>
struct VoxelGrid {
  const unsigned char* base;
  int64_t sx, sy, sz;  // byte strides
  int nx, ny, nz;

  float at(int i, int j, int k) const noexcept {
    T v;
    std::memcpy(&v, base + i * sx + j * sy + k * sz, sizeof(T));
    return static_cast<float>(v);
  }
  /// Index i along axis a as a byte offset; a voxel's address is base plus
  /// the sum over its three axes (what the exact walk caches per axis).
  int64_t offset(int a, int i) const noexcept {
    return i * (a == 0 ? sx : a == 1 ? sy : sz);
  }
  float atOffset(int64_t offset) const noexcept {
    T v;
    std::memcpy(&v, base + offset, sizeof(T));
    return static_cast<float>(v);
  }
};

class Volume {
 public:
  /// Validates desc (throws isc::Error) and creates the volume.
  static std::unique_ptr<Volume> create(const isc_volume_desc& desc);
  ~Volume();

  isc_voxel_type type() const noexcept { return mType; }
  int dim(int axis) const noexcept { return mDims[axis]; }
  const int* dims() const noexcept { return mDims; }
  int64_t stride(int axis) const noexcept { return mStrides[axis]; }
  const unsigned char* data() const noexcept { return mData; }
  uint64_t voxelCount() const noexcept {
    return uint64_t(mDims[0]) * uint64_t(mDims[1]) * uint64_t(mDims[2]);
  }
  size_t voxelBytes() const noexcept;

  template <class T>
  VoxelGrid<T> grid() const noexcept {
    return {mData, mStrides[0], mStrides[1], mStrides[2],
            mDims[0], mDims[1], mDims[2]};
  }

  /// Index to world and back; the inverse transpose of the 3x3 part maps
  /// index-space gradients to world-space gradients.
  const glm::dmat4& indexToWorld() const noexcept { return mIndexToWorld; }
  const glm::dmat4& worldToIndex() const noexcept { return mWorldToIndex; }
  const glm::dmat3& gradientToWorld() const noexcept { return mGradToWorld; }

  /// Stored value <-> rescaled (user) units.
  double slope() const noexcept { return mSlope; }
  double intercept() const noexcept { return mIntercept; }
  double toStored(double userValue) const noexcept {
    return (userValue - mIntercept) / mSlope;
  }
  /// Smallest and largest stored value (NaN voxels ignored).
  float minStored() const noexcept { return mMin; }
  float maxStored() const noexcept { return mMax; }
  /// The largest finite |stored value| (infinite voxels left out).
  float finiteMagnitude() const noexcept { return mFiniteMag; }

  /// The map for this key, built on first request on up to `threads`
  /// threads (0: every core; thread-safe; throws isc::Error or
  /// std::bad_alloc when it cannot be built).
  const MinMaxMap& minMaxMap(const MinMaxKey& key, int threads = 0) const;

  /// The bricked copy of the voxels in layout `spec` (volume/bricked.h),
  /// built on first request on up to `threads` threads (0: every core;
  /// thread-safe; throws std::bad_alloc or isc::Error when it cannot be
  /// built, keeping nothing).
  const BrickedVolume& bricked(const BrickSpec& spec, int threads = 0) const;
  /// The copy in defaultBrickSpec().
  const BrickedVolume& bricked(int threads = 0) const;
  /// True if the copy in defaultBrickSpec() exists or would fit the
  /// volume's ISC_LIMIT_MAX_MEMORY now (what ISC_BRICK_AUTO asks).
  bool brickedFits() const;

  uint64_t memoryBytes() const noexcept;

  /// `need` bytes of ISC_LIMIT_MAX_MEMORY held while it lives: with what
  /// the volume holds and what other builds running now hold, at most the
  /// limit, else the constructor throws isc::Error(ISC_ERROR_LIMIT) naming
  /// `what`. The volume's own builds hold one until their structure is
  /// counted; a renderer building a structure of its own for the volume
  /// (PARC's macrocells) holds one for the build.
  class Reservation {
   public:
    Reservation(const Volume& v, uint64_t need, const char* what);
    ~Reservation();
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;

   private:
    const Volume& mV;
    uint64_t mNeed;
  };

  /// Unique per volume created in this process (never reused), so that a
  /// renderer can tell a new volume from one at a recycled address.
  uint64_t id() const noexcept { return mId; }
  /// ISC_LIMIT_* as an int (validated here; throws isc::Error).
  void setLimit(int limit, uint64_t value);
  uint64_t limit(int limit) const;

 private:
  Volume() = default;
  void computeRange();

  isc_voxel_type mType = ISC_VOXEL_UINT8;
  int mDims[3] = {1, 1, 1};
  int64_t mStrides[3] = {1, 1, 1};
  const unsigned char* mData = nullptr;
  std::unique_ptr<unsigned char[]> mOwned;  // ISC_VOLUME_COPY's voxels
  size_t mOwnedBytes = 0;
  glm::dmat4 mIndexToWorld{1.0};
  glm::dmat4 mWorldToIndex{1.0};
  glm::dmat3 mGradToWorld{1.0};
  double mSlope = 1.0, mIntercept = 0.0;
  float mMin = 0.0f, mMax = 0.0f, mFiniteMag = 0.0f;
  uint64_t mId = 0;

  mutable std::mutex mMapMutex;
  mutable std::vector<std::unique_ptr<MinMaxMap>> mMaps;
  mutable std::atomic<uint64_t> mMapBytes{0};

  mutable std::mutex mBrickMutex;
  mutable std::vector<std::unique_ptr<BrickedVolume>> mBricked;
  mutable std::atomic<uint64_t> mBrickBytes{0};
  std::atomic<uint64_t> mMaxMemory{ISC_DEFAULT_MAX_MEMORY};

  // ISC_LIMIT_MAX_MEMORY across builds that run at once (a map and a
  // bricked copy lock different mutexes): each reserves its peak first.
  mutable std::mutex mBudgetMutex;
  mutable uint64_t mReservedBytes = 0;  // guarded by mBudgetMutex
};

size_t voxelSize(isc_voxel_type type) noexcept;

/// The defaults isc_volume_desc_init() documents.
void initVolumeDesc(isc_volume_desc& desc) noexcept;

}  // namespace isc
