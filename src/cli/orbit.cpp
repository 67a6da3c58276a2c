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

void rotate_about_axis(double v[3], const double axis[3], double deg) {
  double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(len > 0)) return;
  const double k[3] = {axis[0] / len, axis[1] / len, axis[2] / len};
  const double c = std::cos(radians(deg)), s = std::sin(radians(deg));
  const double kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
  const double cross[3] = {k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2],
                           k[0] * v[1] - k[1] * v[0]};
  for (int a = 0; a < 3; ++a) v[a] = v[a] * c + cross[a] * s + k[a] * kv * (1 - c);
}

void orbit_about_axis(CameraSetup &s, const double axis[3], double deg) {
  double off[3];
  for (int a = 0; a < 3; ++a) off[a] = s.eye[a] - s.center[a];
  rotate_about_axis(off, axis, deg);
  rotate_about_axis(s.up, axis, deg);
  for (int a = 0; a < 3; ++a) s.eye[a] = s.center[a] + off[a];
}

void rotate_view_xy(CameraSetup &s, double deg) {
  // Camera axes: back = eye - center, right = up x back, true up = back x right.
  double back[3], right[3], up[3];
  for (int a = 0; a < 3; ++a) back[a] = s.eye[a] - s.center[a];
  right[0] = s.up[1] * back[2] - s.up[2] * back[1];
  right[1] = s.up[2] * back[0] - s.up[0] * back[2];
  right[2] = s.up[0] * back[1] - s.up[1] * back[0];
  up[0] = back[1] * right[2] - back[2] * right[1];
  up[1] = back[2] * right[0] - back[0] * right[2];
  up[2] = back[0] * right[1] - back[1] * right[0];
  for (int a = 0; a < 3; ++a) s.up[a] = up[a];
  orbit_about_axis(s, up, deg);  // about the screen's y axis
  // The right axis after the first turn.
  rotate_about_axis(right, up, deg);
  orbit_about_axis(s, right, deg);  // about the screen's x axis
  double n = std::sqrt(s.up[0] * s.up[0] + s.up[1] * s.up[1] + s.up[2] * s.up[2]);
  if (n > 0)
    for (int a = 0; a < 3; ++a) s.up[a] /= n;
}

double rotate_view_xy_angle(double deg) {
  // trace(Rx(a) Ry(a)) = 2 cos a + cos^2 a = 1 + 2 cos(theta).
  const double c = std::cos(radians(deg));
  double ct = (2 * c + c * c - 1) / 2;
  ct = std::max(-1.0, std::min(1.0, ct));
  return std::acos(ct) * 180.0 / kPi;
}

isc_status make_camera(const CameraSetup &s, double aspect, isc_camera *camera) {
  if (s.ortho)
    return isc_camera_ortho(camera, s.eye, s.center, s.up, s.half_height, aspect, s.z_near,
                            s.z_far);
  return isc_camera_look_at(camera, s.eye, s.center, s.up, s.fovy_deg, aspect, s.z_near,
                            s.z_far);
}

}  // namespace iscli
