/// \file camera.h
/// \brief gluLookAt / gluPerspective / glOrtho equivalents for the C helpers.
#pragma once

#include "isocast.h"

namespace isc {

/// Validates the inputs (throws isc::Error) and fills camera.
void lookAtPerspective(isc_camera& camera, const double eye[3],
                       const double center[3], const double up[3],
                       double fovyDegrees, double aspect, double zNear,
                       double zFar);
void lookAtOrtho(isc_camera& camera, const double eye[3],
                 const double center[3], const double up[3], double halfHeight,
                 double aspect, double zNear, double zFar);

}  // namespace isc
