/// \file parc.h
/// \brief Polygon-assisted ray casting's macrocells (Sobierajski and
/// Avila): blocks of k^3 cells with the value range of their (k+1)^3
/// voxels, and the boundary faces of the blocks whose range holds the
/// isovalue. Nearest and farthest of those faces bound each ray's search.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace isc {

class Volume;

/// The isovalue intervals a macrocell's range must meet to be active (the
/// frame's isovalues, each widened against float rounding).
struct IsoRanges {
  static constexpr int kMax = 16;
  int count = 0;
  float lo[kMax], hi[kMax];

  bool meets(float rangeLo, float rangeHi) const noexcept {
    for (int j = 0; j < count; ++j)
      if (rangeLo <= hi[j] && rangeHi >= lo[j]) return true;
    return false;
  }
  bool operator==(const IsoRanges& o) const noexcept {
    if (count != o.count) return false;
    for (int j = 0; j < count; ++j)
      if (!(lo[j] == o.lo[j] && hi[j] == o.hi[j])) return false;
    return true;
  }
};

class ParcCells {
 public:
  /// Computes the ranges of volume's macrocells of k cells per side
  /// (throws std::bad_alloc).
  void build(const Volume& volume, int k);
  /// The bytes build(volume, k) keeps.
  static uint64_t rangeBytes(const Volume& volume, int k);

  /// The number of faces between active and inactive (or outside)
  /// macrocells. A block is active when its range meets one of the
  /// isovalue ranges.
  size_t faceCount(const IsoRanges& isos) const;
  /// Those faces, faceCount(isos) of them, as quads of 4 index-space
  /// vertices (x, y, z floats) in out (resized, so it allocates only when
  /// it grows; throws std::bad_alloc before writing anything).
  void faces(const IsoRanges& isos, size_t quads, std::vector<float>& out) const;

  /// Whether the macrocell holding index-space point (x, y, z) (clamped
  /// to the volume) is active for the isovalue ranges.
  bool activeAt(double x, double y, double z, const IsoRanges& isos) const noexcept {
    const double p[3] = {x, y, z};
    int b[3];
    for (int a = 0; a < 3; ++a) {
      const double c = std::floor(p[a] / mK);
      b[a] = int(std::max(0.0, std::min(double(mN[a] - 1), c)));
    }
    const size_t i = (size_t(b[2]) * mN[1] + b[1]) * mN[0] + b[0];
    return isos.meets(mLo[i], mHi[i]);
  }

  /// The part of [t0, t1] along the index-space line o + t d that lies in
  /// active macrocells: from where it enters the first one to where it
  /// leaves the last (a, b); false if it meets none. Walks the macrocells
  /// the line passes through, each tested once; points outside the volume
  /// count in the edge macrocells, as activeAt clamps them.
  bool activeSpan(const double o[3], const double d[3], double t0, double t1,
                  const IsoRanges& isos, double& a, double& b) const noexcept;

  uint64_t volumeId() const noexcept { return mVolumeId; }
  int k() const noexcept { return mK; }
  uint64_t memoryBytes() const noexcept {
    return (mLo.capacity() + mHi.capacity()) * sizeof(float);
  }

 private:
  template <class Put>
  void eachFace(const IsoRanges& isos, Put put) const;

  uint64_t mVolumeId = 0;
  int mK = 0;
  int mN[3] = {0, 0, 0};     // macrocells per axis
  int mDims[3] = {0, 0, 0};  // voxels per axis
  std::vector<float> mLo, mHi;
};

}  // namespace isc
