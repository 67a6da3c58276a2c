/// \file shade.h
/// \brief Gradients, two-sided Blinn-Phong with a headlight, and
/// front-to-back compositing over the background (straight alpha).
#pragma once

#include <cmath>

#include <glm/glm.hpp>

#include "trace/traverse.h"

namespace isc {

struct Material {
  float ambient = 0.15f;
  float diffuse = 0.75f;
  float specular = 0.25f;
  float shininess = 32.0f;
};

/// Index-space gradient by central differences of the trilinear field
/// (one voxel apart; one-sided at the border through clamping), from the
/// sampler's centralDifferences (the field at p + e_a minus at p - e_a).
template <class Smp>
inline glm::vec3 gradientAt(const Smp& S, float x, float y,
                            float z) noexcept {
  const auto d = S.centralDifferences(x, y, z);
  return 0.5f * glm::vec3(d[0], d[1], d[2]);
}

/// Shaded colour of a surface point. gradWorld need not be normalized; a
/// zero or non-finite gradient falls back to facing the viewer. toEye is a
/// unit vector; with a headlight the light comes from the eye as well, so
/// the half vector is toEye itself.
glm::vec3 shadeHeadlight(const glm::vec3& gradWorld, const glm::vec3& toEye,
                         const glm::vec3& color, const Material& m) noexcept;

/// Straight-alpha "surface over background".
glm::vec4 compositeOver(const glm::vec4& front, const glm::vec4& back) noexcept;

/// Float in [0,1] to a byte, rounding to nearest; NaN to 0 (converting
/// a NaN is undefined behaviour).
inline unsigned char toByte(float v) noexcept {
  v = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
  return static_cast<unsigned char>(v * 255.0f + 0.5f);
}

}  // namespace isc
