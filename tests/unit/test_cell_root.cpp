/// \file test_cell_root.cpp
/// \brief The per-cell cubic equals the trilinear interpolant along the ray,
/// and the first root matches a dense scan, two roots in a cell included.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "trace/cell_root.h"

namespace isc {
namespace {

double trilinear(const double c[8], double x, double y, double z) {
  double v = 0.0;
  for (int n = 0; n < 8; ++n) {
    const double wx = (n & 1) ? x : 1.0 - x;
    const double wy = (n & 2) ? y : 1.0 - y;
    const double wz = (n & 4) ? z : 1.0 - z;
    v += c[n] * wx * wy * wz;
  }
  return v;
}

/// First sign change of trilinear - iso on a dense grid, then bisection.
bool denseFirstRoot(const double c[8], double iso, const double u0[3],
                    const double du[3], double T, double& t) {
  auto g = [&](double s) {
    return trilinear(c, u0[0] + s * du[0], u0[1] + s * du[1],
                     u0[2] + s * du[2]) - iso;
  };
  const int n = 4096;
  double prev = g(0.0);
  if (prev == 0.0) return t = 0.0, true;
  for (int i = 1; i <= n; ++i) {
    double lo = T * (i - 1) / n, hi = T * i / n;
    const double cur = g(hi);
    if ((cur < 0.0) != (prev < 0.0) || cur == 0.0) {
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        if ((g(mid) < 0.0) == (prev < 0.0)) lo = mid; else hi = mid;
      }
      t = 0.5 * (lo + hi);
      return true;
    }
    prev = cur;
  }
  return false;
}

TEST(CellRoot, CubicMatchesTrilinear) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0), v(-100.0, 100.0);
  for (int trial = 0; trial < 500; ++trial) {
    double c[8], u0[3] = {u(rng), u(rng), u(rng)}, du[3], k[4];
    for (double& x : c) x = v(rng);
    for (double& x : du) x = u(rng) - 0.5;
    cellCubic(c, u0, du, k);
    for (double t : {0.0, 0.3, 0.7, 1.0}) {
      const double want = trilinear(c, u0[0] + t * du[0], u0[1] + t * du[1],
                                    u0[2] + t * du[2]);
      const double got = ((k[3] * t + k[2]) * t + k[1]) * t + k[0];
      ASSERT_NEAR(got, want, 1e-9 * (1.0 + std::fabs(want)));
    }
  }
}

TEST(CellRoot, FirstRootMatchesDenseScan) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.0, 1.0), v(-1.0, 1.0);
  int roots = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    double c[8], u0[3] = {u(rng), u(rng), u(rng)}, du[3];
    for (double& x : c) x = v(rng);
    for (double& x : du) x = u(rng) - 0.5;
    if (trial % 5 == 0) du[trial % 3] = 0.0;  // zero direction components
    const double T = 1.0;
    double want = 0.0, got = 0.0;
    const bool w = denseFirstRoot(c, 0.0, u0, du, T, want);
    const bool g = cellFirstRoot(c, 0.0, u0, du, T, got);
    // Only tangential double roots (no sign change on the dense grid) may
    // differ; none occur with random corners.
    ASSERT_EQ(w, g) << "trial " << trial;
    if (w) {
      ++roots;
      ASSERT_NEAR(got, want, 1e-6) << "trial " << trial;
    }
  }
  EXPECT_GT(roots, 500);
}

TEST(CellRoot, SaddleWithTwoCrossingsFindsTheFirst) {
  // f = (x - 0.5)(y - 0.5) * 4 + 0.5 ... built from corners: a saddle whose
  // zero set is crossed twice by a diagonal ray inside one cell.
  const double c[8] = {1, -1, -1, 1, 1, -1, -1, 1};  // f = (1-2x)(1-2y)
  const double u0[3] = {0.0, 0.1, 0.5}, du[3] = {1.0, 0.8, 0.0};
  double t;
  // Roots at x = 0.5 (t = 0.5) and y = 0.5 (t = 0.5) coincide here: f =
  // 0.8 (1 - 2t)^2 only touches 0 and stays inside, so nothing is crossed.
  EXPECT_FALSE(cellFirstRoot(c, 0.0, u0, du, 1.0, t));
  // Shift y.
  const double u1[3] = {0.0, 0.2, 0.5}, d1[3] = {1.0, 0.2, 0.0};
  ASSERT_TRUE(cellFirstRoot(c, 0.0, u1, d1, 1.0, t));
  EXPECT_NEAR(t, 0.5, 1e-9);  // x reaches 0.5 first; y never does
  // Crossing two nodal lines: iso slightly positive gives two roots near
  // the lines' crossing; the first must be returned.
  const double u2[3] = {0.2, 0.2, 0.5}, d2[3] = {0.6, 0.6, 0.0};
  ASSERT_TRUE(cellFirstRoot(c, 0.05, u2, d2, 1.0, t));
  double want;
  ASSERT_TRUE(denseFirstRoot(c, 0.05, u2, d2, 1.0, want));
  EXPECT_NEAR(t, want, 1e-7);
  EXPECT_LT(t, 0.5);
}

// A crossing is a change of the ray's state (field >= iso is inside):
// touching the isovalue from either side, or a plateau at it, is not one.
TEST(CellRoot, TouchingTheIsovalueIsNotACrossing) {
  double t;
  // Corners 1 at z = 0 and -1 at z = 1: f = 1 - 2z crosses at z = 0.5.
  const double lin[8] = {1, 1, 1, 1, -1, -1, -1, -1};
  const double u0[3] = {0.5, 0.5, 0.0}, du[3] = {0.0, 0.0, 1.0};
  ASSERT_TRUE(cellFirstRoot(lin, 0.0, u0, du, 1.0, /*inside=*/true, t));
  EXPECT_NEAR(t, 0.5, 1e-12);
  EXPECT_FALSE(cellFirstRoot(lin, 0.0, u0, du, 0.4, /*inside=*/true, t));
  // A plateau at the isovalue: every corner equals it. Inside rays (>=)
  // never leave; outside rays enter at once.
  const double flat[8] = {2, 2, 2, 2, 2, 2, 2, 2};
  EXPECT_FALSE(cellFirstRoot(flat, 2.0, u0, du, 1.0, /*inside=*/true, t));
  ASSERT_TRUE(cellFirstRoot(flat, 2.0, u0, du, 1.0, /*inside=*/false, t));
  EXPECT_EQ(t, 0.0);
  // Reaching the isovalue from above at the cell's far end and going no
  // further: f = 1 - z on [0, 1] ends at 0, still inside.
  const double down[8] = {1, 1, 1, 1, 0, 0, 0, 0};
  EXPECT_FALSE(cellFirstRoot(down, 0.0, u0, du, 1.0, /*inside=*/true, t));
  // From below it enters the solid at the end: f = z - 1 reaches 0 at 1.
  const double up[8] = {-1, -1, -1, -1, 0, 0, 0, 0};
  ASSERT_TRUE(cellFirstRoot(up, 0.0, u0, du, 1.0, /*inside=*/false, t));
  EXPECT_EQ(t, 1.0);
}

TEST(CellRoot, NoRootWhenTheFieldStaysAway) {
  const double c[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  const double u0[3] = {0.5, 0.5, 0.0}, du[3] = {0.0, 0.0, 1.0};
  double t;
  EXPECT_FALSE(cellFirstRoot(c, 0.5, u0, du, 1.0, t));
  EXPECT_TRUE(cellFirstRoot(c, 4.5, u0, du, 1.0, t));  // f = 2.5 + 4 z
  EXPECT_NEAR(t, 0.5, 1e-12);
}

}  // namespace
}  // namespace isc
