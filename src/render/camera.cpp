/// \file camera.cpp
#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "common/error.h"
#include "common/scaled_vec.h"

namespace isc {

namespace {

glm::dmat4 lookAt(const double e[3], const double c[3], const double u[3]) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(e[i]) || !std::isfinite(c[i]) || !std::isfinite(u[i]))
      fail(ISC_ERROR_INVALID_ARGUMENT, "eye, center and up must be finite");
  const glm::dvec3 eye(e[0], e[1], e[2]), center(c[0], c[1], c[2]);
  const glm::dvec3 up(u[0], u[1], u[2]);
  const glm::dvec3 fwd = center - eye;
  if (!(fwd != glm::dvec3(0.0))) fail(ISC_ERROR_INVALID_ARGUMENT, "eye equals center");
  const glm::dvec3 f = unitOf(fwd);  // fwd may overflow (eye -1e308, center 1e308): store() refuses
  if (!(up != glm::dvec3(0.0))) fail(ISC_ERROR_INVALID_ARGUMENT, "up is a zero vector");
  glm::dvec3 s = glm::cross(f, unitOf(up));
  const double sLen = glm::length(s);
  if (!(sLen > 1e-9))
    fail(ISC_ERROR_INVALID_ARGUMENT, "up is parallel to the view direction");
  s /= sLen;
  const glm::dvec3 uu = glm::cross(s, f);
  glm::dmat4 m(1.0);
  m[0][0] = s.x;  m[1][0] = s.y;  m[2][0] = s.z;
  m[0][1] = uu.x; m[1][1] = uu.y; m[2][1] = uu.z;
  m[0][2] = -f.x; m[1][2] = -f.y; m[2][2] = -f.z;
  m[3][0] = -glm::dot(s, eye);
  m[3][1] = -glm::dot(uu, eye);
  m[3][2] = glm::dot(f, eye);
  return m;
}

void store(isc_camera& cam, const glm::dmat4& view, const glm::dmat4& proj) {
  // Finite inputs can still overflow (eye at 1e300, near*far past 1e308,
  // a half height of 1e-320): refuse rather than hand back inf or NaN.
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(view[c][r]) || !std::isfinite(proj[c][r]))
        fail(ISC_ERROR_INVALID_ARGUMENT,
             "the camera's matrices overflow (eye, center, near/far or size "
             "too large or too small)");
  // Or underflow: a half width of 1e310 (half height times aspect) scales x
  // by 0, and every point then lies on one line of the image.
  if (proj[0][0] == 0.0 || proj[1][1] == 0.0)
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "the camera's projection scales x or y by 0 (aspect or size too large)");
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) {
      cam.view[c * 4 + r] = view[c][r];
      cam.projection[c * 4 + r] = proj[c][r];
    }
}

}  // namespace

void lookAtPerspective(isc_camera& camera, const double eye[3],
                       const double center[3], const double up[3],
                       double fovy, double aspect, double zNear, double zFar) {
  if (!(fovy > 0.0 && fovy < 180.0))
    fail(ISC_ERROR_INVALID_ARGUMENT, "fovy = %g must be in (0, 180)", fovy);
  if (!(aspect > 0.0) || !std::isfinite(aspect))
    fail(ISC_ERROR_INVALID_ARGUMENT, "aspect = %g must be finite and > 0",
         aspect);
  if (!(zNear > 0.0 && zNear < zFar) || !std::isfinite(zFar))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "near/far = %g/%g: need 0 < near < far, finite", zNear, zFar);
  const glm::dmat4 view = lookAt(eye, center, up);
  const double f = 1.0 / std::tan(fovy * M_PI / 360.0);
  glm::dmat4 p(0.0);
  p[0][0] = f / aspect;
  p[1][1] = f;
  p[2][2] = (zFar + zNear) / (zNear - zFar);
  p[2][3] = -1.0;
  p[3][2] = 2.0 * zFar * zNear / (zNear - zFar);
  store(camera, view, p);
}

void lookAtOrtho(isc_camera& camera, const double eye[3],
                 const double center[3], const double up[3], double halfHeight,
                 double aspect, double zNear, double zFar) {
  if (!(halfHeight > 0.0) || !std::isfinite(halfHeight))
    fail(ISC_ERROR_INVALID_ARGUMENT, "half_height = %g must be finite and > 0",
         halfHeight);
  if (!(aspect > 0.0) || !std::isfinite(aspect))
    fail(ISC_ERROR_INVALID_ARGUMENT, "aspect = %g must be finite and > 0",
         aspect);
  if (!std::isfinite(zNear) || !std::isfinite(zFar) || !(zNear < zFar) ||
      !std::isfinite(zFar - zNear))
    fail(ISC_ERROR_INVALID_ARGUMENT,
         "near/far = %g/%g: need near < far, finite (and far - near finite)",
         zNear, zFar);
  const glm::dmat4 view = lookAt(eye, center, up);
  const double hw = halfHeight * aspect;
  glm::dmat4 p(1.0);
  p[0][0] = 1.0 / hw;
  p[1][1] = 1.0 / halfHeight;
  p[2][2] = -2.0 / (zFar - zNear);
  p[3][2] = -(zFar + zNear) / (zFar - zNear);
  store(camera, view, p);
}

}  // namespace isc
