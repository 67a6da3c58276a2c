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

/// Clamping as Sampler<T> does, and its interpolation.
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
  /// The trilinear interpolation of Sampler<T>::at, operation for operation.
  static float lerp3(v4f lo, v4f hi, v4f f) noexcept {
    const v4f x = lo + f[0] * (hi - lo);  // x00, x10, x01, x11
    const v4f xa = __builtin_shufflevector(x, x, 0, 2, 0, 2);  // x00, x01
    const v4f xb = __builtin_shufflevector(x, x, 1, 3, 1, 3);  // x10, x11
    const v4f y = xa + f[1] * (xb - xa);                       // y0, y1
    return y[0] + f[2] * (y[1] - y[0]);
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
    p = vmin(vmax(p, v4f{}), this->hiV);
    const v4i c = __builtin_convertvector(vmin(p, this->cellMaxF), v4i);
    const v4f f = p - __builtin_convertvector(c, v4f);
    const BrickedGrid<T>& g = this->g;
    const int64_t x0 = g.ox[c[0]], x1 = nx1[c[0]];
    const int64_t y0 = g.oy[c[1]], y1 = ny1[c[1]];
    const int64_t z0 = g.oz[c[2]], z1 = nz1[c[2]];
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
    return Base::lerp3(lo, hi, f);
  }
};

}  // namespace isc
