/**
 * \file volumes.h
 * \brief Analytic test volumes (float32 voxels) and their reference copies.
 *
 * Each generator samples a closed-form field at the voxels. The library and
 * the reference tracer are then given exactly the same float values, so both
 * see the same trilinear field; closed forms (plane, sphere) serve where the
 * trilinear field reproduces them exactly or nearly.
 */
#ifndef ISC_TEST_VOLUMES_H
#define ISC_TEST_VOLUMES_H

#include <functional>
#include <string>
#include <vector>

#include "mat.h"
#include "reference_tracer.h"

namespace isct {

struct AnalyticVolume {
  std::string name;
  int dims[3] = {0, 0, 0};
  std::vector<float> data;  ///< x fastest, packed
  /** When use_matrix is false the library gets spacing (and a zero origin);
   *  otherwise index_to_world through ISC_VOLUME_MATRIX. */
  double spacing[3] = {1, 1, 1};
  bool use_matrix = false;
  Mat4 matrix = Mat4::identity();
  double iso = 0;  ///< the natural isovalue of the field

  Mat4 indexToWorld() const;
  size_t voxelCount() const {
    return static_cast<size_t>(dims[0]) * dims[1] * dims[2];
  }
  float at(int i, int j, int k) const {
    return data[static_cast<size_t>(i) +
                static_cast<size_t>(dims[0]) * (j + static_cast<size_t>(dims[1]) * k)];
  }
  /** World-space bounding box of the index box [0,n-1]^3. */
  void worldBounds(Vec3 *lo, Vec3 *hi) const;
  /** The reference tracer's copy (same values, as doubles). */
  RefVolume toRef() const;
};

/** Samples f(world position) at every voxel of an nx x ny x nz grid. */
AnalyticVolume sampleWorld(const std::string &name, int nx, int ny, int nz,
                           const Mat4 &index_to_world, bool use_matrix,
                           const std::function<double(Vec3)> &f);

/** f = a . (i,j,k) + b in index space: its trilinear isosurface is exactly
 *  the plane a . p + b = iso. */
AnalyticVolume linearField(int nx, int ny, int nz, Vec3 a, double b, double iso);

/** f = R - |p_world - c_world| (world units), iso 0: a ball of radius R. */
AnalyticVolume sphereField(int nx, int ny, int nz, Vec3 spacing, Vec3 center_world,
                           double radius);

/** f = thickness/2 - | |p_world - c| - R |, iso 0: a shell of that
 *  thickness (world units) around radius R. */
AnalyticVolume shellField(int nx, int ny, int nz, Vec3 spacing, Vec3 center_world,
                          double radius, double thickness);

/** Torus around the world z axis through c: f = r - dist(p, circle(R)). */
AnalyticVolume torusField(int nx, int ny, int nz, const Mat4 &index_to_world,
                          bool use_matrix, Vec3 center_world, double R, double r);

/** f = (i - cx)(j - cy): bilinear, so the trilinear interpolant reproduces
 *  it exactly; along a ray it is a quadratic in t, so a ray can cross a
 *  positive isovalue twice inside one cell. iso is set to `iso`. */
AnalyticVolume saddleField(int nx, int ny, int nz, double cx, double cy, double iso);

/** The Marschner-Lobb test signal (f_M = 6, alpha = 0.25) on [-1,1]^3
 *  sampled at n^3 voxels (spacing 1 in world units), iso 0.5. */
AnalyticVolume marschnerLobb(int n = 64);

}  // namespace isct

#endif
