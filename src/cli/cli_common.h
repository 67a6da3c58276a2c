// Pieces shared by `isocast render` and `isocast bench`: loading a volume
// file into a library volume, method and intersection names, library
// status checks and RAII handles.
#ifndef ISOCAST_CLI_COMMON_H
#define ISOCAST_CLI_COMMON_H

#include <isocast.h>

#include <chrono>
#include <memory>
#include <string>

#include "args.h"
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
// The library's default intersection mode and secant refinements.
IsectMode library_default_isect();
std::string isect_name(const IsectMode &m);
// "1 thread", "N threads", or for 0 the library's automatic count.
std::string threads_text(int threads);

// Throws iscli::Error "<what>: <status string>: <renderer message>" unless
// status is ISC_OK.
void check(isc_status status, const isc_renderer *renderer, const std::string &what);
// The same for handle-less calls (camera helpers, creates).
void check(isc_status status, const std::string &what, const char *message = nullptr);

// Applies the intersection mode to a renderer.
void set_isect(isc_renderer *renderer, const IsectMode &m);

// cpu | gl (ISC_PARAM_POLY_BACKEND)
isc_poly_backend parse_poly_backend(const std::string &name, const std::string &flag);
const char *poly_backend_name(isc_poly_backend backend);
// on | off | auto (ISC_PARAM_BRICK)
isc_brick_mode parse_brick_mode(const std::string &name, const std::string &flag);
const char *brick_mode_name(isc_brick_mode mode);

// A value for an integer / float parameter, checked against the library's
// bounds (isc_param_bounds) so a bad value fails before any work; flag
// names it in the message.
int32_t parse_int_param(const std::string &text, const std::string &flag, isc_param param);
float parse_float_param(const std::string &text, const std::string &flag, isc_param param);

// The bounding-surface, PARC and bricking knobs of a renderer; each is set
// only when given (otherwise the library default stays).
struct AccelOptions {
  bool have_backend = false, have_block = false, have_margin = false, have_max_angle = false,
       have_parc_cell = false, have_brick = false, have_cut_views = false;
  isc_poly_backend backend = ISC_POLY_CPU;
  int32_t block = 1;
  float margin = 2;
  float max_angle = 30;
  int32_t parc_cell = 4;
  isc_brick_mode brick = ISC_BRICK_AUTO;
  int32_t cut_views = 0;
};
// Parses flag (one of --bsurf-backend, --bsurf-block, --bsurf-margin,
// --bsurf-max-angle, --bsurf-cut-views, --parc-cell, --brick) and its value from args into
// opts; false if flag is none of them.
bool parse_accel_flag(const std::string &flag, Args &args, AccelOptions &opts);
// Sets the given knobs on the renderer; throws iscli::Error naming the flag.
void apply_accel(isc_renderer *renderer, const AccelOptions &opts);

// The message on one line: newlines become spaces, other control bytes
// \t or \xHH (printable()).
std::string one_line(const std::string &s);

// Milliseconds since t0.
double ms_since(std::chrono::steady_clock::time_point t0);

}  // namespace iscli

#endif
