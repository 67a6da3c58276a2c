/// \file box_contour.cpp
#include "bsurf/box_contour.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "bsurf/raster.h"
#include "volume/volume.h"

namespace isc {

namespace {

/// The ranges of the cells of the two faces across `axis`, separably:
/// each pair of face rows (c fixed) is read once, with the row one voxel
/// inside each face, into the range of the two at each b (line: low
/// ends of side 0 and 1, then high ends; one pass, as the rows often
/// share memory pages), then each cell's range over its span of b (one
/// voxel beyond it each way) into rowLo/rowHi (2 x n_c x nb), then over
/// its span of rows into lo[side], hi[side].
template <class T>
void faceRanges(const Volume& v, int axis, int nb, int nc, float* line, float* rowLo,
                float* rowHi, float* const lo[2], float* const hi[2]) {
  const VoxelGrid<T> g = v.grid<T>();
  const int n[3] = {g.nx, g.ny, g.nz};
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  const int k = BoxContour::kCell;
  const int64_t stride[3] = {g.sx, g.sy, g.sz};
  const int64_t across = int64_t(n[axis] - 1) * stride[axis];
  const int64_t inward = n[axis] > 1 ? stride[axis] : 0;
  const size_t plane = size_t(n[c]) * nb;
  auto value = [](const unsigned char* at) {
    T s;
    std::memcpy(&s, at, sizeof(T));
    return float(s);
  };
  for (int r = 0; r < n[c]; ++r) {
    const unsigned char* row = g.base + int64_t(r) * stride[c];
    for (int q = 0; q < n[b]; ++q) {
      const unsigned char* face[2] = {row + int64_t(q) * stride[b],
                                      row + int64_t(q) * stride[b] + across};
      for (int side = 0; side < 2; ++side) {
        const float u = value(face[side]), w = value(face[side] + (side ? -inward : inward));
        const bool nan = u != u || w != w;  // NaN holds every value, as in PARC's ranges
        line[side * n[b] + q] = nan ? -HUGE_VALF : std::min(u, w);
        line[(2 + side) * n[b] + q] = nan ? HUGE_VALF : std::max(u, w);
      }
    }
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < nb; ++i) {
        float mn = HUGE_VALF, mx = -HUGE_VALF;
        const int b0 = std::max(0, i * k - 1), b1 = std::min(n[b] - 1, i * k + k + 1);
        for (int q = b0; q <= b1; ++q) {
          mn = std::min(mn, line[side * n[b] + q]);
          mx = std::max(mx, line[(2 + side) * n[b] + q]);
        }
        rowLo[side * plane + size_t(r) * nb + i] = mn;
        rowHi[side * plane + size_t(r) * nb + i] = mx;
      }
  }
  for (int side = 0; side < 2; ++side)
    for (int j = 0; j < nc; ++j) {
      const int c0 = std::max(0, j * k - 1), c1 = std::min(n[c] - 1, j * k + k + 1);
      for (int i = 0; i < nb; ++i) {
        float mn = HUGE_VALF, mx = -HUGE_VALF;
        for (int r = c0; r <= c1; ++r) {
          mn = std::min(mn, rowLo[side * plane + size_t(r) * nb + i]);
          mx = std::max(mx, rowHi[side * plane + size_t(r) * nb + i]);
        }
        lo[side][size_t(j) * nb + i] = mn;
        hi[side][size_t(j) * nb + i] = mx;
      }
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
  size_t rows = 0;  // the largest face's n_c x nb
  for (int f = 0; f < 6; ++f)
    rows = std::max(rows, size_t(v.dim((f / 2 + 2) % 3)) * size_t(faces[f].cells[0]));
  std::vector<float> rowLo(2 * rows), rowHi(2 * rows);
  std::vector<float> line(4 * size_t(std::max({v.dim(0), v.dim(1), v.dim(2)})));
  for (int a = 0; a < 3; ++a) {
    const Face& face = faces[2 * a];  // both sides have the same cells
    float* const l[2] = {lo.data() + faces[2 * a].first, lo.data() + faces[2 * a + 1].first};
    float* const h[2] = {hi.data() + faces[2 * a].first, hi.data() + faces[2 * a + 1].first};
    const int nb = face.cells[0], nc = face.cells[1];
    float *ln = line.data(), *rl = rowLo.data(), *rh = rowHi.data();
    switch (v.type()) {
      case ISC_VOXEL_UINT8: faceRanges<uint8_t>(v, a, nb, nc, ln, rl, rh, l, h); break;
      case ISC_VOXEL_INT16: faceRanges<int16_t>(v, a, nb, nc, ln, rl, rh, l, h); break;
      case ISC_VOXEL_UINT16: faceRanges<uint16_t>(v, a, nb, nc, ln, rl, rh, l, h); break;
      case ISC_VOXEL_FLOAT32: faceRanges<float>(v, a, nb, nc, ln, rl, rh, l, h); break;
    }
  }
  mLo.swap(lo);
  mHi.swap(hi);
  mMarked.swap(marked);
  mList.swap(list);
  for (int f = 0; f < 6; ++f) mFaces[f] = faces[f];
  for (int a = 0; a < 3; ++a) {
    mDims[a] = v.dim(a);
    mTol[a] = 1e-6 * (1.0 + double(mDims[a] - 1));
  }
  mMarkedFaces = 0;
  mIsos = IsoRanges();
  mVolumeId = v.id();
}

void BoxContour::select(const IsoRanges& isos) noexcept {
  mList.clear();
  mMarkedFaces = 0;
  for (int f = 0; f < 6; ++f) {
    Face& face = mFaces[f];
    const size_t n = size_t(face.cells[0]) * size_t(face.cells[1]);
    face.markedCount = 0;
    for (size_t i = face.first; i < face.first + n; ++i) {
      mMarked[i] = isos.meets(mLo[i], mHi[i]);
      if (mMarked[i]) {
        mList.push_back(uint32_t(i));  // within the capacity reserved
        ++face.markedCount;
      }
    }
    if (face.markedCount > 0) mMarkedFaces |= 1u << f;
  }
  mIsos = isos;
}

bool BoxContour::marked(const glm::dvec3& p) const noexcept {
  // Only the faces with a marked cell (called per ray: on the hip CT two
  // of the six have any).
  for (unsigned bits = mMarkedFaces; bits != 0; bits &= bits - 1) {
    const int f = __builtin_ctz(bits), a = f / 2;
    const double plane = (f & 1) ? double(mDims[a] - 1) : 0.0;
    if (!(std::fabs(p[a] - plane) <= mTol[a])) continue;
    const Face& face = mFaces[f];
    int cell[2];
    for (int e = 0; e < 2; ++e) {
      // Clamped to >= 0 first, so truncation is floor (std::floor is a
      // library call without SSE4.1, and this runs for every saved miss).
      const double u = std::max(0.0, p[(a + 1 + e) % 3]) * (1.0 / kCell);
      cell[e] = std::min(face.cells[e] - 1, int(std::min(u, double(face.cells[e]))));
    }
    if (mMarked[face.first + size_t(cell[1]) * face.cells[0] + cell[0]]) return true;
  }
  return false;
}

void BoxContour::draw(const glm::dmat4& m, unsigned faces, float* cover, int width,
                      int height) const {
  const DepthTarget t = nearTarget(cover, width, height);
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
