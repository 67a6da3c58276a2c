/// \file box_contour.cpp
#include "bsurf/box_contour.h"

#include <algorithm>
#include <cmath>

#include "bsurf/raster.h"
#include "volume/volume.h"

namespace isc {

namespace {

template <class T>
void faceRanges(const Volume& v, int axis, int side, int nb, int nc, float* lo, float* hi) {
  const VoxelGrid<T> g = v.grid<T>();
  const int n[3] = {g.nx, g.ny, g.nz};
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  const int k = BoxContour::kCell;
  int p[3];
  p[axis] = side ? n[axis] - 1 : 0;
  for (int j = 0; j < nc; ++j)
    for (int i = 0; i < nb; ++i) {
      float mn = HUGE_VALF, mx = -HUGE_VALF;
      const int b0 = std::max(0, i * k - 1), b1 = std::min(n[b] - 1, i * k + k + 1);
      const int c0 = std::max(0, j * k - 1), c1 = std::min(n[c] - 1, j * k + k + 1);
      for (p[c] = c0; p[c] <= c1; ++p[c])
        for (p[b] = b0; p[b] <= b1; ++p[b]) {
          const float s = g.at(p[0], p[1], p[2]);
          if (s != s) {  // NaN holds every value, as in PARC's ranges
            mn = -HUGE_VALF;
            mx = HUGE_VALF;
          }
          mn = std::min(mn, s);
          mx = std::max(mx, s);
        }
      lo[size_t(j) * nb + i] = mn;
      hi[size_t(j) * nb + i] = mx;
    }
}

}  // namespace

void BoxContour::build(const Volume& v) {
  size_t total = 0;
  Face faces[6];
  for (int f = 0; f < 6; ++f) {
    const int a = f / 2;
    for (int e = 0; e < 2; ++e)
      faces[f].cells[e] = std::max(1, (v.dim((a + 1 + e) % 3) - 1 + kCell - 1) / kCell);
    faces[f].first = total;
    total += size_t(faces[f].cells[0]) * size_t(faces[f].cells[1]);
  }
  std::vector<float> lo(total), hi(total);
  std::vector<uint8_t> marked(total, 0);
  std::vector<uint32_t> list;
  list.reserve(total);
  for (int f = 0; f < 6; ++f) {
    float* l = lo.data() + faces[f].first;
    float* h = hi.data() + faces[f].first;
    const int nb = faces[f].cells[0], nc = faces[f].cells[1];
    switch (v.type()) {
      case ISC_VOXEL_UINT8: faceRanges<uint8_t>(v, f / 2, f % 2, nb, nc, l, h); break;
      case ISC_VOXEL_INT16: faceRanges<int16_t>(v, f / 2, f % 2, nb, nc, l, h); break;
      case ISC_VOXEL_UINT16: faceRanges<uint16_t>(v, f / 2, f % 2, nb, nc, l, h); break;
      case ISC_VOXEL_FLOAT32: faceRanges<float>(v, f / 2, f % 2, nb, nc, l, h); break;
    }
  }
  mLo.swap(lo);
  mHi.swap(hi);
  mMarked.swap(marked);
  mList.swap(list);
  for (int f = 0; f < 6; ++f) mFaces[f] = faces[f];
  for (int a = 0; a < 3; ++a) mDims[a] = v.dim(a);
  mIsos = IsoRanges();
  mVolumeId = v.id();
}

void BoxContour::select(const IsoRanges& isos) noexcept {
  mList.clear();
  for (Face& face : mFaces) {
    const size_t n = size_t(face.cells[0]) * size_t(face.cells[1]);
    face.markedCount = 0;
    for (size_t i = face.first; i < face.first + n; ++i) {
      mMarked[i] = isos.meets(mLo[i], mHi[i]);
      if (mMarked[i]) {
        mList.push_back(uint32_t(i));  // within the capacity reserved
        ++face.markedCount;
      }
    }
  }
  mIsos = isos;
}

bool BoxContour::marked(const glm::dvec3& p) const noexcept {
  if (mList.empty()) return false;
  for (int a = 0; a < 3; ++a) {
    const double hiA = double(mDims[a] - 1);
    const double tol = 1e-6 * (1.0 + hiA);
    for (int side = 0; side < 2; ++side) {
      if (!(std::fabs(p[a] - (side ? hiA : 0.0)) <= tol)) continue;
      const Face& face = mFaces[2 * a + side];
      if (face.markedCount == 0) continue;
      int cell[2];
      for (int e = 0; e < 2; ++e) {
        const double u = std::floor(p[(a + 1 + e) % 3] / kCell);
        cell[e] = int(std::max(0.0, std::min(double(face.cells[e] - 1), u)));
      }
      if (mMarked[face.first + size_t(cell[1]) * face.cells[0] + cell[0]]) return true;
    }
  }
  return false;
}

void BoxContour::draw(const glm::dmat4& m, unsigned faces, float* cover, int width,
                      int height) const {
  DepthTarget t;
  t.nearZ = cover;
  t.width = width;
  t.height = height;
  t.yEnd = height;
  size_t next = 0;
  for (int f = 0; f < 6; ++f) {
    const Face& face = mFaces[f];
    const size_t begin = next;
    next += face.markedCount;
    if (!(faces & (1u << f))) continue;
    const int a = f / 2, b = (a + 1) % 3, c = (a + 2) % 3;
    const double fixed = (f % 2) ? double(mDims[a] - 1) : 0.0;
    for (size_t l = begin; l < next; ++l) {
      const size_t i = mList[l] - face.first;
      const int cb = int(i % size_t(face.cells[0])), cc = int(i / size_t(face.cells[0]));
      const double b0 = cb * kCell, b1 = std::min(double(mDims[b] - 1), b0 + kCell);
      const double c0 = cc * kCell, c1 = std::min(double(mDims[c] - 1), c0 + kCell);
      const double uv[4][2] = {{b0, c0}, {b1, c0}, {b1, c1}, {b0, c1}};
      glm::dvec4 clip[4];
      for (int q = 0; q < 4; ++q) {
        glm::dvec4 p(0.0, 0.0, 0.0, 1.0);
        p[a] = fixed;
        p[b] = uv[q][0];
        p[c] = uv[q][1];
        clip[q] = m * p;
      }
      rasterPolygon(t, clip, 4);
    }
  }
}

uint64_t BoxContour::memoryBytes() const noexcept {
  return (mLo.capacity() + mHi.capacity()) * sizeof(float) + mMarked.capacity() +
         mList.capacity() * sizeof(uint32_t);
}

}  // namespace isc
