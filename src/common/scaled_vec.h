/// \file scaled_vec.h
/// \brief Lengths and directions of double vectors whose squares would over-
/// or underflow (world coordinates reach 1e300, directions in index space of
/// tiny spacings 1e100): each is divided by its largest component first.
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

}  // namespace isc
