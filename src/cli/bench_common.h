// What `isocast bench` and `isocast bench --table1` share: the options,
// the default volume lookup, medians and the machine description.
#ifndef ISOCAST_CLI_BENCH_COMMON_H
#define ISOCAST_CLI_BENCH_COMMON_H

#include <isocast.h>

#include <cmath>
#include <string>
#include <vector>

#include "cli_common.h"
#include "json.h"

namespace iscli {

constexpr const char *kDefaultVolume = "vhm_hip_ct8.raw.gz";

// One scene: a name and its isovalues (more than one only with --table1:
// NAME=A+B, a multi-surface scene).
struct Scene {
  std::string name;
  float iso;                // the first isovalue
  std::vector<float> isos;  // all of them, iso first
};

struct BenchOptions {
  VolumeSpec volume;
  bool have_volume = false;
  std::vector<Scene> scenes;
  uint32_t width = 256, height = 256;
  int threads = 2;
  std::vector<isc_method> methods = {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX};
  bool have_methods = false;
  std::vector<IsectMode> isects = {IsectMode{}};
  float step = 1;
  bool have_node = false, have_beta = false;
  int node = 8;
  float beta = 0;
  int frames = 36;
  bool have_frames = false;
  double azimuth = 30, elevation = 20, fovy = 30, degrees_per_frame = 5;
  bool ortho = false, prebuild = false;
  std::string json;
  // --table1 (bench_table1.cpp)
  bool table1 = false;
  std::string table1_only_flag;  // the first --table1-only flag seen, for the error
  std::vector<double> table1_steps = {5, 20};
  std::vector<int> parc_cells = {2, 4, 8, 16};
  std::vector<isc_poly_backend> backends = {ISC_POLY_CPU, ISC_POLY_GL};
  AccelOptions accel;  // --bsurf-block, --bsurf-margin, --bsurf-max-angle, --brick
};

// ../shared/data/<name> from the current directory, then beside the
// repository holding this program; "" if neither exists (tried lists the
// paths looked at).
std::string find_shared_file(const std::string &name, std::vector<std::string> &tried);
// The default benchmark volume: ../shared/data/<kDefaultVolume> from the
// current directory, then beside the repository holding this program; ""
// if neither exists (tried lists the paths looked at).
std::string find_default_volume(std::vector<std::string> &tried);
// Fills o.volume with the default volume (or throws naming where it looked)
// and, when none are given, the default scenes bone 83 and skin 40.
void use_default_volume(BenchOptions &o);

double median(std::vector<double> v);

// Frame statistics, each the median over a run of frames (NAN until set).
struct FrameMedians {
  double total = NAN, surface = NAN, polygon = NAN, raycast = NAN;  // ms
  double polygons = NAN, rays_cast = NAN, ruled_out = NAN, rays_hit = NAN;
  double samples = NAN, nodes_skipped = NAN, cells_tested = NAN;
};
// The medians of frames[0..count) (0 for every field when count is 0).
FrameMedians frame_medians(const isc_frame_stats *frames, size_t count);
// Prints "volume: PATH (XxYxZ TYPE, spacing SX SY SZ)".
void print_volume_line(const VolumeSpec &v);
std::string count_text(double v);

// "machine", "library_version" and "volume" fields of the bench JSON.
void write_machine_json(JsonWriter &j, const BenchOptions &o, const LoadedVolume &vol,
                        uint64_t memory_bytes);

// bench --table1: the paper's Table 1 protocol (bench_table1.cpp).
int run_table1(BenchOptions &o);

}  // namespace iscli

#endif
