/// \file scaled_vec.h
/// \brief Lengths and directions of double vectors whose squares would over-
/// or underflow (world coordinates reach 1e300, directions in index space of
/// tiny spacings 1e100): each is divided by its largest component first.
/// Likewise inverses of matrices whose determinant would.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace isc {

inline double largestMagnitude(const glm::dvec3& v) noexcept {
  return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)});
}

/// v's direction; 0 for a zero (or NaN) vector.
inline glm::dvec3 unitOf(const glm::dvec3& v) noexcept {
  const double big = largestMagnitude(v);
  if (!(big > 0.0)) return glm::dvec3(0.0);
  const glm::dvec3 w = v / big;
  return w / glm::length(w);
}

/// |v|; as glm has it for a zero or non-finite v.
inline double scaledLength(const glm::dvec3& v) noexcept {
  const double big = largestMagnitude(v);
  return big > 0.0 && std::isfinite(big) ? big * glm::length(v / big) : glm::length(v);
}

/// The power of two by which m is divided in unitScaled(m) (0 for a zero
/// or non-finite m).
inline int unitScaleExponent(const glm::dmat4& m) noexcept {
  double big = 0.0;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) big = std::max(big, std::fabs(m[c][r]));
  int exponent = 0;
  if (big > 0.0 && std::isfinite(big)) std::frexp(big, &exponent);
  return exponent;
}

/// m scaled by a power of two to a largest entry in [0.5, 1): for a
/// homogeneous matrix the same projective map, with every ratio of its
/// results the same to the bit while they stay normal, also in float
/// (an index-to-clip matrix at spacings of 1e-80 has entries near 1e-80,
/// 0 in float).
inline glm::dmat4 unitScaled(const glm::dmat4& m) noexcept {
  const int exponent = unitScaleExponent(m);
  glm::dmat4 s;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) s[c][r] = std::ldexp(m[c][r], -exponent);
  return s;
}

/// inverse(m): glm's where m's determinant is a normal double and the
/// inverse finite; else computed from unitScaled(m) and scaled back, which
/// is right where only the determinant leaves double's range (near 1e-315
/// for an index-to-clip matrix at spacings of 1e-80, where glm's inverse
/// is inf or NaN). Scaling first would not do for every matrix: it turns
/// entries far below the largest (1e-300 beside 1e300) subnormal or 0, so
/// where that result is not finite glm's is returned.
inline glm::dmat4 inverseScaled(const glm::dmat4& m) noexcept {
  auto finite = [](const glm::dmat4& a) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(a[c][r])) return false;
    return true;
  };
  const glm::dmat4 plain = glm::inverse(m);
  if (std::isnormal(glm::determinant(m)) && finite(plain)) return plain;
  const int exponent = unitScaleExponent(m);
  glm::dmat4 inv = glm::inverse(unitScaled(m));
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) inv[c][r] = std::ldexp(inv[c][r], -exponent);
  return finite(inv) ? inv : plain;
}

}  // namespace isc
