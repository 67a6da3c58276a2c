/// \file ray.h
/// \brief A ray in index space and its clipping to the volume's box.
#pragma once

#include <cmath>

namespace isc {

/// o + t d in index space, d of unit length (so t counts voxels);
/// [tEnter, tExit] is the part inside the box [0,n-1]^3 and the clip range.
/// A pixel's ray has its origin at its box entry (setupRay), so that
/// o + t d keeps its precision however far the near plane lies.
/// [tStart, tStop] within it is the part to search (the bounding surface
/// and PARC narrow it); the sample lattice stays anchored at tEnter, so a
/// narrowed ray takes the same samples as the full one.
struct Ray {
  double o[3];
  double d[3];
  double tEnter;
  double tExit;
  double tStart;
  double tStop;
  // The search starts at a bounding surface (tStart), so it expects a
  // crossing soon (searchStartLevel).
  bool nearSurface = false;
};

/// The part [t0, t1] of [tMin, tMax] where o + t d lies in the box
/// [lo, hi] (per axis); false if nothing is left. A zero direction
/// component keeps the ray only if its origin lies within that axis' slab
/// (no 0 * inf NaNs).
inline bool slabSpan(const Ray& r, const double lo[3], const double hi[3], double tMin,
                     double tMax, double& t0, double& t1) noexcept {
  t0 = tMin;
  t1 = tMax;
  for (int a = 0; a < 3; ++a) {
    if (r.d[a] == 0.0) {
      if (r.o[a] < lo[a] || r.o[a] > hi[a]) return false;
      continue;
    }
    const double inv = 1.0 / r.d[a];
    double ta = (lo[a] - r.o[a]) * inv, tb = (hi[a] - r.o[a]) * inv;
    if (ta > tb) {
      const double s = ta;
      ta = tb;
      tb = s;
    }
    t0 = ta > t0 ? ta : t0;
    t1 = tb < t1 ? tb : t1;
  }
  return t0 <= t1;
}

/// Clips [tMin, tMax] to the box [0, dims-1]; false if nothing is left.
inline bool clipToBox(Ray& r, const int dims[3], double tMin,
                      double tMax) noexcept {
  const double lo[3] = {0.0, 0.0, 0.0};
  const double hi[3] = {double(dims[0] - 1), double(dims[1] - 1), double(dims[2] - 1)};
  double t0, t1;
  if (!slabSpan(r, lo, hi, tMin, tMax, t0, t1)) return false;
  r.tEnter = r.tStart = t0;
  r.tExit = r.tStop = t1;
  return true;
}

}  // namespace isc
