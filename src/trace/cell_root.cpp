/// \file cell_root.cpp
/// \brief Cubic construction and robust first-root search (see cell_root.h).
#include "trace/cell_root.h"

#include <cmath>

namespace isc {

void cellCubic(const double c[8], const double u0[3], const double du[3],
               double k[4]) noexcept {
  // The trilinear interpolant is sum c_ijk U_i(u) V_j(v) W_k(w) with
  // U_0 = 1-u, U_1 = u; each factor is linear in t, so reduce x, then y,
  // then z, multiplying polynomials: linear -> quadratic -> cubic.
  const double a0 = 1.0 - u0[0], a1 = -du[0];  // U_0(t) = a0 + a1 t
  const double b0 = u0[0], b1 = du[0];         // U_1(t)
  double lin[4][2];                            // L_jk(t), jk = j + 2k
  for (int jk = 0; jk < 4; ++jk) {
    const double c0 = c[2 * jk], c1 = c[2 * jk + 1];
    lin[jk][0] = c0 * a0 + c1 * b0;
    lin[jk][1] = c0 * a1 + c1 * b1;
  }
  const double v0 = 1.0 - u0[1], v1 = -du[1], w0 = u0[1], w1 = du[1];
  double quad[2][3];  // Q_k(t) = L_0k V_0 + L_1k V_1
  for (int kk = 0; kk < 2; ++kk) {
    const double* p = lin[2 * kk];
    const double* q = lin[2 * kk + 1];
    quad[kk][0] = p[0] * v0 + q[0] * w0;
    quad[kk][1] = p[0] * v1 + p[1] * v0 + q[0] * w1 + q[1] * w0;
    quad[kk][2] = p[1] * v1 + q[1] * w1;
  }
  const double z0 = 1.0 - u0[2], z1 = -du[2], y0 = u0[2], y1 = du[2];
  const double* p = quad[0];
  const double* q = quad[1];
  k[0] = p[0] * z0 + q[0] * y0;
  k[1] = p[0] * z1 + p[1] * z0 + q[0] * y1 + q[1] * y0;
  k[2] = p[1] * z1 + p[2] * z0 + q[1] * y1 + q[2] * y0;
  k[3] = p[2] * z1 + q[2] * y1;
}

namespace {

inline double eval(const double k[4], double t) noexcept {
  return ((k[3] * t + k[2]) * t + k[1]) * t + k[0];
}

/// Root of a function monotone on [lo, hi] with g(lo), g(hi) of opposite
/// signs: Illinois false position, falling back to bisection.
double refineRoot(const double k[4], double lo, double hi, double glo,
                  double ghi) noexcept {
  int side = 0;
  for (int it = 0; it < 60 && hi - lo > 1e-12 * (1.0 + hi); ++it) {
    double t = (lo * ghi - hi * glo) / (ghi - glo);
    if (!(t > lo && t < hi)) t = 0.5 * (lo + hi);
    const double g = eval(k, t);
    if (g == 0.0) return t;
    if ((g < 0.0) == (glo < 0.0)) {
      lo = t;
      glo = g;
      if (side == -1) ghi *= 0.5;
      side = -1;
    } else {
      hi = t;
      ghi = g;
      if (side == 1) glo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

bool cellFirstRoot(const double c[8], double iso, const double u0[3],
                   const double du[3], double T, bool inside,
                   double& t) noexcept {
  double k[4];
  cellCubic(c, u0, du, k);
  k[0] -= iso;
  // Split points: roots of 3 k3 t^2 + 2 k2 t + k1 inside (0, T).
  double split[4];
  int n = 0;
  split[n++] = 0.0;
  const double qa = 3.0 * k[3], qb = 2.0 * k[2], qc = k[1];
  double r[2];
  int nr = 0;
  if (std::fabs(qa) > 1e-300) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      // Numerically stable pair of roots.
      const double s = std::sqrt(disc);
      const double qq = -0.5 * (qb + (qb >= 0.0 ? s : -s));
      if (qq != 0.0) {
        r[nr++] = qq / qa;
        r[nr++] = qc / qq;
      } else {
        r[nr++] = 0.0;
      }
    }
  } else if (std::fabs(qb) > 1e-300) {
    r[nr++] = -qc / qb;
  }
  if (nr == 2 && r[0] > r[1]) {
    const double tmp = r[0];
    r[0] = r[1];
    r[1] = tmp;
  }
  for (int i = 0; i < nr; ++i)
    if (r[i] > 0.0 && r[i] < T) split[n++] = r[i];
  split[n++] = T;

  // The state is "inside" where g >= 0; the answer is the first t where it
  // differs from `inside`. The cubic is monotone between split points, so
  // the state changes at most once in each piece: where g passes zero.
  // A NaN (a cell with NaN corners) locates nothing: such cells are
  // passed over, in every method alike.
  auto flips = [&](double g) { return g == g && (g >= 0.0) != inside; };
  double ga = eval(k, split[0]);
  if (flips(ga)) {
    t = split[0];
    return true;
  }
  for (int i = 1; i < n; ++i) {
    const double gb = eval(k, split[i]);
    if (flips(gb)) {
      // Entering (g reaches 0 from below): the zero itself; leaving (g
      // drops below 0): the zero it leaves from, or the piece's start if g
      // was exactly 0 there.
      if (ga == 0.0)
        t = split[i - 1];
      else if (gb == 0.0)
        t = split[i];
      else
        t = refineRoot(k, split[i - 1], split[i], ga, gb);
      return true;
    }
    ga = gb;
  }
  return false;
}

bool cellFirstRoot(const double c[8], double iso, const double u0[3],
                   const double du[3], double T, double& t) noexcept {
  double k[4];
  cellCubic(c, u0, du, k);
  return cellFirstRoot(c, iso, u0, du, T, k[0] - iso >= 0.0, t);
}

}  // namespace isc
