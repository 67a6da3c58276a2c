/**
 * \file reference_tracer.h
 * \brief An independent double-precision isosurface ray caster: the oracle.
 *
 * It shares no code with the library. Per pixel it unprojects the pixel
 * centre, maps the ray into index space, clips it to the box [0,n-1]^3,
 * splits it at every cell boundary it crosses (all plane crossings sorted:
 * no DDA state to get wrong), and inside each piece samples the cell's
 * trilinear interpolant densely and at its extrema along the ray (a cubic
 * there: between samples it is then monotone, so no crossing hides
 * between two), bisecting every change of the inside state (v >= iso is
 * inside) to 1e-9 voxel. Slow and simple on purpose.
 *
 * A cell whose 8 corners are all below iso - margin or all >= iso + margin
 * is skipped: the trilinear interpolant is a convex combination of its
 * corners, so it cannot reach the isovalue there, and (with the margin) it
 * cannot graze it either.
 */
#ifndef ISC_TEST_REFERENCE_TRACER_H
#define ISC_TEST_REFERENCE_TRACER_H

#include <functional>
#include <limits>
#include <vector>

#include "mat.h"

namespace isct {

/** A scalar volume: values[i + nx*(j + ny*k)] in rescaled units. */
struct RefVolume {
  int dims[3] = {0, 0, 0};
  std::vector<double> values;
  Mat4 index_to_world = Mat4::identity();

  double at(int i, int j, int k) const {
    return values[static_cast<size_t>(i) +
                  static_cast<size_t>(dims[0]) *
                      (static_cast<size_t>(j) + static_cast<size_t>(dims[1]) * k)];
  }
  /** Fills values from f(i, j, k). */
  void fill(const std::function<double(int, int, int)> &f);
};

/** OpenGL-style camera: column-major view and projection, viewport. */
struct RefCamera {
  Mat4 view = Mat4::identity();
  Mat4 proj = Mat4::identity();
  int width = 1, height = 1;
};

/** A ray in index space: points o + t*d, d of unit length (voxels). */
struct RefRay {
  bool box_hit = false;
  Vec3 o, d;
  double t_near_far = 0;  ///< t of the far-plane point (the ray ends there)
  double t_enter = 0, t_exit = 0;  ///< the part inside the box, if box_hit
};

/** What the reference finds along one ray. */
struct RefHit {
  bool box_hit = false;
  bool hit = false;
  /** The field at box entry is already >= iso. */
  bool starts_inside = false;
  double g_entry = 0;  ///< f - iso at box entry
  double g_exit = 0;   ///< f - iso at box exit
  double t = std::numeric_limits<double>::infinity();       ///< first crossing
  double t_next = std::numeric_limits<double>::infinity();  ///< the next one
  double depth = std::numeric_limits<double>::infinity();   ///< -z_eye (world)
  /** d(eye depth)/dt: world depth units per voxel travelled along the ray.
   *  Divide a depth difference by it to get voxels along the ray. */
  double ddepth_dt = 0;
  Vec3 p_index, p_world;  ///< first crossing
  /** Smallest |f - iso| / |grad f| (index space, i.e. voxels) over the local
   *  extrema of f along the ray at t <= first crossing + 1 voxel (the whole
   *  ray when there is no crossing): how close the ray comes to touching
   *  the isosurface tangentially. +inf when there is no such extremum. */
  double clearance = std::numeric_limits<double>::infinity();
};

class ReferenceTracer {
 public:
  explicit ReferenceTracer(RefVolume volume, int substeps = 64);

  const RefVolume &volume() const { return mVol; }

  /** The ray through window position (wx, wy) (GL window coordinates:
   *  y = 0 at the bottom), from the near plane (ndc z = -1) to the far
   *  plane (ndc z = +1). */
  RefRay windowRay(const RefCamera &cam, double wx, double wy) const;
  /** The ray of the pixel in column x, output row `row` (rows top-down
   *  unless bottom_up), through its centre. */
  RefRay pixelRay(const RefCamera &cam, int x, int row,
                  bool bottom_up = false) const;

  RefHit trace(const RefCamera &cam, const RefRay &ray, double iso) const;
  /** Every pixel, rows top-down: result[row * width + x]. */
  std::vector<RefHit> render(const RefCamera &cam, double iso) const;

  /** Trilinear field at an index-space point (cell clamped to the box). */
  double field(Vec3 p) const;
  /** Its gradient (index space) from the same cell's interpolant. */
  Vec3 gradient(Vec3 p) const;
  /** Linear eye depth of an index-space point. */
  double eyeDepth(const RefCamera &cam, Vec3 p_index) const;

 private:
  struct Cell {
    double c[8];  // corners, bit 0 = x+1, bit 1 = y+1, bit 2 = z+1
    int base[3];
    double vmin, vmax;
  };
  void loadCell(int ci, int cj, int ck, Cell *cell) const;
  static double evalCell(const Cell &cell, Vec3 p, Vec3 *grad);

  RefVolume mVol;
  Mat4 mWorldToIndex;
  int mSubsteps;
};

}  // namespace isct

#endif
