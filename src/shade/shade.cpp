/// \file shade.cpp
#include "shade/shade.h"

namespace isc {

namespace {
/// x^n; integer exponents (the common case) by repeated squaring, which is
/// several times cheaper than std::pow.
float specularPower(float x, float n) noexcept {
  const int k = int(n);
  if (float(k) != n) return std::pow(x, n);
  float r = 1.0f;
  for (int e = k; e; e >>= 1, x *= x)
    if (e & 1) r *= x;
  return r;
}
}  // namespace

glm::vec3 shadeHeadlight(const glm::vec3& gradWorld, const glm::vec3& toEye,
                         const glm::vec3& color, const Material& m) noexcept {
  const float len = glm::length(gradWorld);
  float nd = 1.0f;  // zero gradient: treat the surface as facing the eye
  if (len > 1e-30f && std::isfinite(len))
    nd = std::fabs(glm::dot(gradWorld, toEye)) / len;  // two-sided
  nd = nd <= 1.0f ? nd : 1.0f;  // and NaN (a toEye of 0) to 1
  const float spec = m.specular * specularPower(nd, m.shininess);
  return glm::min(color * (m.ambient + m.diffuse * nd) + glm::vec3(spec),
                  glm::vec3(1.0f));
}

glm::vec4 compositeOver(const glm::vec4& f, const glm::vec4& b) noexcept {
  const float a = f.a + b.a * (1.0f - f.a);
  if (a <= 0.0f) return glm::vec4(0.0f);
  const glm::vec3 rgb =
      (glm::vec3(f) * f.a + glm::vec3(b) * b.a * (1.0f - f.a)) / a;
  return glm::vec4(rgb, a);
}

}  // namespace isc
