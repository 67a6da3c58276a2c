/// \file parc.h
/// \brief Polygon-assisted ray casting's macrocells (Sobierajski and
/// Avila): blocks of k^3 cells with the value range of their (k+1)^3
/// voxels, and the boundary faces of the blocks whose range holds the
/// isovalue. Nearest and farthest of those faces bound each ray's search.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace isc {

class Volume;

class ParcCells {
 public:
  /// Computes the ranges of volume's macrocells of k cells per side
  /// (throws std::bad_alloc).
  void build(const Volume& volume, int k);

  /// The faces between active and inactive (or outside) macrocells, as
  /// quads of 4 index-space vertices (x, y, z floats) in out (resized, so
  /// it allocates only when it grows). A block is active when its range
  /// meets [isoLo, isoHi]. Returns the quad count.
  size_t faces(float isoLo, float isoHi, std::vector<float>& out) const;

  uint64_t volumeId() const noexcept { return mVolumeId; }
  int k() const noexcept { return mK; }
  uint64_t memoryBytes() const noexcept {
    return (mLo.capacity() + mHi.capacity()) * sizeof(float);
  }

 private:
  uint64_t mVolumeId = 0;
  int mK = 0;
  int mN[3] = {0, 0, 0};     // macrocells per axis
  int mDims[3] = {0, 0, 0};  // voxels per axis
  std::vector<float> mLo, mHi;
};

}  // namespace isc
