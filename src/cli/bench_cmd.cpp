// `isocast bench`: a turntable of one volume per method (and intersection
// mode), median frame times and their stage split, as a table and as JSON.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include "atomic_file.h"
#include "bench_common.h"
#include "cli_common.h"
#include "commands.h"
#include "error.h"
#include "json.h"
#include "orbit.h"
#include "table.h"

namespace iscli {

const char *const kBenchHelp =
    "usage: isocast bench [VOLUME.raw[.gz] --dims X Y Z --type T --iso V] [options]\n"
    "\n"
    "Renders a turntable (the orbit camera's azimuth advances 5 degrees per frame)\n"
    "per method and intersection mode and prints the median frame time and its\n"
    "stage split. One warm-up frame per row is rendered first and reported apart\n"
    "as \"first\" (it includes structures the library builds lazily); \"same view\"\n"
    "is the first counted frame, rendered with the warm-up's camera, so the two\n"
    "compare a frame after an isovalue change with a later one of the same view.\n"
    "\n"
    "Without VOLUME it uses ../shared/data/vhm_hip_ct8.raw.gz (512x512x400 uint8,\n"
    "spacing 1 1 1, scenes bone 83 and skin 40), looked up from the current\n"
    "directory and from the repository holding this program (<repo>/../shared/data).\n"
    "\n"
    "  --dims X Y Z / --type T / --spacing SX SY SZ / --rescale SLOPE,ICPT\n"
    "                          the volume, as for isocast render\n"
    "  --iso V                 one scene at isovalue V\n"
    "  --iso-list A,B,...      several scenes, one after another; NAME=V names one\n"
    "                          (default for the default volume: bone=83,skin=40)\n"
    "  --size WxH              image size (default 256x256)\n"
    "  --threads N             worker threads (default 2; 0 = all cores)\n"
    "  --methods M1,M2,...     brute, minmax, parc, isbs, isbs-full (default brute,minmax)\n"
    "  --isect I               sample, linear (default here, as the paper and earlier\n"
    "                          figures; the library's default is exact), secant:N, exact\n"
    "  --isect-list I1,I2,...  measure several intersection modes (rows method x isect)\n"
    "  --step S                sampling step in voxels (default 1)\n"
    "  --node M / --beta B     min-max node size and apron (library defaults)\n"
    "  --frames N              measured frames per row (default 36: the first at the\n"
    "                          warm-up's view, the last 175 degrees on)\n"
    "  --azimuth A             first azimuth in degrees (default 30)\n"
    "  --elevation E           elevation in degrees (default 20)\n"
    "  --fovy DEG / --ortho    projection (default perspective, 30 degrees)\n"
    "  --prebuild              build the min-max map in isc_volume_create\n"
    "  --json FILE             also write the results as JSON\n"
    "\n"
    "The orbit convention is that of isocast render (+z up, azimuth 0 on the -y\n"
    "side). \"vs brute\" is median brute time / median time of the row.\n"
    "\n"
    "bench --table1: the paper's Table 1 protocol (Choi et al., section 6)\n"
    "  Cases 1 brute force, 2 PARC (each macrocell size and the best), 3 isbs,\n"
    "  4 isbs-full, plus minmax alone; PARC, isbs and isbs-full with each polygon\n"
    "  backend (gl only when the library has OSMesa). Each row is one renderer\n"
    "  rendering frame 0 (a full frame, reported apart) and then --frames frames,\n"
    "  each turned DEG degrees about the screen's y and x axes from the previous\n"
    "  one, starting at --azimuth/--elevation; medians of frames 1..N of the total,\n"
    "  polygon rendering, ray casting and bounding-surface generation times and of\n"
    "  the counts, speed-ups against brute force and the best PARC. A method or\n"
    "  scene the library refuses (ISC_ERROR_UNSUPPORTED) is shown as unsupported.\n"
    "  The paper's own 1999 figures are printed after (and in the JSON).\n"
    "  Default volume scenes: bone=83, skin=40 and skin+bone=40+83 (Figure 7(a):\n"
    "  the skin at 30% opacity over the opaque bone, in one pass); with a VOLUME,\n"
    "  --iso-list NAME=V,... (NAME=A+B: several surfaces, all but the last at 30%\n"
    "  opacity). Each several-surface row is set beside the same image made one\n"
    "  surface per pass, timed in the same frame loop: the last surface alone,\n"
    "  opaque, writing its eye depth, then each other surface alone at its\n"
    "  opacity with that depth as the host depth, the layers composited over it\n"
    "  (the composite counted); with the fraction of pixels where the two images\n"
    "  differ by more than 2/255. Also beside the plain sum of its surfaces'\n"
    "  single-surface rows, each opaque (not the same image), with the paper's\n"
    "  own ratio of that kind for skin+bone.\n"
    "  --size 256x256, --threads 2 and --isect linear as above.\n"
    "  --frames N              frames after frame 0 (default 30)\n"
    "  --table1-steps D1,D2    degrees per frame about each axis (default 5,20)\n"
    "  --methods M1,...        the cases to run (default all five)\n"
    "  --parc-cells K1,...     PARC macrocell sizes (default 2,4,8,16)\n"
    "  --backends B1,...       polygon backends cpu,gl (default both)\n"
    "  --bsurf-block K / --bsurf-margin V / --bsurf-max-angle DEG / --brick MODE\n"
    "                          set on every renderer (library defaults otherwise)\n"
    "  --json FILE             one row per scene x case x backend x step, the\n"
    "                          one-pass against two-pass comparisons with their image\n"
    "                          checks (pass_comparison), the machine,\n"
    "                          and the paper's figures\n";

namespace {

std::string scene_name_for(double iso) { return "iso " + json_number(iso); }

std::vector<Scene> parse_scenes(const std::string &text, const std::string &flag) {
  std::vector<Scene> out;
  for (const std::string &item : split(text, ',')) {
    size_t eq = item.find('=');
    Scene s;
    if (eq == std::string::npos) {
      s.iso = parse_float(item, flag);
      s.isos = {s.iso};
      s.name = scene_name_for(s.iso);
    } else {
      s.name = item.substr(0, eq);
      if (s.name.empty()) throw Error(flag + ": empty scene name in '" + item + "'");
      // NAME=A+B: a multi-surface scene (--table1 only).
      for (const std::string &v : split(item.substr(eq + 1), '+'))
        s.isos.push_back(parse_float(v, flag));
      s.iso = s.isos[0];
    }
    out.push_back(s);
  }
  return out;
}

BenchOptions parse_bench_args(Args &args) {
  BenchOptions o;
  std::vector<std::string> positional;
  bool volume_flags = false;
  while (!args.done()) {
    std::string f = args.next();
    if (!is_flag(f)) {
      positional.push_back(f);
    } else if (f == "--dims") {
      std::vector<std::string> d = args.values(f, 3);
      for (int a = 0; a < 3; ++a) o.volume.dims[a] = parse_uint(d[a], f, 1, kMaxVolumeDim);
      o.volume.have_dims = volume_flags = true;
    } else if (f == "--type") {
      o.volume.type = parse_voxel_type(args.value(f));
      o.volume.have_type = volume_flags = true;
    } else if (f == "--spacing") {
      std::vector<double> v = args.numbers(f, 3);
      for (int a = 0; a < 3; ++a) {
        if (!(v[a] > 0)) throw Error("--spacing: each spacing must be > 0");
        o.volume.spacing[a] = v[a];
      }
      volume_flags = true;
    } else if (f == "--rescale") {
      std::vector<double> v = parse_number_list(args.value(f), f, 2, 2);
      if (!(v[0] > 0)) throw Error("--rescale: the slope must be > 0");
      o.volume.rescale_slope = v[0];
      o.volume.rescale_intercept = v[1];
      volume_flags = true;
    } else if (f == "--iso") {
      float v = parse_float(args.value(f), f);
      o.scenes = {Scene{scene_name_for(v), v, {v}}};
    } else if (f == "--iso-list") {
      o.scenes = parse_scenes(args.value(f), f);
    } else if (f == "--size") {
      parse_size(args.value(f), f, ISC_MAX_VIEWPORT, o.width, o.height);
    } else if (f == "--threads") {
      o.threads = int(parse_int(args.value(f), f, 0, 1 << 16));
    } else if (f == "--methods" || f == "--method") {
      o.have_methods = true;
      o.methods.clear();
      for (const std::string &m : split(args.value(f), ',')) o.methods.push_back(parse_method(m));
    } else if (f == "--isect") {
      o.isects = {parse_isect(args.value(f))};
    } else if (f == "--isect-list") {
      o.isects.clear();
      for (const std::string &m : split(args.value(f), ',')) o.isects.push_back(parse_isect(m));
    } else if (f == "--step") {
      o.step = parse_float(args.value(f), f);
    } else if (f == "--node") {
      o.node = int(parse_int(args.value(f), f, 1, 1 << 20));
      o.have_node = true;
    } else if (f == "--beta") {
      o.beta = parse_float(args.value(f), f);
      o.have_beta = true;
    } else if (f == "--frames") {
      o.frames = int(parse_int(args.value(f), f, 1, 100000));
      o.have_frames = true;
    } else if (f == "--azimuth") {
      o.azimuth = parse_double(args.value(f), f);
    } else if (f == "--elevation") {
      o.elevation = parse_double(args.value(f), f);
    } else if (f == "--fovy") {
      o.fovy = parse_double(args.value(f), f);
      if (!(o.fovy > 0 && o.fovy < 180)) throw Error("--fovy must be in (0, 180) degrees");
    } else if (f == "--ortho") {
      o.ortho = true;
    } else if (f == "--prebuild") {
      o.prebuild = true;
    } else if (f == "--json") {
      o.json = args.value(f);
    } else if (f == "--table1") {
      o.table1 = true;
    } else if (f == "--table1-steps") {
      o.table1_steps.clear();
      for (double d : parse_number_list(args.value(f), f, 1, 16)) {
        if (!(d > 0 && d <= 90)) throw Error("--table1-steps: each step must be in (0, 90] degrees");
        o.table1_steps.push_back(d);
      }
      if (o.table1_only_flag.empty()) o.table1_only_flag = f;
    } else if (f == "--parc-cells") {
      o.parc_cells.clear();
      for (const std::string &c : split(args.value(f), ','))
        o.parc_cells.push_back(parse_int_param(c, f, ISC_PARAM_PARC_CELL));
      if (o.table1_only_flag.empty()) o.table1_only_flag = f;
    } else if (f == "--backends") {
      o.backends.clear();
      for (const std::string &b : split(args.value(f), ','))
        o.backends.push_back(parse_poly_backend(b, f));
      if (o.table1_only_flag.empty()) o.table1_only_flag = f;
    } else if (f == "--bsurf-block" || f == "--bsurf-margin" || f == "--bsurf-max-angle" ||
               f == "--brick") {
      parse_accel_flag(f, args, o.accel);
      if (o.table1_only_flag.empty()) o.table1_only_flag = f;
    } else {
      throw Error("unknown flag '" + f + "' for bench (see isocast bench --help)");
    }
  }
  if (positional.size() > 1) throw Error("bench takes one VOLUME file, got '" + positional[1] + "' too");
  if (!o.table1 && !o.table1_only_flag.empty())
    throw Error(o.table1_only_flag + " is an option of bench --table1");
  if (!o.table1)
    for (const Scene &s : o.scenes)
      if (s.isos.size() > 1)
        throw Error("--iso-list: the multi-surface scene '" + s.name + "' (A+B) needs --table1");
  if (o.table1 && o.isects.size() != 1)
    throw Error("--isect-list: bench --table1 measures one intersection mode (use --isect)");
  if (o.methods.empty()) throw Error("--methods: no method given");
  if (positional.size() == 1) {
    o.volume.path = positional[0];
    o.have_volume = true;
    if (!o.volume.have_dims) throw Error("--dims X Y Z is required with a VOLUME");
    if (!o.volume.have_type) throw Error("--type T is required with a VOLUME");
    if (o.scenes.empty()) throw Error("--iso V (or --iso-list) is required with a VOLUME");
  } else if (volume_flags) {
    throw Error("--dims, --type, --spacing and --rescale describe a VOLUME file, but none is given");
  }
  return o;
}

bool is_file(const std::string &path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string dirname_of(const std::string &path) {
  size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

}  // namespace

// ../shared/data/<name> from the current directory, then from the
// repository two levels above the executable (<repo>/build/bin/isocast).
std::string find_shared_file(const std::string &name, std::vector<std::string> &tried) {
  std::string from_cwd = "../shared/data/" + name;
  tried.push_back(from_cwd);
  if (is_file(from_cwd)) return from_cwd;
  char exe[4096];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = '\0';
    std::string repo = dirname_of(dirname_of(dirname_of(exe)));
    std::string from_repo = (repo == "/" ? std::string() : repo) + "/../shared/data/" + name;
    tried.push_back(from_repo);
    if (is_file(from_repo)) return from_repo;
  }
  return "";
}

std::string find_default_volume(std::vector<std::string> &tried) {
  return find_shared_file(kDefaultVolume, tried);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

FrameMedians frame_medians(const isc_frame_stats *frames, size_t count) {
  auto of = [&](auto field) {
    std::vector<double> v(count);
    for (size_t i = 0; i < count; ++i) v[i] = double(field(frames[i]));
    return median(std::move(v));
  };
  FrameMedians m;
  m.total = of([](const isc_frame_stats &s) { return s.ms_total; });
  m.surface = of([](const isc_frame_stats &s) { return s.ms_surface; });
  m.polygon = of([](const isc_frame_stats &s) { return s.ms_polygon; });
  m.raycast = of([](const isc_frame_stats &s) { return s.ms_raycast; });
  m.polygons = of([](const isc_frame_stats &s) { return s.polygons; });
  m.rays_cast = of([](const isc_frame_stats &s) { return s.rays_cast; });
  m.ruled_out = of([](const isc_frame_stats &s) { return s.rays_ruled_out; });
  m.rays_hit = of([](const isc_frame_stats &s) { return s.rays_hit; });
  m.samples = of([](const isc_frame_stats &s) { return s.samples; });
  m.nodes_skipped = of([](const isc_frame_stats &s) { return s.nodes_skipped; });
  m.cells_tested = of([](const isc_frame_stats &s) { return s.cells_tested; });
  return m;
}

void print_volume_line(const VolumeSpec &v) {
  std::printf("volume: %s (%llux%llux%llu %s, spacing %g %g %g)\n", v.path.c_str(),
              (unsigned long long)v.dims[0], (unsigned long long)v.dims[1],
              (unsigned long long)v.dims[2], voxel_type_name(v.type), v.spacing[0],
              v.spacing[1], v.spacing[2]);
}

namespace {

struct Row {
  std::string scene;
  float iso = 0;
  isc_method method = ISC_METHOD_BRUTE;
  IsectMode isect;
  int frames = 0;
  double first_ms = 0;
  double same_view_ms = 0;  // the first counted frame: the warm-up's camera again
  FrameMedians med;  // over the counted frames
  double min_total = 0, max_total = 0;
  double vs_brute = NAN;  // NAN: brute not measured for this scene and isect
};

std::string read_cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, 10, "model name") == 0) {
      size_t colon = line.find(':');
      if (colon != std::string::npos) {
        size_t start = line.find_first_not_of(" \t", colon + 1);
        return start == std::string::npos ? "" : line.substr(start);
      }
    }
  }
  return "unknown";
}

std::string host_name() {
  char buf[256] = {0};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

}  // namespace

std::string count_text(double v) {
  if (v >= 1e9) return format("%.2fG", v / 1e9);
  if (v >= 1e6) return format("%.2fM", v / 1e6);
  if (v >= 1e4) return format("%.1fk", v / 1e3);
  return format("%.0f", v);
}

namespace {

void write_json(AtomicFile &file, const BenchOptions &o, const LoadedVolume &vol,
                const std::vector<Row> &rows, uint64_t memory_bytes) {
  JsonWriter j;
  j.begin_object();
  write_machine_json(j, o, vol, memory_bytes);
  j.key("size").inline_array().value(o.width).value(o.height).end_array();
  j.field("frames", o.frames).field("threads", o.threads).field("step", double(o.step));
  j.field("degrees_per_frame", o.degrees_per_frame);
  j.key("camera").begin_object();
  j.field("azimuth", o.azimuth).field("elevation", o.elevation);
  j.field("projection", o.ortho ? "ortho" : "perspective");
  if (!o.ortho) j.field("fovy", o.fovy);
  j.end_object();
  j.key("rows").begin_array();
  for (const Row &r : rows) {
    j.begin_object();
    j.field("scene", r.scene).field("iso", r.iso);
    j.field("method", method_name(r.method)).field("isect", isect_name(r.isect));
    j.field("frames", r.frames);
    j.key("median_ms").begin_object();
    j.field("total", r.med.total).field("raycast", r.med.raycast);
    j.field("polygon", r.med.polygon).field("surface", r.med.surface);
    j.end_object();
    j.field("min_ms_total", r.min_total).field("max_ms_total", r.max_total);
    j.field("first_frame_ms", r.first_ms);
    j.field("same_view_ms", r.same_view_ms);
    j.field("rays_cast", r.med.rays_cast).field("samples", r.med.samples);
    j.field("nodes_skipped", r.med.nodes_skipped).field("cells_tested", r.med.cells_tested);
    j.field("rays_hit", r.med.rays_hit);
    j.field("vs_brute", r.vs_brute);  // null when brute was not measured
    j.end_object();
  }
  j.end_array();
  j.end_object();
  std::string text = j.str();
  file.write(text.data(), text.size());
}

}  // namespace

void use_default_volume(BenchOptions &o) {
  std::vector<std::string> tried;
  o.volume.path = find_default_volume(tried);
  if (o.volume.path.empty()) {
    std::string where;
    for (const std::string &t : tried) where += (where.empty() ? "" : ", ") + t;
    throw Error(std::string("the default benchmark volume ../shared/data/") + kDefaultVolume +
                " was not found (tried " + where +
                "); pass one: isocast bench VOLUME.raw[.gz] --dims X Y Z --type T --iso V");
  }
  o.volume.dims[0] = 512, o.volume.dims[1] = 512, o.volume.dims[2] = 400;
  o.volume.have_dims = true;
  o.volume.type = VoxelType::UInt8;
  o.volume.have_type = true;
  if (o.scenes.empty()) o.scenes = {Scene{"bone", 83, {83}}, Scene{"skin", 40, {40}}};
}

void write_machine_json(JsonWriter &j, const BenchOptions &o, const LoadedVolume &vol,
                        uint64_t memory_bytes) {
  j.key("machine").begin_object();
  j.field("hostname", host_name()).field("cpu", read_cpu_model());
  j.field("cores", unsigned(std::thread::hardware_concurrency()));
  j.end_object();
  j.field("library_version", isc_version_string());
  j.key("volume").begin_object();
  j.field("path", o.volume.path);
  j.key("dims").inline_array();
  for (int a = 0; a < 3; ++a) j.value(o.volume.dims[a]);
  j.end_array();
  j.field("type", voxel_type_name(o.volume.type));
  j.key("spacing").inline_array();
  for (int a = 0; a < 3; ++a) j.value(o.volume.spacing[a]);
  j.end_array();
  j.field("read_ms", vol.read_ms).field("create_ms", vol.create_ms);
  j.field("prebuild", o.prebuild);
  j.field("voxel_bytes", uint64_t(vol.voxel_bytes())).field("memory_bytes", memory_bytes);
  j.end_object();
}

int run_bench(Args &args, const char *) {
  BenchOptions o = parse_bench_args(args);
  if (o.table1) return run_table1(o);
  if (!o.have_volume) {
    use_default_volume(o);
    std::printf("volume: %s (default: 512x512x400 uint8, spacing 1 1 1)\n", o.volume.path.c_str());
  } else {
    print_volume_line(o.volume);
  }
  std::unique_ptr<AtomicFile> json_file;
  if (!o.json.empty()) json_file = std::make_unique<AtomicFile>(o.json);

  LoadedVolume vol;
  load_volume(o.volume, o.prebuild ? ISC_VOLUME_PREBUILD : 0, vol);
  std::printf("read %.0f ms, isc_volume_create %.1f ms%s\n", vol.read_ms, vol.create_ms,
              o.prebuild ? " (with the min-max map prebuilt)" : "");
  std::printf("image %ux%u, %s, step %g, %d frames + 1 warm-up, %g deg/frame from "
              "azimuth %g, elevation %g\n",
              o.width, o.height, threads_text(o.threads).c_str(), double(o.step), o.frames,
              o.degrees_per_frame, o.azimuth, o.elevation);
  std::fflush(stdout);

  // One renderer per method, configured up front so a refused method or
  // parameter fails before any time is spent.
  const double aspect = double(o.width) / double(o.height);
  std::vector<RendererPtr> renderers;
  for (isc_method m : o.methods) {
    RendererPtr r(isc_renderer_create(o.width, o.height));
    if (!r) check(isc_last_status(), "cannot create the renderer", isc_last_error_message());
    isc_renderer *rr = r.get();
    check(isc_renderer_set_int(rr, ISC_PARAM_METHOD, m), rr,
          std::string("cannot use method ") + method_name(m));
    check(isc_renderer_set_int(rr, ISC_PARAM_THREADS, o.threads), rr, "cannot set --threads");
    check(isc_renderer_set_float(rr, ISC_PARAM_STEP, o.step), rr, "cannot set --step");
    if (o.have_node)
      check(isc_renderer_set_int(rr, ISC_PARAM_MINMAX_NODE, o.node), rr, "cannot set --node");
    if (o.have_beta)
      check(isc_renderer_set_float(rr, ISC_PARAM_MINMAX_BETA, o.beta), rr, "cannot set --beta");
    const float bg[4] = {0, 0, 0, 1};
    check(isc_renderer_set_background(rr, bg), rr, "cannot set the background");
    for (const IsectMode &im : o.isects) set_isect(rr, im);  // validate every mode now
    renderers.push_back(std::move(r));
  }

  std::vector<uint8_t> rgba(size_t(o.width) * o.height * 4);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba.data();
  fb.rgba_pitch = size_t(o.width) * 4;

  auto render_at = [&](isc_renderer *rr, double azimuth, isc_frame_stats &st) {
    CameraSetup cs = orbit_camera(vol.box, azimuth, o.elevation, o.fovy, aspect, o.ortho);
    isc_camera cam;
    check(make_camera(cs, aspect, &cam), "cannot build the orbit camera");
    check(isc_renderer_set_camera(rr, &cam), rr, "cannot set the camera");
    isc_frame_stats_init(&st);
    check(isc_renderer_render(rr, vol.handle.get(), &fb, &st), rr, "render failed");
  };

  std::vector<Row> rows;
  for (const Scene &scene : o.scenes) {
    for (size_t mi = 0; mi < o.methods.size(); ++mi) {
      isc_renderer *rr = renderers[mi].get();
      isc_isosurface surf = {scene.iso, {1.0f, 0.94f, 0.86f, 1.0f}};
      check(isc_renderer_set_isosurfaces(rr, &surf, 1), rr, "cannot set the isosurface");
      for (const IsectMode &im : o.isects) {
        set_isect(rr, im);
        Row row;
        row.scene = scene.name;
        row.iso = scene.iso;
        row.method = o.methods[mi];
        row.isect = im;
        row.frames = o.frames;
        isc_frame_stats st;
        render_at(rr, o.azimuth, st);
        row.first_ms = st.ms_total;
        std::vector<isc_frame_stats> frames(size_t(o.frames));
        for (int f = 0; f < o.frames; ++f)
          render_at(rr, o.azimuth + o.degrees_per_frame * f, frames[size_t(f)]);
        row.same_view_ms = frames.front().ms_total;
        row.med = frame_medians(frames.data(), frames.size());
        const auto [lo, hi] = std::minmax_element(
            frames.begin(), frames.end(), [](const isc_frame_stats &a, const isc_frame_stats &b) {
              return a.ms_total < b.ms_total;
            });
        row.min_total = lo->ms_total;
        row.max_total = hi->ms_total;
        rows.push_back(row);
      }
    }
  }
  // "vs brute": the brute row of the same scene and intersection mode.
  for (Row &r : rows)
    for (const Row &b : rows)
      if (b.method == ISC_METHOD_BRUTE && b.scene == r.scene && b.iso == r.iso &&
          isect_name(b.isect) == isect_name(r.isect) && r.med.total > 0)
        r.vs_brute = b.med.total / r.med.total;

  TextTable table({"scene", "iso", "method", "isect", "first ms", "same view", "median ms", "min", "max",
                   "raycast", "polygon", "surface", "rays", "samples", "cells", "skipped",
                   "vs brute"},
                  {false, true, false, false, true, true, true, true, true, true, true, true, true,
                   true, true, true, true});
  for (const Row &r : rows)
    table.add_row({r.scene, json_number(r.iso), method_name(r.method), isect_name(r.isect),
                   format("%.2f", r.first_ms), format("%.2f", r.same_view_ms),
                   format("%.2f", r.med.total),
                   format("%.2f", r.min_total), format("%.2f", r.max_total),
                   format("%.2f", r.med.raycast), format("%.2f", r.med.polygon),
                   format("%.2f", r.med.surface), count_text(r.med.rays_cast),
                   count_text(r.med.samples), count_text(r.med.cells_tested),
                   count_text(r.med.nodes_skipped),
                   std::isnan(r.vs_brute) ? "-" : format("%.1fx", r.vs_brute)});
  std::printf("\n%s\n", table.str().c_str());

  const uint64_t memory = isc_volume_memory_bytes(vol.handle.get());
  const double voxel_bytes = double(vol.voxel_bytes());
  std::printf("isc_volume_memory_bytes: %llu (%.2f%% of the %.0f voxel bytes; the voxels "
              "themselves are the caller's, zero-copy)\n",
              (unsigned long long)memory, voxel_bytes > 0 ? 100.0 * double(memory) / voxel_bytes : 0.0,
              voxel_bytes);

  if (json_file) {
    write_json(*json_file, o, vol, rows, memory);
    json_file->commit();
    std::printf("json: %s\n", o.json.c_str());
  }
  return 0;
}

}  // namespace iscli
