/// \file test_scaled_vec.cpp
/// \brief inverseScaled and unitScaled (common/scaled_vec.h): glm's inverse
/// bit for bit where that works, a finite inverse where only the
/// determinant leaves double's range, and the same projective map.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <glm/glm.hpp>

#include "common/scaled_vec.h"

namespace isc {
namespace {

bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

// A perspective index-to-clip matrix, times s on its first three columns
// and s on the translation (the volume and camera scaled together).
glm::dmat4 perspectiveIndexToClip(double s) {
  glm::dmat4 m(0.0);
  m[0] = glm::dvec4(1.7 * s, 0.2 * s, 0.3 * s, 0.3 * s);
  m[1] = glm::dvec4(-0.1 * s, 1.6 * s, 0.5 * s, 0.5 * s);
  m[2] = glm::dvec4(0.4 * s, -0.3 * s, 0.8 * s, 0.8 * s);
  m[3] = glm::dvec4(-30 * s, -25 * s, 90 * s, 100 * s);
  return m;
}

TEST(ScaledVec, InverseIsGlmsWhereThatWorks) {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20000; ++i) {
    glm::dmat4 m;
    const int base = int(g() % 400) - 200;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = std::ldexp(u(g), base + int(g() % 120) - 60);
    const glm::dmat4 want = glm::inverse(m);
    if (!std::isnormal(glm::determinant(m)) || !finite(want)) continue;
    const glm::dmat4 got = inverseScaled(m);
    ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << "matrix " << i;
  }
  // Entries 600 orders apart: scaling first would make the small one 0.
  glm::dmat4 d(1.0);
  d[0][0] = 1e300;
  d[1][1] = 1e-300;
  const glm::dmat4 inv = inverseScaled(d);
  EXPECT_EQ(inv[0][0], 1e-300);
  EXPECT_EQ(inv[1][1], 1e300);
}

TEST(ScaledVec, InverseOfAMatrixWhoseDeterminantUnderflows) {
  // At spacings of 1e-80 the determinant is near 1e-320: glm's inverse is
  // inf or NaN; this one is the unit matrix's inverse divided by 1e-80.
  const glm::dmat4 unit = perspectiveIndexToClip(1.0), tiny = perspectiveIndexToClip(1e-80);
  ASSERT_FALSE(std::isnormal(glm::determinant(tiny)));
  EXPECT_FALSE(finite(glm::inverse(tiny)));
  const glm::dmat4 inv = inverseScaled(tiny), want = glm::inverse(unit);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(inv[c][r] * 1e-80, want[c][r], 1e-12 * (1 + std::fabs(want[c][r])));
  // And at 1e80 (a determinant past 1e308).
  const glm::dmat4 big = inverseScaled(perspectiveIndexToClip(1e80));
  ASSERT_TRUE(finite(big));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(big[c][r] * 1e80, want[c][r], 1e-12 * (1 + std::fabs(want[c][r])));
}

TEST(ScaledVec, UnitScaledIsTheSameProjectiveMap) {
  const glm::dmat4 m = perspectiveIndexToClip(1e-80), s = unitScaled(m);
  double big = 0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) big = std::max(big, std::fabs(s[c][r]));
  EXPECT_GE(big, 0.5);
  EXPECT_LT(big, 1.0);
  // Its float copy keeps every ratio a float copy of the unit matrix has.
  const glm::mat4 f(s), fu(unitScaled(perspectiveIndexToClip(1.0)));
  const glm::vec4 p(3.0f, 40.0f, 7.5f, 1.0f);
  const glm::vec4 a = f * p, b = fu * p;
  EXPECT_NEAR(a.x / a.w, b.x / b.w, 1e-6);
  EXPECT_NEAR(a.z / a.w, b.z / b.w, 1e-6);
  EXPECT_EQ(glm::mat4(m)[0][0], 0.0f) << "the float copy of m itself underflows";
}

}  // namespace
}  // namespace isc
