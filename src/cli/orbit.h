// Camera placement in world units: the orbit camera that frames a volume,
// and near/far fitting for an explicit eye.
//
// Orbit convention: +z of the volume is up (the medical volumes here run
// from feet/neck at z=0 toward the head). Azimuth rotates the eye about the
// z axis through the volume centre, starting on the -y side (anterior for
// these CTs, so azimuth 0 looks at the face) and turning toward +x at 90.
// Elevation lifts the eye toward +z (90 = looking straight down).
#ifndef ISOCAST_CLI_ORBIT_H
#define ISOCAST_CLI_ORBIT_H

#include <isocast.h>

namespace iscli {

// An axis-aligned world-space box; its bounding sphere is what gets framed.
struct WorldBox {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
  void center(double c[3]) const;
  // Half the diagonal, but never zero (a 1x1x1 volume still gets a view).
  double radius() const;
};

// Everything isc_camera_look_at / isc_camera_ortho need.
struct CameraSetup {
  double eye[3] = {0, 0, 0};
  double center[3] = {0, 0, 0};
  double up[3] = {0, 0, 1};
  bool ortho = false;
  double fovy_deg = 30;     // perspective only
  double half_height = 1;   // orthographic only
  double z_near = 0.1;
  double z_far = 1000;
};

// The orbit camera: looks at the box centre from (azimuth, elevation), at
// the distance where the bounding sphere just fits both the vertical and
// the horizontal field of view (or, orthographic, the view volume), with
// near/far just around the sphere.
CameraSetup orbit_camera(const WorldBox &box, double azimuth_deg, double elevation_deg,
                         double fovy_deg, double aspect, bool ortho);

// Near/far around the box's bounding sphere as seen from setup's eye
// looking at its center (fills z_near, z_far; for orthographic also
// half_height so the sphere fits).
void fit_clip_to_box(CameraSetup &setup, const WorldBox &box, double aspect);

// v rotated by deg degrees about the unit direction of axis (right-handed;
// axis need not be normalised but must not be zero).
void rotate_about_axis(double v[3], const double axis[3], double deg);

// The camera orbited about the line through setup.center along axis by deg
// degrees: eye and up turn together, center stays.
void orbit_about_axis(CameraSetup &setup, const double axis[3], double deg);

// The camera turned about its own y (up) and then its own x (right) axis
// through setup.center, deg degrees each: the view of the object rotated
// about the screen's x and y axes (the paper's Table 1 protocol).
void rotate_view_xy(CameraSetup &setup, double deg);

// The angle in degrees of one rotate_view_xy(deg) step (the composite of the
// two rotations: about 7.07 for 5, 28.21 for 20).
double rotate_view_xy_angle(double deg);

// Builds the library camera. Returns the library's status.
isc_status make_camera(const CameraSetup &setup, double aspect, isc_camera *camera);

}  // namespace iscli

#endif
