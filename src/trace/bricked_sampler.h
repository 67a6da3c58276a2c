/// \file bricked_sampler.h
/// \brief The sampler over a volume's bricked copy (volume/bricked.h) with the
/// interface of Sampler<T> (traverse.h): at(), operator(), and the members
/// the exact mode reads (g with offset and atOffset, cellMax). It computes the same
/// floats as Sampler<T> in the same order, only the addresses differ, so an
/// image is byte-identical with bricking on or off (tests/unit/test_bricked).
#pragma once

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "trace/traverse.h"
#include "volume/bricked.h"
#include "volume/volume.h"

namespace isc {

/// Voxel access through the bricked copy for CellWalk and fieldAt, which
/// form a corner's address as the sum of per-axis offsets (offset()): here
/// the per-axis byte-offset tables of the bricked layout.
template <class T>
struct BrickedGrid {
  const unsigned char* base;
  const int64_t* ox;
  const int64_t* oy;
  const int64_t* oz;
  int nx, ny, nz;

  explicit BrickedGrid(const Volume& v, const BrickedVolume& b) noexcept
      : base(b.data()), ox(b.offsets(0)), oy(b.offsets(1)), oz(b.offsets(2)),
        nx(v.dim(0)), ny(v.dim(1)), nz(v.dim(2)) {}

  float at(int i, int j, int k) const noexcept {
    return load(base + (ox[i] + oy[j] + oz[k]));
  }
  int64_t offset(int a, int i) const noexcept { return (a == 0 ? ox : a == 1 ? oy : oz)[i]; }
  float atOffset(int64_t offset) const noexcept { return load(base + offset); }

 private:
  static float load(const unsigned char* p) noexcept {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return static_cast<float>(v);
  }
};

/// What the bricked sampler has as Sampler<T> has it: the grid the exact mode
/// reads, and the clamping bounds locateCell takes.
template <class T>
struct BrickedSamplerBase {
  BrickedGrid<T> g;
  int cellMax[3];
  v4f hiV;
  v4f cellMaxF;

  BrickedSamplerBase(const Volume& v, const BrickedVolume& b) noexcept
      : g(v, b) {
    for (int a = 0; a < 3; ++a) {
      cellMax[a] = std::max(v.dim(a) - 2, 0);
      hiV[a] = float(v.dim(a) - 1);
      cellMaxF[a] = float(cellMax[a]);
    }
    hiV[3] = 0.0f;
    cellMaxF[3] = 0.0f;
  }

 protected:
  static T load(const unsigned char* p) noexcept {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  }
};

/// Parker et al.'s bricks, no duplication: each corner's address is the
/// sum of one table entry per axis (lower or upper corner).
template <class T>
struct BrickedSampler : BrickedSamplerBase<T> {
  using Base = BrickedSamplerBase<T>;
  const int64_t* nx1;  // offsets of min(i + 1, n - 1) per axis
  const int64_t* ny1;
  const int64_t* nz1;

  explicit BrickedSampler(const Volume& v)
      : BrickedSampler(v, v.bricked()) {}
  BrickedSampler(const Volume& v, const BrickedVolume& b) noexcept
      : Base(v, b), nx1(b.offsetsNext(0)), ny1(b.offsetsNext(1)),
        nz1(b.offsetsNext(2)) {}

  float operator()(float x, float y, float z) const noexcept {
    const v4f p = {x, y, z, 0.0f};
    return at(p);
  }

  float at(v4f p) const noexcept {
    v4i c;
    v4f f;
    locateCell(p, this->hiV, this->cellMaxF, c, f);
    const BrickedGrid<T>& g = this->g;
    return interpolate(g.ox[c[0]], nx1[c[0]], g.oy[c[1]], ny1[c[1]], g.oz[c[2]], nz1[c[2]],
                       f[0], f[1], f[2]);
  }

  /// at(p + e_a) - at(p - e_a) for each axis a (lanes x, y, z; lane 3
  /// zero), the same floats as six at() calls: a shifted point shares the
  /// clamped cell and fraction of p on the two other axes, so each axis is
  /// located three times instead of six samples locating all three.
  v4f centralDifferences(float x, float y, float z) const noexcept {
    v4i c[3];
    v4f f[3];  // [0] at p - e, [1] at p, [2] at p + e (per lane)
    locateShifts(x, y, z, this->hiV, this->cellMaxF, c, f);
    const BrickedGrid<T>& g = this->g;
    int64_t lo[3][3], hi[3][3];  // [shift][axis]: the cell's low and high corner offsets
    for (int s = 0; s < 3; ++s) {
      lo[s][0] = g.ox[c[s][0]];
      hi[s][0] = nx1[c[s][0]];
      lo[s][1] = g.oy[c[s][1]];
      hi[s][1] = ny1[c[s][1]];
      lo[s][2] = g.oz[c[s][2]];
      hi[s][2] = nz1[c[s][2]];
    }
    auto sample = [&](int sx, int sy, int sz) {
      return interpolate(lo[sx][0], hi[sx][0], lo[sy][1], hi[sy][1], lo[sz][2], hi[sz][2],
                         f[sx][0], f[sy][1], f[sz][2]);
    };
    return v4f{sample(2, 1, 1) - sample(0, 1, 1), sample(1, 2, 1) - sample(1, 0, 1),
               sample(1, 1, 2) - sample(1, 1, 0), 0.0f};
  }

 private:
  /// The trilinear interpolant of the cell with corner offsets x0, x1
  /// (low and high x), y0, y1 and z0, z1.
  float interpolate(int64_t x0, int64_t x1, int64_t y0, int64_t y1, int64_t z0, int64_t z1,
                    float fx, float fy, float fz) const noexcept {
    const BrickedGrid<T>& g = this->g;
    const unsigned char* b00 = g.base + (y0 + z0);
    const unsigned char* b10 = g.base + (y1 + z0);
    const unsigned char* b01 = g.base + (y0 + z1);
    const unsigned char* b11 = g.base + (y1 + z1);
    v4f lo, hi;
    if constexpr (std::is_integral_v<T>) {
      const v4i l = {Base::load(b00 + x0), Base::load(b10 + x0),
                     Base::load(b01 + x0), Base::load(b11 + x0)};
      const v4i h = {Base::load(b00 + x1), Base::load(b10 + x1),
                     Base::load(b01 + x1), Base::load(b11 + x1)};
      lo = __builtin_convertvector(l, v4f);
      hi = __builtin_convertvector(h, v4f);
    } else {
      lo = v4f{Base::load(b00 + x0), Base::load(b10 + x0),
               Base::load(b01 + x0), Base::load(b11 + x0)};
      hi = v4f{Base::load(b00 + x1), Base::load(b10 + x1),
               Base::load(b01 + x1), Base::load(b11 + x1)};
    }
    return lerp3(lo, hi, fx, fy, fz);
  }
};

}  // namespace isc
