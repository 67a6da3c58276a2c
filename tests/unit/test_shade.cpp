/// \file test_shade.cpp
/// \brief Shading never produces NaN, is two-sided, and compositing keeps
/// straight alpha.
#include <gtest/gtest.h>

#include <cmath>

#include "shade/shade.h"

namespace isc {
namespace {

TEST(Shade, ZeroAndNonFiniteGradientsFaceTheViewer) {
  const Material m;
  const glm::vec3 toEye(0.0f, 0.0f, 1.0f), c(0.5f, 0.6f, 0.7f);
  const glm::vec3 facing = shadeHeadlight(glm::vec3(0, 0, 1), toEye, c, m);
  for (const glm::vec3& g :
       {glm::vec3(0.0f), glm::vec3(NAN, 0, 0), glm::vec3(INFINITY, 0, 0)}) {
    const glm::vec3 s = shadeHeadlight(g, toEye, c, m);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(std::isfinite(s[i]));
      EXPECT_FLOAT_EQ(s[i], facing[i]);
    }
  }
}

TEST(Shade, TwoSidedAndDimmerAtGrazingAngles) {
  const Material m;
  const glm::vec3 toEye(0.0f, 0.0f, 1.0f), c(1.0f);
  const glm::vec3 front = shadeHeadlight(glm::vec3(0, 0, 2), toEye, c, m);
  const glm::vec3 back = shadeHeadlight(glm::vec3(0, 0, -3), toEye, c, m);
  EXPECT_FLOAT_EQ(front.r, back.r);
  const glm::vec3 grazing = shadeHeadlight(glm::vec3(1, 0, 0.1f), toEye, c, m);
  EXPECT_LT(grazing.r, front.r);
  EXPECT_GE(grazing.r, m.ambient * 0.999f);
  EXPECT_LE(front.r, 1.0f);
}

TEST(Shade, SpecularPowerMatchesPow) {
  Material m;
  m.ambient = 0.0f;
  m.diffuse = 0.0f;
  m.specular = 1.0f;
  const glm::vec3 toEye(0.0f, 0.0f, 1.0f), c(0.0f);
  const glm::vec3 g(0.0f, 0.6f, 0.8f);  // n.v = 0.8
  for (float n : {1.0f, 7.0f, 32.0f, 100.0f, 2.5f}) {
    m.shininess = n;
    EXPECT_NEAR(shadeHeadlight(g, toEye, c, m).r, std::pow(0.8f, n), 1e-6f) << n;
  }
}

TEST(Shade, CompositeOverKeepsStraightAlpha) {
  const glm::vec4 f(1.0f, 0.0f, 0.0f, 0.25f), b(0.0f, 0.0f, 1.0f, 1.0f);
  const glm::vec4 o = compositeOver(f, b);
  EXPECT_FLOAT_EQ(o.a, 1.0f);
  EXPECT_FLOAT_EQ(o.r, 0.25f);
  EXPECT_FLOAT_EQ(o.b, 0.75f);
  const glm::vec4 clear = compositeOver(f, glm::vec4(0.0f));
  EXPECT_FLOAT_EQ(clear.a, 0.25f);
  EXPECT_FLOAT_EQ(clear.r, 1.0f);  // straight, not premultiplied
  EXPECT_EQ(compositeOver(glm::vec4(0.0f), glm::vec4(0.0f)), glm::vec4(0.0f));
  EXPECT_EQ(toByte(-1.0f), 0);
  EXPECT_EQ(toByte(2.0f), 255);
  EXPECT_EQ(toByte(0.5f), 128);
}

}  // namespace
}  // namespace isc
