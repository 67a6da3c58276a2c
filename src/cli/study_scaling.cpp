// The scaling part of `isocast study`: how the frame time of brute, minmax
// and isbs-full grows with image size, volume size and threads; the memory
// each structure holds; and the time from an isovalue change to the new
// image. Everything goes through the public API with the library's
// defaults, except the method and thread count each run sets.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.h"
#include "cli_common.h"
#include "error.h"
#include "orbit.h"
#include "study.h"
#include "study_volumes.h"
#include "table.h"

namespace iscli {
namespace {

using Dims = std::array<uint64_t, 3>;

const isc_method kMethods[] = {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX, ISC_METHOD_ISBS_FULL};
const int kThreadCounts[] = {1, 2};
constexpr double kTurnDeg = 5;  // per frame about each screen axis, as the accuracy grid
constexpr int kIsoChanges = 7;
constexpr int kUnchangedFrames = 3;
// Every image here is square; the camera is the one tests/bench/vtk_iso_change.py
// rebuilds, so its figures sit beside ours.
constexpr double kAspect = 1;
constexpr const char *kCameraText = "orbit az 30 el 20 fovy 30 perspective";

// A CT of ../shared/data and its two checked isovalues.
struct Ct {
  const char *name;
  const char *label;  // for chart titles, where gnuplot would read '_' as a subscript
  float bone, skin;
};
constexpr Ct kHip = {"vhm_hip_ct8", "hip CT 8-bit", 83, 40};
constexpr Ct kHead = {"vhf_head_ct", "head CT int16", 400, -500};

// What the scaling runs render and the steps of each sweep.
struct Plan {
  Ct ct;
  std::vector<uint32_t> image_sizes;  // square images
  std::vector<Dims> volume_dims;      // the last is the native size
  uint32_t volume_sweep_size;
  int frames;  // measured frames after frame 0
};

Plan make_plan(bool quick) {
  if (quick) return {kHead, {128, 256}, {{64, 64, 59}, {128, 128, 117}, {256, 256, 234}}, 256, 2};
  return {kHip,
          {128, 256, 512, 1024},
          {{128, 128, 100}, {256, 256, 200}, {384, 384, 300}, {512, 512, 400}},
          256,
          5};
}

std::string dims_text(const Dims &d) {
  return format("%llux%llux%llu", (unsigned long long)d[0], (unsigned long long)d[1],
                (unsigned long long)d[2]);
}

Dims dims_of(const StudyVolume &v) { return {v.data.dims[0], v.data.dims[1], v.data.dims[2]}; }

// ---- rendering ----

// Caller-owned RGBA and eye depth, as an application would pass them.
class Target {
 public:
  explicit Target(uint32_t size)
      : rgba_(size_t(size) * size * 4), depth_(size_t(size) * size) {
    isc_frame_buffers_init(&fb_);
    fb_.rgba = rgba_.data();
    fb_.rgba_pitch = size_t(size) * 4;
    fb_.depth = depth_.data();
    fb_.depth_pitch = size_t(size) * sizeof(float);
    fb_.depth_mode = ISC_DEPTH_EYE;
  }
  Target(const Target &) = delete;
  Target &operator=(const Target &) = delete;
  const isc_frame_buffers *fb() const { return &fb_; }

 private:
  std::vector<uint8_t> rgba_;
  std::vector<float> depth_;
  isc_frame_buffers fb_;
};

void set_iso(isc_renderer *r, float iso) {
  const isc_isosurface s = {iso, {1.0f, 0.94f, 0.86f, 1.0f}};  // the CLI's lone-surface colour
  check(isc_renderer_set_isosurfaces(r, &s, 1), r, "isosurfaces");
}

RendererPtr make_renderer(uint32_t size, isc_method method, int threads, float iso) {
  RendererPtr r(isc_renderer_create(size, size));
  if (!r) check(isc_last_status(), "cannot create the renderer", isc_last_error_message());
  check(isc_renderer_set_int(r.get(), ISC_PARAM_METHOD, method), r.get(), "method");
  check(isc_renderer_set_int(r.get(), ISC_PARAM_THREADS, threads), r.get(), "threads");
  set_iso(r.get(), iso);
  return r;
}

isc_frame_stats render(isc_renderer *r, const isc_volume *v, const Target &t) {
  isc_frame_stats st;
  isc_frame_stats_init(&st);
  check(isc_renderer_render(r, v, t.fb(), &st), r, "render");
  return st;
}

// ---- scaling sweeps ----

struct Run {
  std::string sweep;  // image | volume
  Dims dims;
  VoxelType type;
  uint32_t size;
  isc_method method;
  int threads;
  int frames;
  double median_ms, min_ms, max_ms, median_raycast_ms, rays, samples;
  int full_frames;
  uint32_t threads_used;  // the most that took part in a frame (isc_frame_stats.threads)
  double pixels() const { return double(size) * size; }
  double voxels() const { return double(dims[0]) * double(dims[1]) * double(dims[2]); }
};

// The costs of a run's counted frames.
struct FrameSeries {
  std::vector<double> total, raycast, rays, samples;
  int full = 0;
  uint32_t used = 0;
  void add(const isc_frame_stats &st) {
    total.push_back(st.ms_total);
    raycast.push_back(st.ms_raycast);
    rays.push_back(double(st.rays_cast));
    // The per-ray work: samples in the sampled modes, cells tested in exact
    // mode (the default), so one figure serves every intersection mode.
    samples.push_back(double(st.samples + st.cells_tested));
    full += st.full_frame ? 1 : 0;
    used = std::max(used, st.threads);
  }
};

// Both thread counts of a method go through the turntable frame by frame in
// turn, each with its own renderer (so isbs-full reuses its own previous
// frame, as an application's would): on a shared machine a burst of load
// then hits both alike and their ratio stays fair. Frame 0 (structures
// built, a full frame) is not counted.
void measure_method(std::vector<Run> &runs, const std::string &sweep, const StudyVolume &vol,
                    const Plan &plan, uint32_t size, isc_method method) {
  struct Lane {
    int threads;
    RendererPtr renderer;
    std::unique_ptr<Target> target;
    FrameSeries series;
  };
  std::vector<Lane> lanes;
  for (int threads : kThreadCounts)
    lanes.push_back({threads, make_renderer(size, method, threads, plan.ct.bone),
                     std::make_unique<Target>(size), {}});
  const std::vector<isc_camera> cams = study_turntable(vol.box, kTurnDeg, plan.frames, kAspect);
  for (size_t f = 0; f < cams.size(); ++f)
    for (Lane &l : lanes) {
      check(isc_renderer_set_camera(l.renderer.get(), &cams[f]), l.renderer.get(), "camera");
      const isc_frame_stats st = render(l.renderer.get(), vol.handle.get(), *l.target);
      if (f > 0) l.series.add(st);
    }
  for (const Lane &l : lanes) {
    const FrameSeries &s = l.series;
    runs.push_back(Run{sweep, dims_of(vol), vol.data.type, size, method, l.threads, plan.frames,
                       median(s.total), *std::min_element(s.total.begin(), s.total.end()),
                       *std::max_element(s.total.begin(), s.total.end()), median(s.raycast),
                       median(s.rays), median(s.samples), s.full, s.used});
  }
}

void run_methods(std::vector<Run> &runs, const std::string &sweep, const StudyVolume &vol,
                 const Plan &plan, uint32_t size) {
  const auto t0 = std::chrono::steady_clock::now();
  for (isc_method m : kMethods) measure_method(runs, sweep, vol, plan, size, m);
  std::printf("  %s sweep: %s at %ux%u done (%.1f s)\n", sweep.c_str(),
              dims_text(dims_of(vol)).c_str(), size, size, ms_since(t0) / 1000);
  std::fflush(stdout);
}

// src resampled onto dims over the same world box: voxel centres keep
// spanning it, so each spacing grows by (old - 1) / (new - 1).
StudyVolume resampled(const StudyVolume &src, const Dims &dims) {
  StudyVolume v;
  v.name = src.name;
  v.source = src.source + " resampled to " + dims_text(dims);
  v.data = resample(src.data, dims.data());
  for (int a = 0; a < 3; ++a)
    v.spacing[a] = src.spacing[a] * double(src.data.dims[a] - 1) / double(dims[a] - 1);
  create_study_volume(v);
  return v;
}

std::vector<Run> run_sweeps(const StudyVolume &vol, const Plan &plan) {
  std::vector<Run> runs;
  for (uint32_t size : plan.image_sizes) run_methods(runs, "image", vol, plan, size);
  for (const Dims &d : plan.volume_dims) {
    if (d == dims_of(vol)) {
      run_methods(runs, "volume", vol, plan, plan.volume_sweep_size);
      continue;
    }
    const StudyVolume small = resampled(vol, d);  // freed before the next size
    run_methods(runs, "volume", small, plan, plan.volume_sweep_size);
  }
  return runs;
}

// ---- growth fits ----

// The least-squares slope of log y against log x: a in y ~ x^a.
double loglog_slope(const std::vector<std::pair<double, double>> &pts) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = double(pts.size());
  for (const auto &p : pts) {
    const double x = std::log(p.first), y = std::log(p.second);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  const double den = n * sxx - sx * sx;
  return den > 0 ? (n * sxy - sx * sy) / den : NAN;
}

struct Fit {
  std::string sweep;
  isc_method method;
  int threads;
  size_t points;
  double ms, rays, samples;  // exponents
};

const char *against(const std::string &sweep) { return sweep == "image" ? "pixels" : "voxels"; }

std::vector<Fit> fit_growth(const std::vector<Run> &runs) {
  std::vector<Fit> fits;
  for (const std::string sweep : {"image", "volume"})
    for (isc_method m : kMethods)
      for (int threads : kThreadCounts) {
        std::vector<std::pair<double, double>> ms, rays, samples;
        for (const Run &r : runs) {
          if (r.sweep != sweep || r.method != m || r.threads != threads) continue;
          const double x = sweep == "image" ? r.pixels() : r.voxels();
          ms.push_back({x, r.median_ms});
          rays.push_back({x, r.rays});
          samples.push_back({x, r.samples});
        }
        if (ms.size() < 2) continue;
        fits.push_back({sweep, m, threads, ms.size(), loglog_slope(ms), loglog_slope(rays),
                        loglog_slope(samples)});
      }
  return fits;
}

// Against pixels the yardstick is 1 (the same work per ray). Against voxels
// at a fixed image it is 1/3: a ray crosses n voxels of an n^3 volume, so a
// ray that samples every step does voxels^(1/3) work.
std::string growth_reading(const Fit &f) {
  const bool image = f.sweep == "image";
  const double ref = image ? 1.0 : 1.0 / 3;
  const char *yardstick = image ? "linear in pixels" : "the ray length (voxels^1/3)";
  if (std::fabs(f.ms - ref) <= 0.1) return std::string("about ") + yardstick;
  return std::string(f.ms < ref ? "slower than " : "faster than ") + yardstick;
}

// ---- scaling output ----

void write_scaling_csv(const std::string &path, const Plan &plan, const std::vector<Run> &runs) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write " + path);
  f << "sweep,volume,dims,voxels,voxel_type,width,height,pixels,method,threads,frames,"
       "median_ms,min_ms,max_ms,median_raycast_ms,rays_cast,samples_and_cells,full_frames,threads_used\n";
  for (const Run &r : runs)
    f << r.sweep << "," << plan.ct.name << "," << dims_text(r.dims) << "," << csv_number(r.voxels())
      << "," << voxel_type_name(r.type) << "," << r.size << "," << r.size << ","
      << csv_number(r.pixels()) << "," << method_name(r.method) << "," << r.threads << "," << r.frames
      << "," << csv_number(r.median_ms) << "," << csv_number(r.min_ms) << "," << csv_number(r.max_ms) << ","
      << csv_number(r.median_raycast_ms) << "," << csv_number(r.rays) << "," << csv_number(r.samples) << ","
      << r.full_frames << "," << r.threads_used << "\n";
  if (!f.flush()) throw Error("cannot write " + path);
}

void write_fits_csv(const std::string &path, const std::vector<Fit> &fits) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write " + path);
  f << "sweep,against,method,threads,points,exponent_ms,exponent_rays_cast,exponent_samples_and_cells,"
       "reading\n";
  for (const Fit &x : fits)
    f << x.sweep << "," << against(x.sweep) << "," << method_name(x.method) << "," << x.threads
      << "," << x.points << "," << csv_number(x.ms) << "," << csv_number(x.rays) << "," << csv_number(x.samples)
      << "," << growth_reading(x) << "\n";
  if (!f.flush()) throw Error("cannot write " + path);
}

// The 1-thread time over the 2-thread one for a 2-thread run, else "".
std::string speedup_text(const std::vector<Run> &runs, const Run &r) {
  if (r.threads != 2) return "";
  for (const Run &o : runs)
    if (o.sweep == r.sweep && o.dims == r.dims && o.size == r.size && o.method == r.method &&
        o.threads == 1)
      return format("%.2fx", o.median_ms / r.median_ms);
  return "";
}

void print_scaling(const std::vector<Run> &runs, const std::vector<Fit> &fits) {
  TextTable t({"sweep", "volume", "image", "method", "thr", "median ms", "min", "max",
               "raycast ms", "rays", "samples+cells", "1->2 thr"},
              {false, false, false, false, true, true, true, true, true, true, true, true});
  for (const Run &r : runs)
    t.add_row({r.sweep, dims_text(r.dims), format("%ux%u", r.size, r.size),
               method_name(r.method), std::to_string(r.threads), format("%.2f", r.median_ms),
               format("%.2f", r.min_ms), format("%.2f", r.max_ms),
               format("%.2f", r.median_raycast_ms), count_text(r.rays), count_text(r.samples),
               speedup_text(runs, r)});
  std::printf("\n%s", t.str().c_str());

  TextTable ft({"sweep", "against", "method", "thr", "points", "ms exp", "rays exp",
                "work exp", "reading"},
               {false, false, false, true, true, true, true, true, false});
  for (const Fit &f : fits)
    ft.add_row({f.sweep, against(f.sweep), method_name(f.method), std::to_string(f.threads),
                std::to_string(f.points), format("%.3f", f.ms), format("%.3f", f.rays),
                format("%.3f", f.samples), growth_reading(f)});
  std::printf("\ngrowth exponents (least-squares slope of log y against log x):\n%s",
              ft.str().c_str());
}

// One panel per thread count: six series in one panel put the legend (which
// write_chart keeps top right) over brute's largest points.
void draw_scaling(const StudyOptions &o, const Plan &plan, const std::vector<Run> &runs) {
  for (const std::string sweep : {"image", "volume"}) {
    const bool image = sweep == "image";
    Chart c;
    c.name = "scaling_" + sweep;
    c.title = image ? format("Median frame time against image size (%s, native volume, "
                             "isovalue %g, turned %g deg per frame)",
                             plan.ct.label, double(plan.ct.bone), kTurnDeg)
                    : format("Median frame time against volume size (%s resampled over the "
                             "same world box, %ux%u, isovalue %g)",
                             plan.ct.label, plan.volume_sweep_size, plan.volume_sweep_size,
                             double(plan.ct.bone));
    c.columns = int(std::size(kThreadCounts));
    for (int threads : kThreadCounts) {
      ChartPanel p;
      p.title = format("%d thread%s", threads, threads > 1 ? "s" : "");
      p.xlabel = image ? "pixels" : "voxels";
      p.ylabel = "median ms per frame";
      p.logx = p.logy = true;
      for (isc_method m : kMethods) {
        ChartSeries s;
        s.name = method_name(m);
        for (const Run &r : runs)
          if (r.sweep == sweep && r.method == m && r.threads == threads)
            s.points.push_back({image ? r.pixels() : r.voxels(), r.median_ms});
        std::sort(s.points.begin(), s.points.end());
        p.series.push_back(s);
      }
      c.panels.push_back(p);
    }
    const std::string png = write_chart(o.out_dir, c, o.charts);
    if (!png.empty()) std::printf("wrote %s\n", png.c_str());
  }
}

// ---- memory ----

struct MemRow {
  std::string volume;
  VoxelType type;
  Dims dims;
  std::string structure, detail;
  uint64_t bytes, voxel_bytes;
};

// A renderer that has drawn two views of volume (frame 0 and one turned), so
// the buffers its method needs are all allocated (isbs-full's polygon pass
// first runs on the second frame).
RendererPtr rendered(const StudyVolume &vol, const isc_volume *volume, isc_method method,
                     isc_brick_mode brick, float iso, uint32_t size, int threads) {
  RendererPtr r = make_renderer(size, method, threads, iso);
  check(isc_renderer_set_int(r.get(), ISC_PARAM_BRICK, brick), r.get(), "brick");
  Target target(size);
  for (const isc_camera &cam : study_turntable(vol.box, kTurnDeg, 1, kAspect)) {
    check(isc_renderer_set_camera(r.get(), &cam), r.get(), "camera");
    render(r.get(), volume, target);
  }
  return r;
}

// Bytes per structure, read from isc_volume_memory_bytes as each structure
// is built in turn on a fresh zero-copy volume, and from
// isc_renderer_memory_bytes for each renderer.
void measure_memory(const StudyVolume &vol, float iso, int threads, std::vector<MemRow> &rows) {
  const uint64_t voxel_bytes = vol.data.voxels.size();
  auto add = [&](const std::string &structure, const std::string &detail, uint64_t bytes) {
    rows.push_back({vol.name, vol.data.type, dims_of(vol), structure, detail, bytes, voxel_bytes});
  };
  add("voxels", "the caller's buffer (zero-copy)", voxel_bytes);
  const VolumePtr fresh = create_volume_handle(vol, 0);
  uint64_t held = isc_volume_memory_bytes(fresh.get());
  add("volume handle", "a fresh zero-copy volume", held);
  add("library copy", "a fresh ISC_VOLUME_COPY volume (copy + handle)",
      isc_volume_memory_bytes(create_volume_handle(vol, ISC_VOLUME_COPY).get()));

  struct Step {
    const char *structure, *detail;
    isc_method method;
    isc_brick_mode brick;
  };
  const Step steps[] = {
      {"min-max map", "growth after the first minmax render (default node, ISC_BRICK_OFF)",
       ISC_METHOD_MINMAX, ISC_BRICK_OFF},
      {"bricked copy", "further growth after a minmax render with ISC_BRICK_AUTO (the default)",
       ISC_METHOD_MINMAX, ISC_BRICK_AUTO},
      {"PARC structures", "further growth after a parc render (volume side)", ISC_METHOD_PARC,
       ISC_BRICK_AUTO},
  };
  for (const Step &s : steps) {
    rendered(vol, fresh.get(), s.method, s.brick, iso, 256, threads);
    const uint64_t now = isc_volume_memory_bytes(fresh.get());
    add(s.structure, s.detail, now - held);
    held = now;
  }
  add("volume total", "isc_volume_memory_bytes after all of the above", held);

  for (isc_method m : {ISC_METHOD_MINMAX, ISC_METHOD_PARC, ISC_METHOD_ISBS_FULL})
    for (uint32_t size : {256u, 512u}) {
      const RendererPtr r = rendered(vol, fresh.get(), m, ISC_BRICK_AUTO, iso, size, threads);
      add(std::string("renderer ") + method_name(m),
          format("%ux%u; %d threads; isovalue %g", size, size, threads, double(iso)),
          isc_renderer_memory_bytes(r.get()));
    }
}

void write_memory_csv(const std::string &path, const std::vector<MemRow> &rows) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write " + path);
  f << "volume,voxel_type,dims,structure,detail,bytes,fraction_of_voxel_bytes\n";
  for (const MemRow &r : rows)
    f << r.volume << "," << voxel_type_name(r.type) << "," << dims_text(r.dims) << ","
      << r.structure << "," << r.detail << "," << r.bytes << ","
      << csv_number(double(r.bytes) / double(r.voxel_bytes)) << "\n";
  if (!f.flush()) throw Error("cannot write " + path);
}

void print_memory(const std::vector<MemRow> &rows) {
  TextTable t({"volume", "type", "structure", "detail", "bytes", "MiB", "of voxels"},
              {false, false, false, false, true, true, true});
  for (const MemRow &r : rows)
    t.add_row({r.volume, voxel_type_name(r.type), r.structure, r.detail,
               std::to_string(r.bytes), format("%.2f", double(r.bytes) / (1024.0 * 1024.0)),
               format("%.2f%%", 100 * double(r.bytes) / double(r.voxel_bytes))});
  std::printf("\nmemory per structure:\n%s", t.str().c_str());
}

// ---- isovalue change ----

struct IsoRow {
  Dims dims;
  VoxelType type;
  uint32_t size;
  isc_method method;
  int threads;
  std::string event, isovalues;
  std::vector<double> wall_ms, library_ms;
  int full_frames;
  void add(double wall, const isc_frame_stats &st) {
    wall_ms.push_back(wall);
    library_ms.push_back(st.ms_total);
    full_frames += st.full_frame ? 1 : 0;
  }
  void add(const IsoRow &o) {
    wall_ms.insert(wall_ms.end(), o.wall_ms.begin(), o.wall_ms.end());
    library_ms.insert(library_ms.end(), o.library_ms.begin(), o.library_ms.end());
    full_frames += o.full_frames;
  }
};

// One method at one size on a fresh volume, fixed view: the first frame
// (which builds what the method needs), a few unchanged frames to set the
// changes against, then kIsoChanges changes bone -> skin -> bone ...,
// reported per target (a skin frame and a bone frame cost differently) and
// all together. Times are wall ms from set_isosurfaces to render's return:
// the user's wait for the new image.
void measure_iso_change(const StudyVolume &vol, const Ct &ct, isc_method method, uint32_t size,
                        int threads, std::vector<IsoRow> &rows) {
  const VolumePtr fresh = create_volume_handle(vol, 0);
  RendererPtr r = make_renderer(size, method, threads, ct.bone);
  const isc_camera cam = study_turntable(vol.box, kTurnDeg, 0, kAspect)[0];
  check(isc_renderer_set_camera(r.get(), &cam), r.get(), "camera");
  Target target(size);
  // Unchanged frames do not call set_isosurfaces: every call bumps the
  // renderer's state, which makes the next isbs-full frame a full one.
  auto timed = [&](IsoRow &into, const float *new_iso) {
    const auto t0 = std::chrono::steady_clock::now();
    if (new_iso) set_iso(r.get(), *new_iso);
    const isc_frame_stats st = render(r.get(), fresh.get(), target);
    into.add(ms_since(t0), st);
  };
  auto row = [&](const char *event, const std::string &isovalues) {
    return IsoRow{dims_of(vol), vol.data.type, size, method, threads, event, isovalues, {}, {}, 0};
  };
  const std::string bone = csv_number(ct.bone), skin = csv_number(ct.skin);
  IsoRow first = row("first_frame", bone), unchanged = row("unchanged", bone),
         to_skin = row("iso_change", bone + "->" + skin),
         to_bone = row("iso_change", skin + "->" + bone),
         all = row("iso_change", bone + "<->" + skin);
  timed(first, nullptr);
  for (int k = 0; k < kUnchangedFrames; ++k) timed(unchanged, nullptr);
  for (int k = 0; k < kIsoChanges; ++k)
    k % 2 == 0 ? timed(to_skin, &ct.skin) : timed(to_bone, &ct.bone);
  all.add(to_skin);
  all.add(to_bone);
  for (const IsoRow *x : {&first, &unchanged, &to_skin, &to_bone, &all}) rows.push_back(*x);
}

std::vector<IsoRow> run_iso_changes(const StudyVolume &vol, const Ct &ct, int threads) {
  std::vector<IsoRow> rows;
  for (uint32_t size : {256u, 512u})
    for (isc_method m : kMethods) measure_iso_change(vol, ct, m, size, threads, rows);
  return rows;
}

double min_of(const std::vector<double> &v) { return *std::min_element(v.begin(), v.end()); }
double max_of(const std::vector<double> &v) { return *std::max_element(v.begin(), v.end()); }

void write_iso_csv(const std::string &path, const Ct &ct, const std::vector<IsoRow> &rows) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write " + path);
  f << "volume,voxel_type,dims,width,height,method,threads,event,isovalues,camera,renders,"
       "median_ms,min_ms,max_ms,median_library_ms,full_frames\n";
  for (const IsoRow &r : rows)
    f << ct.name << "," << voxel_type_name(r.type) << "," << dims_text(r.dims) << "," << r.size
      << "," << r.size << "," << method_name(r.method) << "," << r.threads << "," << r.event
      << "," << r.isovalues << "," << kCameraText << "," << r.wall_ms.size() << ","
      << csv_number(median(r.wall_ms)) << "," << csv_number(min_of(r.wall_ms)) << ","
      << csv_number(max_of(r.wall_ms)) << "," << csv_number(median(r.library_ms)) << "," << r.full_frames
      << "\n";
  if (!f.flush()) throw Error("cannot write " + path);
}

void print_iso(const StudyVolume &vol, const Ct &ct, const std::vector<IsoRow> &rows) {
  TextTable t({"image", "method", "thr", "event", "isovalues", "renders", "median ms", "min",
               "max", "library ms", "full"},
              {false, false, true, false, false, true, true, true, true, true, true});
  for (const IsoRow &r : rows)
    t.add_row({format("%ux%u", r.size, r.size), method_name(r.method), std::to_string(r.threads),
               r.event, r.isovalues, std::to_string(r.wall_ms.size()),
               format("%.2f", median(r.wall_ms)), format("%.2f", min_of(r.wall_ms)),
               format("%.2f", max_of(r.wall_ms)), format("%.2f", median(r.library_ms)),
               std::to_string(r.full_frames)});
  std::printf("\ntime to the new image (%s, %s; wall ms from set_isosurfaces to render's "
              "return; first_frame: fresh volume, nothing built):\n%s",
              ct.name, kCameraText, t.str().c_str());
  const Dims d = dims_of(vol);
  std::printf("VTK side: /usr/bin/python3 tests/bench/vtk_iso_change.py %s --dims %llu %llu "
              "%llu --type %s --iso %g,%g --size 256x256 --changes %d (and --size 512x512)\n",
              vol.source.c_str(), (unsigned long long)d[0], (unsigned long long)d[1],
              (unsigned long long)d[2], voxel_type_name(vol.data.type), double(ct.bone),
              double(ct.skin), kIsoChanges);
}

// ---- the parts ----

void scaling_and_iso_change(const StudyOptions &o, const Plan &plan, const StudyVolume &vol) {
  const std::vector<Run> runs = run_sweeps(vol, plan);
  const std::vector<Fit> fits = fit_growth(runs);
  write_scaling_csv(o.out_dir + "/scaling.csv", plan, runs);
  write_fits_csv(o.out_dir + "/scaling_fits.csv", fits);
  print_scaling(runs, fits);
  std::printf("wrote %s/scaling.csv and %s/scaling_fits.csv\n", o.out_dir.c_str(),
              o.out_dir.c_str());
  draw_scaling(o, plan, runs);

  const std::vector<IsoRow> iso = run_iso_changes(vol, plan.ct, o.threads);
  write_iso_csv(o.out_dir + "/iso_change.csv", plan.ct, iso);
  print_iso(vol, plan.ct, iso);
  std::printf("wrote %s/iso_change.csv\n", o.out_dir.c_str());
}

// The machine may be shared: the load around the runs says how far the
// 2-thread figures (and the noise) can be trusted.
std::string load_average() {
  std::ifstream f("/proc/loadavg");
  double a, b, c;
  return f >> a >> b >> c ? format("%.2f %.2f %.2f", a, b, c) : std::string("unknown");
}

std::unique_ptr<StudyVolume> load_or_note(const Ct &ct, const char *part) {
  auto v = std::make_unique<StudyVolume>();
  std::string why;
  if (load_study_volume(ct.name, *v, why)) return v;
  std::printf("note: %s skipped for %s: %s\n", part, ct.name, why.c_str());
  return nullptr;
}

}  // namespace

void run_study_scaling(const StudyOptions &o) {
  const auto t0 = std::chrono::steady_clock::now();
  const Plan plan = make_plan(o.quick);
  std::printf("\nscaling: %s, isovalue %g, %d frames after frame 0 turned %g deg; methods brute, "
              "minmax, isbs-full; 1 and 2 threads; library defaults otherwise\n",
              plan.ct.name, double(plan.ct.bone), plan.frames, kTurnDeg);
  std::printf("load average at start: %s\n", load_average().c_str());
  // One CT in memory at a time: the plan's first (it serves every part),
  // then the other one for the memory figures of its voxel type.
  std::unique_ptr<StudyVolume> vol = load_or_note(plan.ct, "scaling and isovalue change");
  if (vol) scaling_and_iso_change(o, plan, *vol);

  std::vector<MemRow> mem;
  const Ct other = std::string(plan.ct.name) == kHip.name ? kHead : kHip;
  if (vol) measure_memory(*vol, plan.ct.bone, o.threads, mem);
  vol.reset();
  vol = load_or_note(other, "memory");
  if (vol) measure_memory(*vol, other.bone, o.threads, mem);
  // Without the CTs the part is skipped with the notes above, as the
  // accuracy grid skips its scenes: a checkout without ../shared/data can
  // still run the rest of the study.
  if (!mem.empty()) {
    write_memory_csv(o.out_dir + "/memory.csv", mem);
    print_memory(mem);
    std::printf("wrote %s/memory.csv\n", o.out_dir.c_str());
  }
  std::printf("scaling part: %.1f s (load average at the end: %s)\n", ms_since(t0) / 1000,
              load_average().c_str());
}

}  // namespace iscli
