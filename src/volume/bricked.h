/// \file bricked.h
/// \brief A bricked copy of a volume's voxels (memory bricking, the paper's
/// section 4 after Parker et al.): the voxels regrouped into small cubes
/// stored contiguously, so that the 8 corners of a cell and the cells a ray
/// visits next are mostly in the same few cache lines, whatever the ray's
/// direction.
///
/// Both layouts are described by one set of per-axis tables: the byte
/// offset of voxel (i, j, k) is X[i] + Y[j] + Z[k] (Parker's addressing, no
/// multiplication or division per access). They differ in what a brick
/// holds:
///
///  - Parker: bricks of B^3 voxels, no duplication; a cell on a brick's
///    upper face has corners in up to 8 bricks, so a trilinear sample looks
///    up two table entries per axis.
///  - Apron: bricks of (B+1)^3 voxels, each repeating its upper neighbour's
///    first layer, so the 8 corners of any cell are in one brick: one table
///    lookup per axis and 7 constant offsets (docs/bricking.md compares
///    them).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "isocast.h"

namespace isc {

class Volume;

enum class BrickLayout : int { Apron = 0, Parker = 1 };

struct BrickSpec {
  BrickLayout layout = BrickLayout::Apron;
  int size = 8;  // B, cells (apron) or voxels (Parker) per brick side
  bool operator==(const BrickSpec& o) const noexcept {
    return layout == o.layout && size == o.size;
  }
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
  /// Byte offset between neighbouring voxels inside a brick (apron layout:
  /// a cell's corners), 0 on a flat axis.
  int64_t inBrickStride(int axis) const noexcept { return mInStride[axis]; }
  int bricks(int axis) const noexcept { return mBricks[axis]; }
  int brickExtent(int axis) const noexcept { return mExtent[axis]; }
  /// Bytes of bricked voxels (what the copy adds, tables included).
  uint64_t memoryBytes() const noexcept;

 private:
  BrickedVolume() = default;
  template <class T>
  void fill(const Volume& v, int threads);

  BrickSpec mSpec;
  std::vector<unsigned char> mStorage;  // mData is mStorage aligned to 64
  const unsigned char* mData = nullptr;
  std::vector<int64_t> mOff[3], mOffNext[3];
  int64_t mInStride[3] = {0, 0, 0};
  int mBricks[3] = {1, 1, 1};
  int mExtent[3] = {1, 1, 1};
  uint64_t mBrickBytes = 0;
};

}  // namespace isc
