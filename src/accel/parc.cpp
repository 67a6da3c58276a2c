/// \file parc.cpp
#include "accel/parc.h"

#include <algorithm>
#include <cmath>

#include "volume/volume.h"

namespace isc {

namespace {

template <class T>
void blockRanges(const Volume& v, int k, const int n[3], float* lo,
                 float* hi) {
  const VoxelGrid<T> g = v.grid<T>();
  for (int bz = 0; bz < n[2]; ++bz)
    for (int by = 0; by < n[1]; ++by)
      for (int bx = 0; bx < n[0]; ++bx) {
        float mn = HUGE_VALF, mx = -HUGE_VALF;
        const int z1 = std::min(bz * k + k, g.nz - 1);
        const int y1 = std::min(by * k + k, g.ny - 1);
        const int x1 = std::min(bx * k + k, g.nx - 1);
        for (int z = bz * k; z <= z1; ++z)
          for (int y = by * k; y <= y1; ++y)
            for (int x = bx * k; x <= x1; ++x) {
              const float s = g.at(x, y, z);
              // NaN voxels: count as holding every value (never culled).
              if (s != s) {
                mn = -HUGE_VALF;
                mx = HUGE_VALF;
              }
              mn = std::min(mn, s);
              mx = std::max(mx, s);
            }
        const size_t b = (size_t(bz) * n[1] + by) * n[0] + bx;
        lo[b] = mn;
        hi[b] = mx;
      }
}

}  // namespace

namespace {
// Macrocells of k cells per axis (the last one partial).
void cellsPerAxis(const Volume& v, int k, int n[3]) {
  for (int a = 0; a < 3; ++a) n[a] = std::max(1, (v.dim(a) - 1 + k - 1) / k);
}
}  // namespace

uint64_t ParcCells::rangeBytes(const Volume& v, int k) {
  int n[3];
  cellsPerAxis(v, k, n);
  return 2 * sizeof(float) * uint64_t(n[0]) * uint64_t(n[1]) * uint64_t(n[2]);
}

void ParcCells::build(const Volume& v, int k) {
  int n[3];
  cellsPerAxis(v, k, n);
  const size_t count = size_t(n[0]) * n[1] * n[2];
  std::vector<float> lo(count), hi(count);
  switch (v.type()) {
    case ISC_VOXEL_UINT8: blockRanges<uint8_t>(v, k, n, lo.data(), hi.data()); break;
    case ISC_VOXEL_INT16: blockRanges<int16_t>(v, k, n, lo.data(), hi.data()); break;
    case ISC_VOXEL_UINT16: blockRanges<uint16_t>(v, k, n, lo.data(), hi.data()); break;
    case ISC_VOXEL_FLOAT32: blockRanges<float>(v, k, n, lo.data(), hi.data()); break;
  }
  mLo.swap(lo);
  mHi.swap(hi);
  for (int a = 0; a < 3; ++a) {
    mN[a] = n[a];
    mDims[a] = v.dim(a);
  }
  mK = k;
  mVolumeId = v.id();
}

bool ParcCells::activeSpan(const double o[3], const double d[3], double t0, double t1,
                           const IsoRanges& isos, double& a, double& b) const noexcept {
  if (!(t0 < t1) || mK <= 0) return false;
  int cell[3], step[3];
  double next[3], delta[3];
  for (int ax = 0; ax < 3; ++ax) {
    const double p = o[ax] + t0 * d[ax];
    const double c = std::floor(p / mK);
    cell[ax] = int(std::max(0.0, std::min(double(mN[ax] - 1), c)));
    step[ax] = d[ax] > 0.0 ? 1 : -1;
    // A line along the axis, or leaving the clamped range at once, stays
    // in this macrocell row.
    const int to = cell[ax] + step[ax];
    if (d[ax] == 0.0 || to < 0 || to >= mN[ax]) {
      next[ax] = HUGE_VAL;
      delta[ax] = HUGE_VAL;
      continue;
    }
    const double face = double(d[ax] > 0.0 ? cell[ax] + 1 : cell[ax]) * mK;
    next[ax] = (face - o[ax]) / d[ax];
    delta[ax] = double(mK) / std::fabs(d[ax]);
  }
  bool found = false;
  double t = t0;
  const int maxSteps = mN[0] + mN[1] + mN[2] + 3;
  for (int n = 0; n <= maxSteps && t < t1; ++n) {
    int ax = 0;
    if (next[1] < next[ax]) ax = 1;
    if (next[2] < next[ax]) ax = 2;
    const double leave = std::min(next[ax], t1);
    const size_t i = (size_t(cell[2]) * mN[1] + cell[1]) * mN[0] + cell[0];
    if (isos.meets(mLo[i], mHi[i])) {
      if (!found) a = t;
      found = true;
      b = leave;
    }
    if (!(next[ax] < t1)) break;
    t = next[ax];
    cell[ax] += step[ax];
    const int to = cell[ax] + step[ax];
    next[ax] = to < 0 || to >= mN[ax] ? HUGE_VAL : next[ax] + delta[ax];
  }
  return found;
}

template <class Put>
void ParcCells::eachFace(const IsoRanges& isos, Put put) const {
  auto active = [&](int x, int y, int z) {
    if (x < 0 || y < 0 || z < 0 || x >= mN[0] || y >= mN[1] || z >= mN[2])
      return false;
    const size_t b = (size_t(z) * mN[1] + y) * mN[0] + x;
    return isos.meets(mLo[b], mHi[b]);
  };
  auto edge = [&](int b, int a) {
    return float(std::min(b * mK, mDims[a] - 1));
  };
  for (int z = 0; z < mN[2]; ++z)
    for (int y = 0; y < mN[1]; ++y)
      for (int x = 0; x < mN[0]; ++x) {
        if (!active(x, y, z)) continue;
        const float x0 = edge(x, 0), x1 = edge(x + 1, 0);
        const float y0 = edge(y, 1), y1 = edge(y + 1, 1);
        const float z0 = edge(z, 2), z1 = edge(z + 1, 2);
        if (!active(x - 1, y, z)) put({x0, y0, z0, x0, y1, z0, x0, y1, z1, x0, y0, z1});
        if (!active(x + 1, y, z)) put({x1, y0, z0, x1, y1, z0, x1, y1, z1, x1, y0, z1});
        if (!active(x, y - 1, z)) put({x0, y0, z0, x1, y0, z0, x1, y0, z1, x0, y0, z1});
        if (!active(x, y + 1, z)) put({x0, y1, z0, x1, y1, z0, x1, y1, z1, x0, y1, z1});
        if (!active(x, y, z - 1)) put({x0, y0, z0, x1, y0, z0, x1, y1, z0, x0, y1, z0});
        if (!active(x, y, z + 1)) put({x0, y0, z1, x1, y0, z1, x1, y1, z1, x0, y1, z1});
      }
}

size_t ParcCells::faceCount(const IsoRanges& isos) const {
  size_t quads = 0;
  eachFace(isos, [&](const float(&)[12]) { ++quads; });
  return quads;
}

void ParcCells::faces(const IsoRanges& isos, size_t quads, std::vector<float>& out) const {
  out.resize(quads * 12);
  float* to = out.data();
  eachFace(isos, [&](const float (&v)[12]) { to = std::copy(v, v + 12, to); });
}

}  // namespace isc
