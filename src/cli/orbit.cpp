#include "orbit.h"

#include <algorithm>
#include <cmath>

namespace iscli {
namespace {

constexpr double kPi = 3.14159265358979323846;
double radians(double deg) { return deg * kPi / 180.0; }

}  // namespace

void WorldBox::center(double c[3]) const {
  for (int a = 0; a < 3; ++a) c[a] = 0.5 * (lo[a] + hi[a]);
}

double WorldBox::radius() const {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    double e = hi[a] - lo[a];
    d2 += e * e;
  }
  double r = 0.5 * std::sqrt(d2);
  if (!(r > 0)) r = 0.5;  // a single voxel: show a unit neighbourhood
  return r;
}

CameraSetup orbit_camera(const WorldBox &box, double azimuth_deg, double elevation_deg,
                         double fovy_deg, double aspect, bool ortho) {
  CameraSetup s;
  s.ortho = ortho;
  s.fovy_deg = fovy_deg;
  box.center(s.center);
  const double r = box.radius();
  const double az = radians(azimuth_deg), el = radians(elevation_deg);
  // Unit offset from the centre to the eye; up is its derivative with
  // respect to elevation, so it is never parallel to the view direction.
  const double dir[3] = {std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el)};
  const double up[3] = {-std::sin(el) * std::sin(az), std::sin(el) * std::cos(az), std::cos(el)};
  double dist;
  if (ortho) {
    dist = 3.0 * r;
  } else {
    // The sphere fits a cone of half-angle t at distance r / sin(t); the
    // narrower of the vertical and horizontal half-angles decides.
    double half_v = 0.5 * radians(fovy_deg);
    double half_h = std::atan(std::tan(half_v) * aspect);
    dist = r / std::sin(std::min(half_v, half_h));
  }
  for (int a = 0; a < 3; ++a) {
    s.eye[a] = s.center[a] + dist * dir[a];
    s.up[a] = up[a];
  }
  fit_clip_to_box(s, box, aspect);
  return s;
}

void fit_clip_to_box(CameraSetup &s, const WorldBox &box, double aspect) {
  double c[3];
  box.center(c);
  const double r = box.radius();
  double f[3], len = 0;
  for (int a = 0; a < 3; ++a) {
    f[a] = s.center[a] - s.eye[a];
    len += f[a] * f[a];
  }
  len = std::sqrt(len);
  double along = 0;  // eye-space depth of the sphere centre
  if (len > 0)
    for (int a = 0; a < 3; ++a) along += (c[a] - s.eye[a]) * f[a] / len;
  const double margin = 0.01 * r;
  s.z_far = std::max(along + r + margin, r);
  if (s.ortho) {
    s.z_near = along - r - margin;
    if (!(s.z_near < s.z_far)) s.z_near = s.z_far - 2 * r;
    s.half_height = r / std::min(1.0, aspect);
  } else {
    s.z_near = along - r - margin;
    // The eye inside (or right at) the sphere: keep a usable depth range.
    if (s.z_near < s.z_far * 1e-4) s.z_near = s.z_far * 1e-4;
  }
}

isc_status make_camera(const CameraSetup &s, double aspect, isc_camera *camera) {
  if (s.ortho)
    return isc_camera_ortho(camera, s.eye, s.center, s.up, s.half_height, aspect, s.z_near,
                            s.z_far);
  return isc_camera_look_at(camera, s.eye, s.center, s.up, s.fovy_deg, aspect, s.z_near,
                            s.z_far);
}

}  // namespace iscli
