/// \file test_box_contour.cpp
/// \brief BoxContour's marked face cells against a direct scan of the face
/// voxels, on packed and padded volumes of several types.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "bsurf/box_contour.h"
#include "unit_util.h"

namespace isc {
namespace {

/// Whether some voxel within a voxel of cell (i, j) of face (axis, side),
/// on the face or in the layer one voxel inside it, lies on each side of
/// the isovalue range, read from `at`.
template <class At>
bool meetsDirect(At at, const int n[3], int axis, int side, int i, int j,
                 const IsoRanges& isos) {
  const int b = (axis + 1) % 3, c = (axis + 2) % 3, k = BoxContour::kCell;
  float lo = HUGE_VALF, hi = -HUGE_VALF;
  int p[3];
  const int face = side ? n[axis] - 1 : 0, inside = side ? std::max(0, face - 1) : std::min(face + 1, n[axis] - 1);
  for (const int layer : {face, inside}) {
    p[axis] = layer;
    for (p[c] = std::max(0, j * k - 1); p[c] <= std::min(n[c] - 1, j * k + k + 1); ++p[c])
      for (p[b] = std::max(0, i * k - 1); p[b] <= std::min(n[b] - 1, i * k + k + 1); ++p[b]) {
        const float s = at(p[0], p[1], p[2]);
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
  }
  return isos.meets(lo, hi);
}

template <class At>
void checkAgainstDirect(const Volume& vol, At at, const IsoRanges& isos, size_t* marked) {
  BoxContour bc;
  bc.build(vol);
  bc.select(isos);
  const int n[3] = {vol.dim(0), vol.dim(1), vol.dim(2)};
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3, k = BoxContour::kCell;
      for (int j = 0; j * k < std::max(1, n[c] - 1); ++j)
        for (int i = 0; i * k < std::max(1, n[b] - 1); ++i) {
          // The cell's centre: on this face only (a point on an edge is
          // on two faces and marked if either cell is).
          glm::dvec3 p(0.0);
          p[axis] = side ? n[axis] - 1 : 0;
          p[b] = i * k + 0.5 * std::min(k, n[b] - 1 - i * k);
          p[c] = j * k + 0.5 * std::min(k, n[c] - 1 - j * k);
          const bool want = meetsDirect(at, n, axis, side, i, j, isos);
          EXPECT_EQ(bc.marked(p), want) << "axis " << axis << " side " << side << " cell "
                                        << i << "," << j;
          *marked += want;
        }
    }
  // Off the box's faces nothing is marked (rays entering at a near or a
  // clip plane are not on a face).
  EXPECT_FALSE(bc.marked(glm::dvec3(0.5 * (n[0] - 1), 0.5 * (n[1] - 1), 0.5 * (n[2] - 1))));
}

TEST(BoxContour, MarksTheCellsAScanOfTheFaceVoxelsFinds) {
  std::mt19937 rng(7);
  size_t marked = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const int nx = 5 + 7 * trial, ny = 9 + 3 * trial, nz = 6 + 5 * trial;
    const std::vector<uint8_t> v = test::randomVoxels(rng, nx, ny, nz);
    std::unique_ptr<Volume> vol = test::makeVolume(v.data(), ISC_VOXEL_UINT8, nx, ny, nz);
    ASSERT_TRUE(vol);
    IsoRanges isos;
    isos.count = 2;
    isos.lo[0] = isos.hi[0] = 60.5f + 20 * trial;
    isos.lo[1] = isos.hi[1] = 190.25f;
    auto at = [&](int i, int j, int k) { return float(v[(size_t(k) * ny + j) * nx + i]); };
    checkAgainstDirect(*vol, at, isos, &marked);
  }
  EXPECT_GT(marked, 20u) << "the random fields cross the isovalues on the faces";
}

TEST(BoxContour, ReadsPaddedInt16Volumes) {
  std::mt19937 rng(11);
  const int nx = 11, ny = 7, nz = 9, pitch = 16;  // rows padded to 16 voxels
  std::vector<int16_t> v(size_t(pitch) * ny * nz, int16_t(-30000));
  std::uniform_int_distribution<int> u(-1000, 1000);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) v[(size_t(k) * ny + j) * pitch + i] = int16_t(u(rng) + 50 * i);
  isc_volume_desc d;
  initVolumeDesc(d);
  d.type = ISC_VOXEL_INT16;
  d.data = v.data();
  d.dims[0] = nx;
  d.dims[1] = ny;
  d.dims[2] = nz;
  d.strides[0] = 2;
  d.strides[1] = 2 * pitch;
  d.strides[2] = 2 * pitch * ny;
  std::unique_ptr<Volume> vol = Volume::create(d);
  ASSERT_TRUE(vol);
  IsoRanges isos;
  isos.count = 1;
  isos.lo[0] = isos.hi[0] = 700.0f;
  auto at = [&](int i, int j, int k) { return float(v[(size_t(k) * ny + j) * pitch + i]); };
  size_t marked = 0;
  checkAgainstDirect(*vol, at, isos, &marked);
  EXPECT_GT(marked, 3u);
}

}  // namespace
}  // namespace isc
