/**
 * \file volumes.cpp
 * \brief Analytic test volumes: see volumes.h.
 */
#include "volumes.h"

#include <algorithm>
#include <cmath>

namespace isct {

Mat4 AnalyticVolume::indexToWorld() const {
  if (use_matrix) return matrix;
  Mat4 m = Mat4::identity();
  m(0, 0) = spacing[0];
  m(1, 1) = spacing[1];
  m(2, 2) = spacing[2];
  return m;
}

void AnalyticVolume::worldBounds(Vec3 *lo, Vec3 *hi) const {
  Mat4 m = indexToWorld();
  Vec3 a(1e300, 1e300, 1e300), b(-1e300, -1e300, -1e300);
  for (int c = 0; c < 8; ++c) {
    Vec3 p((c & 1) ? dims[0] - 1 : 0, (c & 2) ? dims[1] - 1 : 0, (c & 4) ? dims[2] - 1 : 0);
    Vec3 w = transformPoint(m, p);
    for (int k = 0; k < 3; ++k) {
      a[k] = std::min(a[k], w[k]);
      b[k] = std::max(b[k], w[k]);
    }
  }
  *lo = a;
  *hi = b;
}

RefVolume AnalyticVolume::toRef() const {
  RefVolume r;
  for (int k = 0; k < 3; ++k) r.dims[k] = dims[k];
  r.values.assign(data.begin(), data.end());
  r.index_to_world = indexToWorld();
  return r;
}

AnalyticVolume sampleWorld(const std::string &name, int nx, int ny, int nz,
                           const Mat4 &index_to_world, bool use_matrix,
                           const std::function<double(Vec3)> &f) {
  AnalyticVolume v;
  v.name = name;
  v.dims[0] = nx;
  v.dims[1] = ny;
  v.dims[2] = nz;
  v.use_matrix = use_matrix;
  v.matrix = index_to_world;
  if (!use_matrix)
    for (int k = 0; k < 3; ++k) v.spacing[k] = index_to_world(k, k);
  v.data.resize(v.voxelCount());
  size_t idx = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        v.data[idx++] = static_cast<float>(f(transformPoint(index_to_world, Vec3(i, j, k))));
  return v;
}

static Mat4 diag(Vec3 s) {
  Mat4 m = Mat4::identity();
  m(0, 0) = s.x;
  m(1, 1) = s.y;
  m(2, 2) = s.z;
  return m;
}

AnalyticVolume linearField(int nx, int ny, int nz, Vec3 a, double b, double iso) {
  AnalyticVolume v = sampleWorld("linear", nx, ny, nz, Mat4::identity(), false,
                                 [&](Vec3 p) { return dot(a, p) + b; });
  v.iso = iso;
  return v;
}

AnalyticVolume sphereField(int nx, int ny, int nz, Vec3 spacing, Vec3 c, double radius) {
  AnalyticVolume v = sampleWorld("sphere", nx, ny, nz, diag(spacing), false,
                                 [&](Vec3 p) { return radius - length(p - c); });
  v.iso = 0;
  return v;
}

AnalyticVolume shellField(int nx, int ny, int nz, Vec3 spacing, Vec3 c, double radius,
                          double thickness) {
  AnalyticVolume v = sampleWorld("shell", nx, ny, nz, diag(spacing), false, [&](Vec3 p) {
    return 0.5 * thickness - std::fabs(length(p - c) - radius);
  });
  v.iso = 0;
  return v;
}

AnalyticVolume torusField(int nx, int ny, int nz, const Mat4 &m, bool use_matrix, Vec3 c,
                          double R, double r) {
  AnalyticVolume v = sampleWorld("torus", nx, ny, nz, m, use_matrix, [&](Vec3 p) {
    Vec3 q = p - c;
    double ring = std::sqrt(q.x * q.x + q.y * q.y) - R;
    return r - std::sqrt(ring * ring + q.z * q.z);
  });
  v.iso = 0;
  return v;
}

AnalyticVolume saddleField(int nx, int ny, int nz, double cx, double cy, double iso) {
  AnalyticVolume v = sampleWorld("saddle", nx, ny, nz, Mat4::identity(), false,
                                 [&](Vec3 p) { return (p.x - cx) * (p.y - cy); });
  v.iso = iso;
  return v;
}

AnalyticVolume marschnerLobb(int n) {
  const double kPi = 3.14159265358979323846;
  const double fM = 6.0, alpha = 0.25;
  AnalyticVolume v;
  v.name = "marschner_lobb";
  v.dims[0] = v.dims[1] = v.dims[2] = n;
  v.data.resize(v.voxelCount());
  size_t idx = 0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        double x = -1.0 + 2.0 * i / (n - 1), y = -1.0 + 2.0 * j / (n - 1),
               z = -1.0 + 2.0 * k / (n - 1);
        double r = std::sqrt(x * x + y * y);
        double rho = std::cos(2.0 * kPi * fM * std::cos(kPi * r / 2.0));
        v.data[idx++] = static_cast<float>(
            (1.0 - std::sin(kPi * z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha)));
      }
  v.iso = 0.5;
  return v;
}

}  // namespace isct
