/// \file spans.h
/// \brief Which pixels' rays may meet a box: the frame's culling by rows.
#pragma once

#include <glm/glm.hpp>

namespace isc {

/// Per window row, the pixels whose rays may meet the index-space box
/// [lo, hi]: the box projects to the convex hull of its 8 projected
/// corners, so a row's pixels are those whose centres, widened by 1.5
/// pixels against rounding, meet that hull. Every pixel when a corner lies
/// at or behind the eye.
///
/// inner (optional): per row, pixels whose rays surely meet the box, those
/// whose centres lie 1.5 pixels inside the hull; none unless the whole box
/// lies between the near and far planes (else a ray may meet it only
/// beyond them, where its ray is not set up).
///
/// spans and inner hold 2 h ints: row y covers pixels [s[2y], s[2y+1]).
void screenSpans(const glm::dmat4& indexToClip, const glm::dvec3& lo, const glm::dvec3& hi,
                 int w, int h, int* spans, int* inner = nullptr);

}  // namespace isc
