/// \file box_contour.h
/// \brief Where isosurfaces meet the box's faces. A saved ray that entered
/// the box on one side of such a contour says nothing for a new ray of
/// the same pixel entering on the other side: that one may cross the
/// surface right after its entry (docs/bsurf.md, "Contours on the box").
/// Rays entering through a face cell near a contour search from their
/// entry.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "accel/parc.h"

namespace isc {

class Volume;

class BoxContour {
 public:
  /// Face cells are kCell x kCell voxels; a cell's range covers the
  /// voxels within one voxel of it on the face and in the layer one voxel
  /// inside, so a contour within a voxel of the cell marks it, on its face
  /// or across an edge on the next one, as does a surface less than a
  /// voxel inside the face.
  static constexpr int kCell = 4;

  /// The face cells' value ranges of volume (allocates; throws
  /// std::bad_alloc). Marks nothing until select().
  void build(const Volume& volume);
  /// Marks the cells whose range meets isos (no allocation).
  void select(const IsoRanges& isos) noexcept;
  uint64_t volumeId() const noexcept { return mVolumeId; }
  const IsoRanges& selected() const noexcept { return mIsos; }
  /// The faces with a marked cell (bit 2a + side, as frontFaces).
  unsigned markedFaces() const noexcept { return mMarkedFaces; }

  /// Whether index-space point p, on the box within rounding, lies in a
  /// marked cell of a face it is on.
  bool marked(const glm::dvec3& p) const noexcept;
  /// Rasterizes the marked cells of the faces in `faces` (bits 2a + side,
  /// as frontFaces) into cover (window z, nearest kept; not cleared).
  void draw(const glm::dmat4& indexToClip, unsigned faces, float* cover, int width,
            int height) const;
  /// Heap bytes held (capacities).
  uint64_t memoryBytes() const noexcept;

 private:
  struct Face {
    int cells[2] = {0, 0};  // along the face's axes (a + 1) % 3, (a + 2) % 3
    size_t first = 0;       // its cells' offset in mLo, mHi, mMarked
    size_t markedCount = 0;
  };
  uint64_t mVolumeId = 0;
  int mDims[3] = {0, 0, 0};
  Face mFaces[6];
  std::vector<float> mLo, mHi;
  std::vector<uint8_t> mMarked;
  std::vector<uint32_t> mList;  // marked cells, face by face (offsets as mLo)
  unsigned mMarkedFaces = 0;    // bit f: face f has a marked cell
  double mTol[3] = {0.0, 0.0, 0.0};  // marked(): how near a face p must lie
  IsoRanges mIsos;
};

}  // namespace isc
