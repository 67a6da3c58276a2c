/**
 * \file capi_util.h
 * \brief Small RAII and rendering helpers over the public C API for tests.
 */
#ifndef ISC_TEST_CAPI_UTIL_H
#define ISC_TEST_CAPI_UTIL_H

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "isocast.h"
#include "mat.h"
#include "reference_tracer.h"
#include "test_io.h"
#include "volumes.h"

namespace isct {

struct VolumeDeleter {
  void operator()(isc_volume *v) const { isc_volume_destroy(v); }
};
struct RendererDeleter {
  void operator()(isc_renderer *r) const { isc_renderer_destroy(r); }
};
using VolumePtr = std::unique_ptr<isc_volume, VolumeDeleter>;
using RendererPtr = std::unique_ptr<isc_renderer, RendererDeleter>;

/** Creates a float32 volume from an analytic one (zero-copy: `v` must
 *  outlive the handle unless ISC_VOLUME_COPY is in flags). NULL on failure,
 *  with *message set. */
VolumePtr makeVolume(const AnalyticVolume &v, uint32_t flags = 0,
                     std::string *message = nullptr);

/** One rendered frame, rows top-down (unless rendered bottom-up). */
struct Frame {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;  ///< packed, 4*width per row
  std::vector<float> depth;   ///< packed, width per row
  isc_frame_stats stats{};
  isc_status status = ISC_OK;
  std::string message;

  float depthAt(uint32_t x, uint32_t row) const { return depth[size_t(row) * width + x]; }
  const uint8_t *pixel(uint32_t x, uint32_t row) const {
    return &rgba[(size_t(row) * width + x) * 4];
  }
};

/** Renders into packed buffers of the given size. */
Frame renderFrame(isc_renderer *r, const isc_volume *vol, uint32_t width, uint32_t height,
                  int32_t depth_mode = ISC_DEPTH_EYE, uint32_t flags = 0);

/** renderFrame with the host's depth buffer (width*height floats, rows in
 *  the order flags give, in host_mode's convention). */
Frame renderFrameWithHost(isc_renderer *r, const isc_volume *vol, uint32_t width,
                          uint32_t height, const std::vector<float> &host,
                          int32_t host_mode, int32_t depth_mode = ISC_DEPTH_EYE,
                          uint32_t flags = 0);

/** The reference camera of an isc_camera. */
RefCamera refCamera(const isc_camera &cam, int width, int height);

/** A perspective (fovy > 0) or orthographic (fovy <= 0) camera looking at
 *  the centre of [lo, hi] from direction (azimuth, elevation) in degrees
 *  (azimuth around +z from -y, elevation above the xy plane), at distance
 *  `dist_factor` times the box radius, framing the whole box. Up is +z
 *  unless that is degenerate. */
isc_camera orbitCamera(Vec3 lo, Vec3 hi, double azimuth_deg, double elevation_deg,
                       double fovy_deg, double aspect, double dist_factor = 3.0);

/** isc_camera_look_at / isc_camera_ortho that must succeed (abort if not). */
isc_camera lookAt(Vec3 eye, Vec3 center, Vec3 up, double fovy, double aspect,
                  double z_near, double z_far);
isc_camera ortho(Vec3 eye, Vec3 center, Vec3 up, double half_height, double aspect,
                 double z_near, double z_far);

/** One isosurface of value iso and colour rgb (alpha 1). */
isc_status setSurface(isc_renderer *r, double iso, float red = 0.9f, float green = 0.85f,
                      float blue = 0.8f, float alpha = 1.0f);

const char *methodName(int method);
const char *intersectName(int mode);

/** A zero-copy int16 volume over the shipped CT sample (`ct` must outlive
 *  it); NULL on failure, with isc_last_error_message() saying why. */
VolumePtr ctVolume(const CtSample &ct);

}  // namespace isct

#endif
