/**
 * \file mat.h
 * \brief Tiny double-precision vector/matrix helpers for the tests.
 *
 * Deliberately independent of GLM and of the library's own math, so that
 * the reference tracer shares no code with what it checks. Matrices are
 * column-major like OpenGL and the public header: m[col * 4 + row].
 */
#ifndef ISC_TEST_MAT_H
#define ISC_TEST_MAT_H

#include <cmath>
#include <utility>

namespace isct {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3() = default;
  Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  double &operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, Vec3 a) { return a * s; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) {
  double l = length(a);
  return l > 0 ? a * (1.0 / l) : a;
}

struct Mat4 {
  double m[16];  ///< column-major
  double operator()(int row, int col) const { return m[col * 4 + row]; }
  double &operator()(int row, int col) { return m[col * 4 + row]; }
  static Mat4 identity() {
    Mat4 r{};
    for (int i = 0; i < 16; ++i) r.m[i] = (i % 5 == 0) ? 1.0 : 0.0;
    return r;
  }
  static Mat4 fromArray(const double *a) {
    Mat4 r{};
    for (int i = 0; i < 16; ++i) r.m[i] = a[i];
    return r;
  }
};

inline Mat4 operator*(const Mat4 &a, const Mat4 &b) {
  Mat4 r{};
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += a(row, k) * b(k, col);
      r(row, col) = s;
    }
  return r;
}

/** a * (v, w): returns the 4 components in out. */
inline void mul4(const Mat4 &a, const double v[4], double out[4]) {
  for (int row = 0; row < 4; ++row) {
    double s = 0;
    for (int k = 0; k < 4; ++k) s += a(row, k) * v[k];
    out[row] = s;
  }
}

/** Transforms a point (w = 1) and divides by the resulting w. */
inline Vec3 transformPoint(const Mat4 &a, Vec3 p) {
  double v[4] = {p.x, p.y, p.z, 1.0}, o[4];
  mul4(a, v, o);
  return {o[0] / o[3], o[1] / o[3], o[2] / o[3]};
}

/** Transforms a direction by the upper-left 3x3 block. */
inline Vec3 transformDir(const Mat4 &a, Vec3 d) {
  return {a(0, 0) * d.x + a(0, 1) * d.y + a(0, 2) * d.z,
          a(1, 0) * d.x + a(1, 1) * d.y + a(1, 2) * d.z,
          a(2, 0) * d.x + a(2, 1) * d.y + a(2, 2) * d.z};
}

/** Gauss-Jordan inversion with partial pivoting; false when singular. */
inline bool invert(const Mat4 &a, Mat4 *out) {
  double w[4][8];
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 8; ++c) w[r][c] = c < 4 ? a(r, c) : (c - 4 == r ? 1.0 : 0.0);
  for (int c = 0; c < 4; ++c) {
    int piv = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::fabs(w[r][c]) > std::fabs(w[piv][c])) piv = r;
    if (!(std::fabs(w[piv][c]) > 1e-300)) return false;
    if (piv != c)
      for (int k = 0; k < 8; ++k) std::swap(w[c][k], w[piv][k]);
    double inv = 1.0 / w[c][c];
    for (int k = 0; k < 8; ++k) w[c][k] *= inv;
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      double f = w[r][c];
      if (f == 0) continue;
      for (int k = 0; k < 8; ++k) w[r][k] -= f * w[c][k];
    }
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) (*out)(r, c) = w[r][c + 4];
  return true;
}

}  // namespace isct

#endif
