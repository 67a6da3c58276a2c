/**
 * \file capi_util.cpp
 * \brief Test helpers over the public C API: see capi_util.h.
 */
#include "capi_util.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace isct {

VolumePtr makeVolume(const AnalyticVolume &v, uint32_t flags, std::string *message) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_FLOAT32;
  d.data = v.data.data();
  d.data_bytes = v.data.size() * sizeof(float);
  for (int k = 0; k < 3; ++k) {
    d.dims[k] = static_cast<uint64_t>(v.dims[k]);
    d.spacing[k] = v.spacing[k];
  }
  d.flags = flags;
  if (v.use_matrix) {
    d.flags |= ISC_VOLUME_MATRIX;
    std::memcpy(d.index_to_world, v.matrix.m, sizeof d.index_to_world);
  }
  isc_volume *h = isc_volume_create(&d);
  if (message) *message = h ? "" : isc_last_error_message();
  return VolumePtr(h);
}

namespace {
Frame renderWith(isc_renderer *r, const isc_volume *vol, uint32_t width, uint32_t height,
                 int32_t depth_mode, uint32_t flags, const float *host, int32_t host_mode) {
  Frame f;
  f.width = width;
  f.height = height;
  f.rgba.assign(size_t(width) * height * 4, 0);
  f.depth.assign(size_t(width) * height, 0.0f);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = f.rgba.data();
  fb.rgba_pitch = size_t(width) * 4;
  fb.depth = f.depth.data();
  fb.depth_pitch = size_t(width) * sizeof(float);
  fb.depth_mode = depth_mode;
  fb.flags = flags;
  if (host) {
    fb.host_depth = host;
    fb.host_depth_pitch = size_t(width) * sizeof(float);
    fb.host_depth_mode = host_mode;
  }
  isc_frame_stats_init(&f.stats);
  f.status = isc_renderer_render(r, vol, &fb, &f.stats);
  if (f.status != ISC_OK) f.message = isc_renderer_error_message(r);
  return f;
}
}  // namespace

Frame renderFrame(isc_renderer *r, const isc_volume *vol, uint32_t width, uint32_t height,
                  int32_t depth_mode, uint32_t flags) {
  return renderWith(r, vol, width, height, depth_mode, flags, nullptr, 0);
}

Frame renderFrameWithHost(isc_renderer *r, const isc_volume *vol, uint32_t width,
                          uint32_t height, const std::vector<float> &host,
                          int32_t host_mode, int32_t depth_mode, uint32_t flags) {
  return renderWith(r, vol, width, height, depth_mode, flags, host.data(), host_mode);
}

RefCamera refCamera(const isc_camera &cam, int width, int height) {
  RefCamera c;
  c.view = Mat4::fromArray(cam.view);
  c.proj = Mat4::fromArray(cam.projection);
  c.width = width;
  c.height = height;
  return c;
}

static void must(isc_status st, const char *what) {
  if (st != ISC_OK) {
    std::fprintf(stderr, "test helper: %s failed: %s\n", what, isc_status_string(st));
    std::abort();
  }
}

isc_camera lookAt(Vec3 eye, Vec3 center, Vec3 up, double fovy, double aspect, double z_near,
                  double z_far) {
  isc_camera c;
  double e[3] = {eye.x, eye.y, eye.z}, ce[3] = {center.x, center.y, center.z},
         u[3] = {up.x, up.y, up.z};
  must(isc_camera_look_at(&c, e, ce, u, fovy, aspect, z_near, z_far), "isc_camera_look_at");
  return c;
}

isc_camera ortho(Vec3 eye, Vec3 center, Vec3 up, double half_height, double aspect,
                 double z_near, double z_far) {
  isc_camera c;
  double e[3] = {eye.x, eye.y, eye.z}, ce[3] = {center.x, center.y, center.z},
         u[3] = {up.x, up.y, up.z};
  must(isc_camera_ortho(&c, e, ce, u, half_height, aspect, z_near, z_far), "isc_camera_ortho");
  return c;
}

isc_camera orbitCamera(Vec3 lo, Vec3 hi, double az, double el, double fovy, double aspect,
                       double dist_factor) {
  const double kPi = 3.14159265358979323846;
  Vec3 center = 0.5 * (lo + hi);
  double radius = 0.5 * length(hi - lo);
  double a = az * kPi / 180.0, e = el * kPi / 180.0;
  Vec3 dir(std::sin(a) * std::cos(e), -std::cos(a) * std::cos(e), std::sin(e));
  double dist = dist_factor * radius;
  Vec3 eye = center + dir * dist;
  Vec3 up(0, 0, 1);
  if (length(cross(up, dir)) < 1e-6) up = Vec3(0, 1, 0);
  double z_near = std::max(dist - 1.5 * radius, 1e-3 * dist), z_far = dist + 1.5 * radius;
  if (fovy > 0) {
    // Half-angle that holds the bounding sphere, with a little margin.
    double half = std::asin(std::min(0.99, radius / dist)) * 1.1;
    double fov = std::max(fovy, 2.0 * half * 180.0 / kPi);
    if (aspect < 1) fov = std::min(170.0, fov / aspect);
    return lookAt(eye, center, up, std::min(fov, 170.0), aspect, z_near, z_far);
  }
  double hh = 1.1 * radius / std::min(1.0, aspect);
  return ortho(eye, center, up, hh, aspect, z_near, z_far);
}

isc_status setSurface(isc_renderer *r, double iso, float red, float green, float blue,
                      float alpha) {
  isc_isosurface s;
  s.value = static_cast<float>(iso);
  s.rgba[0] = red;
  s.rgba[1] = green;
  s.rgba[2] = blue;
  s.rgba[3] = alpha;
  return isc_renderer_set_isosurfaces(r, &s, 1);
}

const char *methodName(int m) {
  switch (m) {
    case ISC_METHOD_BRUTE: return "brute";
    case ISC_METHOD_MINMAX: return "minmax";
    case ISC_METHOD_PARC: return "parc";
    case ISC_METHOD_ISBS: return "isbs";
    case ISC_METHOD_ISBS_FULL: return "isbs-full";
    default: return "?";
  }
}

const char *intersectName(int m) {
  switch (m) {
    case ISC_INTERSECT_SAMPLE: return "sample";
    case ISC_INTERSECT_LINEAR: return "linear";
    case ISC_INTERSECT_SECANT: return "secant";
    case ISC_INTERSECT_EXACT: return "exact";
    default: return "?";
  }
}

VolumePtr ctVolume(const CtSample &ct) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_INT16;
  d.data = ct.voxels.data();
  d.data_bytes = ct.voxels.size() * 2;
  for (int k = 0; k < 3; ++k) {
    d.dims[k] = uint64_t(ct.dims[k]);
    d.spacing[k] = ct.spacing[k];
  }
  return VolumePtr(isc_volume_create(&d));
}

}  // namespace isct
