// Pieces shared by `isocast render` and `isocast bench`: loading a volume
// file into a library volume, method and intersection names, library
// status checks and RAII handles.
#ifndef ISOCAST_CLI_COMMON_H
#define ISOCAST_CLI_COMMON_H

#include <isocast.h>

#include <chrono>
#include <memory>
#include <string>

#include "orbit.h"
#include "volume_file.h"

namespace iscli {

struct VolumeDeleter {
  void operator()(isc_volume *v) const { isc_volume_destroy(v); }
};
struct RendererDeleter {
  void operator()(isc_renderer *r) const { isc_renderer_destroy(r); }
};
using VolumePtr = std::unique_ptr<isc_volume, VolumeDeleter>;
using RendererPtr = std::unique_ptr<isc_renderer, RendererDeleter>;

// What the user said about a volume file.
struct VolumeSpec {
  std::string path;
  uint64_t dims[3] = {0, 0, 0};
  bool have_dims = false;
  VoxelType type = VoxelType::UInt8;
  bool have_type = false;
  double spacing[3] = {1, 1, 1};
  double rescale_slope = 1, rescale_intercept = 0;
};

// A volume file read into memory and handed to the library (zero-copy: the
// voxels here outlive the handle, which is declared after them).
struct LoadedVolume {
  VolumeData data;
  VolumePtr handle;
  WorldBox box;        // world-space bounds of the voxel centres
  double read_ms = 0;  // file read + decompression
  double create_ms = 0;  // isc_volume_create
  uint64_t voxel_bytes() const { return data.voxels.size(); }
};

// Reads spec.path and creates the library volume; extra_flags are
// ISC_VOLUME_* bits. Throws iscli::Error.
void load_volume(const VolumeSpec &spec, uint32_t extra_flags, LoadedVolume &out);

isc_voxel_type to_isc(VoxelType type);

// brute | minmax | parc | isbs | isbs-full
isc_method parse_method(const std::string &name);
const char *method_name(isc_method method);

// sample | linear | secant | secant:N | exact
struct IsectMode {
  isc_intersect mode = ISC_INTERSECT_LINEAR;
  int secant_steps = 2;
};
IsectMode parse_isect(const std::string &name);
std::string isect_name(const IsectMode &m);

// Throws iscli::Error "<what>: <status string>: <renderer message>" unless
// status is ISC_OK.
void check(isc_status status, const isc_renderer *renderer, const std::string &what);
// The same for handle-less calls (camera helpers, creates).
void check(isc_status status, const std::string &what, const char *message = nullptr);

// Applies the intersection mode to a renderer.
void set_isect(isc_renderer *renderer, const IsectMode &m);

// The message on one line (newlines become spaces).
std::string one_line(const std::string &s);

// Milliseconds since t0.
double ms_since(std::chrono::steady_clock::time_point t0);

}  // namespace iscli

#endif
