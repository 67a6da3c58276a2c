/// \file bricked.h
/// \brief A bricked copy of a volume's voxels (memory bricking, the paper's
/// section 4 after Parker et al.): the voxels regrouped into small cubes
/// stored contiguously, so that the 8 corners of a cell and the cells a ray
/// visits next are mostly in the same few cache lines, whatever the ray's
/// direction.
///
/// Parker et al.'s layout: bricks of B^3 voxels (x fastest inside a brick,
/// bricks x fastest), no voxel stored twice, the volume padded up to whole
/// bricks. The byte offset of voxel (i, j, k) is X[i] + Y[j] + Z[k] from
/// per-axis tables (no multiplication or division per access); a cell on a
/// brick's upper face has corners in up to 8 bricks, so a trilinear sample
/// looks up the lower and upper corner's entry per axis.
///
/// Bricks with a one-voxel apron ((B+1)^3, all 8 corners of a cell in one
/// brick) were measured as well and dropped: no faster within the noise,
/// 20-95% more memory (docs/bricking.md).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "isocast.h"

namespace isc {

class Volume;

struct BrickSpec {
  int size = 8;  // B, voxels per brick side
  bool operator==(const BrickSpec& o) const noexcept { return size == o.size; }
};

/// The layout renderers use (docs/bricking.md says why).
BrickSpec defaultBrickSpec() noexcept;
/// Internal, for tests/bench only: changes what defaultBrickSpec() returns
/// (call before any rendering; not thread-safe).
void setDefaultBrickSpecForBench(const BrickSpec& spec) noexcept;

class BrickedVolume {
 public:
  /// Builds the copy (throws std::bad_alloc or isc::Error; nothing is kept
  /// on failure).
  static std::unique_ptr<BrickedVolume> build(const Volume& v,
                                              const BrickSpec& spec,
                                              int threads);

  const BrickSpec& spec() const noexcept { return mSpec; }
  const unsigned char* data() const noexcept { return mData; }
  /// Byte offsets of voxel index i along `axis` (size dim(axis)).
  const int64_t* offsets(int axis) const noexcept { return mOff[axis].data(); }
  /// offsets(axis) of min(i + 1, n - 1): a cell's upper corner.
  const int64_t* offsetsNext(int axis) const noexcept {
    return mOffNext[axis].data();
  }
  int bricks(int axis) const noexcept { return mBricks[axis]; }
  int brickExtent(int axis) const noexcept { return mExtent[axis]; }
  /// Bytes of bricked voxels (what the copy adds, tables included).
  uint64_t memoryBytes() const noexcept;

 private:
  BrickedVolume() = default;
  template <class T>
  void fill(const Volume& v, int threads);

  BrickSpec mSpec;
  // mData is mStorage aligned to 64. Not a vector: fill() writes every
  // byte, so zeroing it first (a vector's resize) would be wasted work.
  std::unique_ptr<unsigned char[]> mStorage;
  size_t mStorageBytes = 0;
  const unsigned char* mData = nullptr;
  std::vector<int64_t> mOff[3], mOffNext[3];
  int mBricks[3] = {1, 1, 1};
  int mExtent[3] = {1, 1, 1};
  uint64_t mBrickBytes = 0;
};

}  // namespace isc
