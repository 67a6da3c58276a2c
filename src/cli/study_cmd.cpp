// `isocast study`: what each speed/accuracy knob costs and buys. Every
// setting renders the same turntable of each scene; its frames are compared
// pixel by pixel with a reference rendering of the same views (exact
// intersection, minmax): depth error where both hit, holes and extras,
// PSNR. Writes OUT/study.csv and the Pareto charts; the scaling and memory
// part is study_scaling.cpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "bench_common.h"
#include "cli_common.h"
#include "commands.h"
#include "error.h"
#include "orbit.h"
#include "study.h"
#include "study_volumes.h"
#include "table.h"

namespace iscli {

const char *const kStudyHelp =
    "usage: isocast study [options]\n"
    "\n"
    "Measures the speed/accuracy trade (docs/results.md, \"Speed against accuracy\").\n"
    "Each setting of a grid (intersection mode x step under minmax, min-max node\n"
    "sizes, the methods, and for isbs-full the bounding-surface margin, block size\n"
    "and the rotation between frames) renders a turntable of each scene: frame 0,\n"
    "then --frames frames each turned D degrees about the screen's y and x axes\n"
    "(D = 5 unless the setting says otherwise). Frames 1..N are compared with the\n"
    "reference of the same views (exact intersection, minmax): depth error in\n"
    "voxels along the ray where both hit (mean, 99th percentile, max), holes\n"
    "(reference hit, setting missed) and extras (the reverse) as fractions of the\n"
    "reference's hit pixels, and PSNR of the RGB image. Time is the median of the\n"
    "library's ms_total over frames 1..N. The settings of a rotation render side by\n"
    "side, each with its own renderer: view by view every one renders in turn, so\n"
    "the machine's load falls on all alike; the default renders twice (the repeat\n"
    "row: how far two medians of one setting fall apart). On the Pareto fronts\n"
    "(among settings of the same rotation) times within the largest spread of the\n"
    "two (at least 2%) count as equal.\n"
    "\n"
    "Scenes: hip_bone, hip_skin, hip_skin+bone (../shared/data/vhm_hip_ct8: 83,\n"
    "40, skin at 30% over bone), head_bone, head_skin (../shared/data/vhf_head_ct:\n"
    "400 and -500 HU), ml64, ml256 (Marschner-Lobb, isovalue 0.5), shell (a\n"
    "spherical shell one voxel thick, 128^3). Scenes whose file is missing are\n"
    "skipped with a note.\n"
    "\n"
    "  --quick               smoke run: fewer settings, frames and scenes, 128x128\n"
    "  --out DIR             output directory (default out/study)\n"
    "  --scenes A,B,...      the scenes to run (default all; --quick: head_bone,\n"
    "                        head_skin, ml64, shell)\n"
    "  --size WxH            image size (default 256x256; --quick 128x128)\n"
    "  --frames N            frames after frame 0 (default 12; --quick 3)\n"
    "  --threads N           worker threads (default 2)\n"
    "  --accuracy-only       only the settings grid (study.csv, Pareto charts)\n"
    "  --scaling-only        only scaling, memory and isovalue change\n"
    "  --no-charts           write the chart data and gnuplot scripts, do not run gnuplot\n"
    "\n"
    "The scaling part (vhm_hip_ct8 bone 83; --quick: vhf_head_ct bone 400) renders\n"
    "brute, minmax and isbs-full with the library's defaults at 1 and 2 threads\n"
    "(alternating frame by frame): 5 frames after frame 0 (--quick 2) at 128^2 to\n"
    "1024^2 (--quick 128^2, 256^2), then at 256^2 with the CT resampled from\n"
    "128x128x100 to its native 512x512x400 over the same world box, with the\n"
    "least-squares growth exponents of time against pixels and voxels; memory per\n"
    "structure (isc_volume_memory_bytes as each is built, isc_renderer_memory_bytes)\n"
    "for the uint8 hip and the int16 head; and the time from isc_renderer_set_\n"
    "isosurfaces to the new image (7 changes between bone and skin, 256^2 and\n"
    "512^2), beside the first frame of a fresh volume. --size and --frames apply\n"
    "to the accuracy grid only.\n"
    "\n"
    "Outputs in DIR: study.csv (one row per scene x setting), pareto_depth.png and\n"
    "pareto_holes.png (time against the 99th-percentile depth error and against the\n"
    "hole fraction, one series per intersection mode), and from the scaling part\n"
    "scaling.csv, memory.csv, iso_change.csv with their charts. Charts need gnuplot\n"
    "(Debian's gnuplot-nox); each chart's data (.dat) and script (.gp) are kept.\n";

namespace {

// ---- scenes ----

struct SceneDef {
  const char *name;
  const char *volume;
  std::vector<float> isos;  // several: all but the last at 30% opacity
};

const std::vector<SceneDef> &scene_defs() {
  static const std::vector<SceneDef> defs = {
      {"hip_bone", "vhm_hip_ct8", {83}},      {"hip_skin", "vhm_hip_ct8", {40}},
      {"hip_skin+bone", "vhm_hip_ct8", {40, 83}}, {"head_bone", "vhf_head_ct", {400}},
      {"head_skin", "vhf_head_ct", {-500}},   {"ml64", "ml64", {0.5f}},
      {"ml256", "ml256", {0.5f}},             {"shell", "shell128", {0.5f}},
  };
  return defs;
}

const SceneDef &find_scene(const std::string &name) {
  for (const SceneDef &d : scene_defs())
    if (name == d.name) return d;
  std::string all;
  for (const SceneDef &d : scene_defs()) all += std::string(all.empty() ? "" : ", ") + d.name;
  throw Error("--scenes: unknown scene '" + name + "' (expected " + all + ")");
}

std::vector<isc_isosurface> surfaces_of(const SceneDef &d) {
  std::vector<isc_isosurface> out;
  for (size_t i = 0; i < d.isos.size(); ++i) {
    isc_isosurface s;
    s.value = d.isos[i];
    const bool last = i + 1 == d.isos.size();
    // Skin-like over bone-like, as bench --table1's skin+bone.
    const float skin[4] = {0.95f, 0.75f, 0.65f, 0.3f}, bone[4] = {1.0f, 1.0f, 0.92f, 1.0f};
    for (int c = 0; c < 4; ++c) s.rgba[c] = d.isos.size() > 1 && !last ? skin[c] : bone[c];
    out.push_back(s);
  }
  return out;
}

// ---- settings ----

struct Setting {
  // mode-step, default, node, method, isbs-margin, isbs-block, isbs-mode,
  // isbs-rotation, repeat (the default again: the noise control)
  std::string group;
  isc_method method = ISC_METHOD_MINMAX;
  IsectMode isect;
  float step = 1;
  int node = 8;
  float margin = 4;
  int block = 2;
  double rotation = 5;  // degrees per frame about each screen axis
  bool is_default = false;
};

bool uses_bsurf(isc_method m) { return m == ISC_METHOD_ISBS || m == ISC_METHOD_ISBS_FULL; }

std::string setting_label(const Setting &s) {
  std::string t = std::string(method_name(s.method)) + " " + isect_name(s.isect);
  if (s.isect.mode != ISC_INTERSECT_EXACT) t += format(" step %g", double(s.step));
  t += format(" node %d", s.node);
  if (uses_bsurf(s.method)) t += format(" margin %g block %d", double(s.margin), s.block);
  t += format(" rot %g", s.rotation);
  return t;
}

double param_default(isc_param p) {
  double lo, hi, def;
  int is_float;
  check(isc_param_bounds(p, &lo, &hi, &def, &is_float), "isc_param_bounds");
  return def;
}

// The library's shipped defaults, read from the library itself.
Setting default_setting() {
  Setting s;
  s.method = isc_method(int(param_default(ISC_PARAM_METHOD)));
  s.isect.mode = isc_intersect(int(param_default(ISC_PARAM_INTERSECT)));
  s.isect.secant_steps = int(param_default(ISC_PARAM_SECANT_STEPS));
  s.step = float(param_default(ISC_PARAM_STEP));
  s.node = int(param_default(ISC_PARAM_MINMAX_NODE));
  s.margin = float(param_default(ISC_PARAM_BSURF_MARGIN));
  s.block = int(param_default(ISC_PARAM_BSURF_BLOCK));
  s.is_default = true;
  return s;
}

bool same_setting(const Setting &a, const Setting &b) {
  bool same_isect = a.isect.mode == b.isect.mode &&
                    (a.isect.mode != ISC_INTERSECT_SECANT ||
                     a.isect.secant_steps == b.isect.secant_steps);
  bool step_matters = a.isect.mode != ISC_INTERSECT_EXACT;
  bool bsurf = uses_bsurf(a.method);
  return a.method == b.method && same_isect && (!step_matters || a.step == b.step) &&
         a.node == b.node && (!bsurf || (a.margin == b.margin && a.block == b.block)) &&
         (!bsurf || a.rotation == b.rotation);
}

std::vector<IsectMode> sampled_modes(bool quick) {
  std::vector<IsectMode> m;
  m.push_back(IsectMode{ISC_INTERSECT_SAMPLE, 2});
  m.push_back(IsectMode{ISC_INTERSECT_LINEAR, 2});
  for (int k = 1; k <= 4; ++k)
    if (!quick || k == 2) m.push_back(IsectMode{ISC_INTERSECT_SECANT, k});
  return m;
}

std::vector<Setting> make_grid(bool quick) {
  const Setting def = default_setting();
  std::vector<Setting> grid;
  auto add = [&](Setting s, const std::string &group) {
    s.group = group;
    s.is_default = same_setting(s, def);
    for (const Setting &g : grid)
      if (same_setting(g, s)) return;
    grid.push_back(s);
  };
  Setting base = def;
  base.method = ISC_METHOD_MINMAX;
  const std::vector<float> steps =
      quick ? std::vector<float>{0.5f, 1, 2} : std::vector<float>{0.25f, 0.5f, 1, 1.5f, 2};
  for (const IsectMode &m : sampled_modes(quick))
    for (float st : steps) {
      Setting s = base;
      s.isect = m;
      s.step = st;
      add(s, "mode-step");
    }
  Setting exact = base;
  exact.isect = IsectMode{ISC_INTERSECT_EXACT, 2};
  add(exact, "mode-step");
  add(def, "default");
  if (!quick)
    for (int node : {2, 8, 16}) {
      Setting s = def;
      s.node = node;
      add(s, "node");
    }
  for (isc_method m : {ISC_METHOD_BRUTE, ISC_METHOD_PARC, ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL}) {
    if (quick && m != ISC_METHOD_ISBS_FULL && m != ISC_METHOD_BRUTE) continue;
    Setting s = def;
    s.method = m;
    add(s, "method");
  }
  Setting full = def;
  full.method = ISC_METHOD_ISBS_FULL;
  if (!quick) {
    for (float margin : {0.0f, 1.0f, 2.0f, 8.0f}) {
      Setting s = full;
      s.margin = margin;
      add(s, "isbs-margin");
    }
    for (int block : {1, 4}) {
      Setting s = full;
      s.block = block;
      add(s, "isbs-block");
    }
    for (const IsectMode &m : sampled_modes(false)) {
      Setting s = full;
      s.isect = m;
      add(s, "isbs-mode");
    }
    Setting s = full;
    s.isect = IsectMode{ISC_INTERSECT_EXACT, 2};
    add(s, "isbs-mode");
  }
  for (double rot : quick ? std::vector<double>{45} : std::vector<double>{20, 45}) {
    Setting s = full;
    s.rotation = rot;
    add(s, "isbs-rotation");
  }
  // The default once more, on a renderer of its own: how far two
  // measurements of one setting differ in the same run.
  Setting repeat = def;
  repeat.group = "repeat";
  repeat.is_default = false;
  grid.push_back(repeat);
  return grid;
}

// ---- rendering ----

RendererPtr make_study_renderer(const StudyOptions &o, const Setting &s,
                                const std::vector<isc_isosurface> &surfs) {
  RendererPtr r(isc_renderer_create(o.width, o.height));
  if (!r) check(isc_last_status(), "cannot create the renderer", isc_last_error_message());
  isc_renderer *rr = r.get();
  check(isc_renderer_set_int(rr, ISC_PARAM_METHOD, s.method), rr, "method");
  check(isc_renderer_set_int(rr, ISC_PARAM_THREADS, o.threads), rr, "--threads");
  check(isc_renderer_set_float(rr, ISC_PARAM_STEP, s.step), rr, "step");
  set_isect(rr, s.isect);
  check(isc_renderer_set_int(rr, ISC_PARAM_MINMAX_NODE, s.node), rr, "node");
  check(isc_renderer_set_float(rr, ISC_PARAM_BSURF_MARGIN, s.margin), rr, "margin");
  check(isc_renderer_set_int(rr, ISC_PARAM_BSURF_BLOCK, s.block), rr, "block");
  const float bg[4] = {0, 0, 0, 1};
  check(isc_renderer_set_background(rr, bg), rr, "background");
  check(isc_renderer_set_isosurfaces(rr, surfs.data(), uint32_t(surfs.size())), rr,
        "isosurfaces");
  return r;
}

// One renderer's output buffers.
struct Frame {
  std::vector<uint8_t> rgba;
  std::vector<float> depth;  // linear eye depth, +inf: no surface
  isc_frame_stats stats;
};

void render_frame(isc_renderer *r, const StudyVolume &vol, const isc_camera &cam, uint32_t width,
                  Frame &out) {
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = out.rgba.data();
  fb.rgba_pitch = size_t(width) * 4;
  fb.depth = out.depth.data();
  fb.depth_pitch = size_t(width) * 4;
  fb.depth_mode = ISC_DEPTH_EYE;
  check(isc_renderer_set_camera(r, &cam), r, "camera");
  isc_frame_stats_init(&out.stats);
  check(isc_renderer_render(r, vol.handle.get(), &fb, &out.stats), r, "render");
}

// ---- comparison ----

struct Metrics {
  double median_ms = 0, min_ms = 0, max_ms = 0, median_raycast_ms = 0;
  double err_mean = 0, err_p99 = 0, err_max = 0;  // voxels along the ray
  uint64_t both_hit = 0, ref_hit = 0, holes = 0, extras = 0, pixels = 0;
  double psnr = 0;  // dB, +inf when identical
  int full_frames = 0;
  double hole_fraction() const { return ref_hit ? double(holes) / double(ref_hit) : 0; }
  double extra_fraction() const { return ref_hit ? double(extras) / double(ref_hit) : 0; }
};

// Ray length per unit of eye depth at each pixel centre: the eye depth is
// measured along the view axis, the error along the ray.
std::vector<double> ray_factors(const StudyOptions &o) {
  const double fovy = 30 * 3.14159265358979323846 / 180;
  const double ty = std::tan(fovy / 2), tx = ty * double(o.width) / double(o.height);
  std::vector<double> f(size_t(o.width) * o.height);
  for (uint32_t y = 0; y < o.height; ++y)
    for (uint32_t x = 0; x < o.width; ++x) {
      double nx = (2 * (x + 0.5) / o.width - 1) * tx, ny = (1 - 2 * (y + 0.5) / o.height) * ty;
      f[size_t(y) * o.width + x] = std::sqrt(1 + nx * nx + ny * ny);
    }
  return f;
}

// A setting's frames compared with the reference's, one frame at a time.
struct Comparison {
  Metrics m;
  std::vector<float> errs;  // per pixel both hit, over all counted frames
  std::vector<double> totals, raycasts;
  double sq = 0;
  uint64_t channels = 0;

  void add(const Frame &t, const Frame &r, const std::vector<double> &factor, double voxel) {
    totals.push_back(t.stats.ms_total);
    raycasts.push_back(t.stats.ms_raycast);
    m.full_frames += t.stats.full_frame ? 1 : 0;
    for (size_t i = 0; i < t.depth.size(); ++i) {
      const bool th = std::isfinite(t.depth[i]), rh = std::isfinite(r.depth[i]);
      m.ref_hit += rh;
      if (th && rh) {
        ++m.both_hit;
        errs.push_back(
            float(std::fabs(double(t.depth[i]) - double(r.depth[i])) * factor[i] / voxel));
      } else if (rh) {
        ++m.holes;
      } else if (th) {
        ++m.extras;
      }
      for (int c = 0; c < 3; ++c) {
        double d = double(t.rgba[4 * i + c]) - double(r.rgba[4 * i + c]);
        sq += d * d;
      }
      channels += 3;
    }
    m.pixels += t.depth.size();
  }

  Metrics finish() {
    m.median_ms = median(totals);
    m.min_ms = totals.empty() ? 0 : *std::min_element(totals.begin(), totals.end());
    m.max_ms = totals.empty() ? 0 : *std::max_element(totals.begin(), totals.end());
    m.median_raycast_ms = median(raycasts);
    if (!errs.empty()) {
      double sum = 0;
      for (float e : errs) sum += e;
      m.err_mean = sum / double(errs.size());
      m.err_max = *std::max_element(errs.begin(), errs.end());
      size_t k = size_t(std::ceil(0.99 * double(errs.size()))) - 1;
      std::nth_element(errs.begin(), errs.begin() + long(k), errs.end());
      m.err_p99 = errs[k];
    }
    const double mse = channels ? sq / double(channels) : 0;
    m.psnr = mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : INFINITY;
    std::vector<float>().swap(errs);
    return m;
  }
};

// The settings of one rotation on one scene, measured side by side: each
// has its own renderer (so isbs sees its own previous frame), and view by
// view every renderer renders in turn, starting one further along each
// view, so the machine's drifts and bursts fall on all of them alike.
std::vector<Metrics> measure_group(const StudyOptions &o, const StudyVolume &vol,
                                   const std::vector<Setting> &settings, const Setting &ref_setting,
                                   const std::vector<isc_isosurface> &surfs,
                                   const std::vector<isc_camera> &views,
                                   const std::vector<double> &factor) {
  const size_t pixels = size_t(o.width) * o.height, n = settings.size();
  auto frame = [&] {
    Frame f;
    f.rgba.resize(pixels * 4);
    f.depth.resize(pixels);
    return f;
  };
  RendererPtr ref = make_study_renderer(o, ref_setting, surfs);
  std::vector<RendererPtr> renderers;
  for (const Setting &s : settings) renderers.push_back(make_study_renderer(o, s, surfs));
  std::vector<Comparison> cmp(n);
  Frame ref_frame = frame(), test = frame();
  for (size_t f = 0; f < views.size(); ++f) {
    render_frame(ref.get(), vol, views[f], o.width, ref_frame);
    for (size_t k = 0; k < n; ++k) {
      const size_t s = (k + f) % n;
      render_frame(renderers[s].get(), vol, views[f], o.width, test);
      // Frame 0 (a full frame for isbs, and the one that builds what the
      // volume lazily builds) is not counted.
      if (f > 0) cmp[s].add(test, ref_frame, factor, vol.voxel_size());
    }
  }
  std::vector<Metrics> out;
  for (Comparison &c : cmp) out.push_back(c.finish());
  return out;
}

struct Result {
  std::string scene;
  const SceneDef *def = nullptr;
  Setting setting;
  Metrics m;
  bool pareto_depth = false, pareto_holes = false, pareto_joint = false;
};

// Two medians of one setting differ by a few percent within one run (the
// "repeat" row measures it): times closer than the largest such spread of
// the run, and never closer than this, count as equal.
constexpr double kMinTimeTolerance = 0.02;

// a dominates b: no worse in every objective and better in one; the first
// objective is the time, compared with the tolerance, the others (errors)
// exactly.
bool dominates(const std::vector<double> &a, const std::vector<double> &b, double tol) {
  if (a[0] > b[0] * (1 + tol)) return false;
  bool better = a[0] < b[0] * (1 - tol);
  for (size_t i = 1; i < a.size(); ++i) {
    if (a[i] > b[i]) return false;
    if (a[i] < b[i]) better = true;
  }
  return better;
}

// The fronts among one scene's settings that render the same views (the
// same rotation between frames: other views cost other times): time
// against the p99 depth error, against the hole fraction, and jointly
// against every accuracy figure the study reports (mean, p99 and max
// depth error, holes, extras), so a setting that differs from the
// reference anywhere cannot dominate one that does not. The repeat row
// takes no part.
void mark_pareto(std::vector<Result> &rows, size_t begin, size_t end, double tol) {
  auto objectives = [](const Result &r, int which) {
    const Metrics &m = r.m;
    if (which == 0) return std::vector<double>{m.median_ms, m.err_p99};
    if (which == 1) return std::vector<double>{m.median_ms, m.hole_fraction()};
    return std::vector<double>{m.median_ms, m.err_mean, m.err_p99, m.err_max,
                               m.hole_fraction(), m.extra_fraction()};
  };
  for (int which = 0; which < 3; ++which)
    for (size_t i = begin; i < end; ++i) {
      bool front = rows[i].setting.group != "repeat";
      for (size_t j = begin; j < end && front; ++j)
        if (j != i && rows[j].setting.group != "repeat" &&
            rows[j].setting.rotation == rows[i].setting.rotation &&
            dominates(objectives(rows[j], which), objectives(rows[i], which), tol))
          front = false;
      (which == 0 ? rows[i].pareto_depth : which == 1 ? rows[i].pareto_holes : rows[i].pareto_joint) =
          front;
    }
}

// |repeat - default| / default of one scene's rows, NaN without both.
double repeat_spread(const std::vector<Result> &rows, size_t begin, size_t end) {
  double def = NAN, rep = NAN;
  for (size_t i = begin; i < end; ++i) {
    if (rows[i].setting.is_default) def = rows[i].m.median_ms;
    if (rows[i].setting.group == "repeat") rep = rows[i].m.median_ms;
  }
  return std::fabs(rep - def) / def;
}

// ---- output ----

std::string iso_text(const SceneDef &d) {
  std::string t;
  for (float v : d.isos) t += (t.empty() ? "" : "+") + csv_number(v);
  return t;
}

void write_csv(const std::string &path, const StudyOptions &o, const std::vector<Result> &rows) {
  std::ofstream f(path);
  if (!f) throw Error("cannot write " + path);
  f << "scene,volume,isovalues,group,method,isect,step,node,bsurf_margin,bsurf_block,"
       "rotation_deg,frames,width,height,threads,median_ms,min_ms,max_ms,median_raycast_ms,"
       "full_frames,depth_err_mean_vox,depth_err_p99_vox,depth_err_max_vox,both_hit_pixels,"
       "ref_hit_pixels,holes,extras,hole_fraction,extra_fraction,psnr_db,pareto_depth,"
       "pareto_holes,pareto_joint,is_default\n";
  for (const Result &r : rows) {
    const Setting &s = r.setting;
    const Metrics &m = r.m;
    f << r.scene << "," << r.def->volume << "," << iso_text(*r.def) << "," << s.group << ","
      << method_name(s.method) << "," << isect_name(s.isect) << ","
      << (s.isect.mode == ISC_INTERSECT_EXACT ? "" : csv_number(s.step)) << "," << s.node << ","
      << (uses_bsurf(s.method) ? csv_number(s.margin) : "") << ","
      << (uses_bsurf(s.method) ? std::to_string(s.block) : "") << "," << csv_number(s.rotation) << ","
      << o.frames << "," << o.width << "," << o.height << "," << o.threads << ","
      << csv_number(m.median_ms) << "," << csv_number(m.min_ms) << "," << csv_number(m.max_ms) << ","
      << csv_number(m.median_raycast_ms) << "," << m.full_frames << "," << csv_number(m.err_mean) << ","
      << csv_number(m.err_p99) << "," << csv_number(m.err_max) << "," << m.both_hit << "," << m.ref_hit << ","
      << m.holes << "," << m.extras << "," << csv_number(m.hole_fraction()) << ","
      << csv_number(m.extra_fraction()) << "," << csv_number(m.psnr) << "," << int(r.pareto_depth) << ","
      << int(r.pareto_holes) << "," << int(r.pareto_joint) << "," << int(s.is_default) << "\n";
  }
  if (!f.flush()) throw Error("cannot write " + path);
}

// Log axes cannot show zero: an exact match is drawn at this floor.
constexpr double kErrFloor = 1e-4, kHoleFloor = 1e-6;

// The series a row is drawn in: one per intersection mode (minmax, joined
// in step order), the isbs-full modes at step 1 as one, the rest as points;
// the shipped default also on its own, drawn last so it sits on top.
std::vector<std::string> series_names(const Setting &s) {
  std::vector<std::string> names;
  if (s.group == "mode-step") names.push_back(isect_name(s.isect));
  else if (s.group == "isbs-mode") names.push_back("isbs-full, each mode");
  else if (!s.is_default && s.group != "repeat") names.push_back("other settings");
  if (s.is_default) names.push_back("shipped default");
  return names;
}

void draw_pareto(const StudyOptions &o, const std::vector<Result> &rows,
                 const std::vector<std::string> &scenes) {
  for (int which = 0; which < 2; ++which) {
    Chart c;
    c.name = which == 0 ? "pareto_depth" : "pareto_holes";
    c.title = which == 0 ? "Frame time against the 99th-percentile depth error (voxels; "
                           "exact = 1e-4)"
                         : "Frame time against the hole fraction (of reference hits; none = 1e-6)";
    c.columns = std::min<int>(4, int(scenes.size()));
    for (const std::string &sc : scenes) {
      ChartPanel p;
      p.title = sc + format(" (%ux%u)", o.width, o.height);
      p.xlabel = "median frame time (ms)";
      p.ylabel = which == 0 ? "p99 depth error (voxels)" : "hole fraction";
      p.logx = true;
      p.logy = true;
      std::map<std::string, size_t> index;
      for (const Result &r : rows) {
        if (r.scene != sc) continue;
        double y = which == 0 ? std::max(r.m.err_p99, kErrFloor)
                              : std::max(r.m.hole_fraction(), kHoleFloor);
        for (const std::string &name : series_names(r.setting)) {
          if (!index.count(name)) {
            index[name] = p.series.size();
            ChartSeries s;
            s.name = name;
            s.lines = r.setting.group == "mode-step" && name != "shipped default";
            p.series.push_back(s);
          }
          p.series[index[name]].points.push_back({r.m.median_ms, y});
        }
      }
      std::stable_sort(p.series.begin(), p.series.end(), [](const ChartSeries &a, const ChartSeries &b) {
        return a.name != "shipped default" && b.name == "shipped default";
      });
      c.panels.push_back(p);
    }
    std::string png = write_chart(o.out_dir, c, o.charts);
    if (!png.empty()) std::printf("wrote %s\n", png.c_str());
  }
}

void print_scene_table(const std::vector<Result> &rows, size_t begin, size_t end) {
  TextTable t({"setting", "ms", "p99 err", "max err", "holes", "extras", "PSNR", "front"},
              {false, true, true, true, true, true, true, false});
  for (size_t i = begin; i < end; ++i) {
    const Result &r = rows[i];
    t.add_row({setting_label(r.setting) + (r.setting.is_default           ? " [default]"
                                           : r.setting.group == "repeat" ? " [repeat]"
                                                                         : ""),
           format("%.2f", r.m.median_ms), format("%.4f", r.m.err_p99), format("%.3f", r.m.err_max),
           format("%.4f%%", 100 * r.m.hole_fraction()), format("%.4f%%", 100 * r.m.extra_fraction()),
           std::isinf(r.m.psnr) ? "inf" : format("%.1f", r.m.psnr),
           std::string(r.pareto_depth ? "d" : "-") + (r.pareto_holes ? "h" : "-") +
               (r.pareto_joint ? "j" : "-")});
  }
  std::fputs(t.str().c_str(), stdout);
}

}  // namespace

std::string csv_number(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  return format("%.6g", v);
}

void run_study_accuracy(const StudyOptions &o) {
  std::vector<std::string> scenes = o.scenes;
  if (scenes.empty()) {
    if (o.quick) scenes = {"head_bone", "head_skin", "ml64", "shell"};
    else
      for (const SceneDef &d : scene_defs()) scenes.push_back(d.name);
  }
  for (const std::string &s : scenes) find_scene(s);
  const std::vector<Setting> grid = make_grid(o.quick);
  const std::vector<double> factor = ray_factors(o);
  const double aspect = double(o.width) / double(o.height);
  std::printf("study: %zu settings x %zu scenes, %ux%u, %d frames after frame 0, %d threads\n",
              grid.size(), scenes.size(), o.width, o.height, o.frames, o.threads);
  std::printf("default (library): %s\n", setting_label(default_setting()).c_str());

  std::vector<Result> rows;
  std::vector<std::string> done;
  std::vector<std::pair<size_t, size_t>> spans;  // each scene's rows
  std::vector<double> voxel_sizes;
  std::unique_ptr<StudyVolume> vol;
  for (const std::string &sc : scenes) {
    const SceneDef &def = find_scene(sc);
    if (!vol || vol->name != def.volume) {
      vol.reset();  // one volume in memory at a time
      auto v = std::make_unique<StudyVolume>();
      std::string why;
      if (!load_study_volume(def.volume, *v, why)) {
        std::printf("\nscene %s: skipped: %s\n", sc.c_str(), why.c_str());
        continue;
      }
      vol = std::move(v);
      std::printf("\nvolume %s: %s (%llux%llux%llu, %.0f ms)\n", vol->name.c_str(),
                  vol->source.c_str(), (unsigned long long)vol->data.dims[0],
                  (unsigned long long)vol->data.dims[1], (unsigned long long)vol->data.dims[2],
                  vol->load_ms);
    }
    const std::vector<isc_isosurface> surfs = surfaces_of(def);
    Setting ref_setting = default_setting();
    ref_setting.method = ISC_METHOD_MINMAX;
    ref_setting.isect = IsectMode{ISC_INTERSECT_EXACT, 2};
    ref_setting.step = 0.25f;
    std::map<double, std::vector<size_t>> by_rotation;  // grid indices
    for (size_t i = 0; i < grid.size(); ++i) by_rotation[grid[i].rotation].push_back(i);
    const size_t begin = rows.size();
    rows.resize(begin + grid.size());
    for (const auto &group : by_rotation) {
      std::vector<Setting> settings;
      for (size_t i : group.second) settings.push_back(grid[i]);
      const std::vector<isc_camera> views =
          study_turntable(vol->box, group.first, o.frames, aspect);
      std::vector<Metrics> m =
          measure_group(o, *vol, settings, ref_setting, surfs, views, factor);
      for (size_t k = 0; k < group.second.size(); ++k) {
        Result &r = rows[begin + group.second[k]];
        r.scene = sc;
        r.def = &def;
        r.setting = settings[k];
        r.m = m[k];
      }
    }
    spans.push_back({begin, rows.size()});
    voxel_sizes.push_back(vol->voxel_size());
    std::printf("scene %s: %zu settings measured\n", sc.c_str(), grid.size());
    std::fflush(stdout);
    done.push_back(sc);
  }
  if (rows.empty()) throw Error("study: no scene could be run (see the notes above)");
  double tol = kMinTimeTolerance;
  for (const auto &sp : spans) {
    const double spread = repeat_spread(rows, sp.first, sp.second);
    if (spread > tol) tol = spread;
  }
  for (size_t k = 0; k < spans.size(); ++k) {
    const size_t begin = spans[k].first, end = spans[k].second;
    mark_pareto(rows, begin, end, tol);
    const Result &first = rows[begin];
    std::printf("\nscene %s (isovalues %s; depth errors in voxels of %g; front: d = time x p99 "
                "error, h = time x holes, j = time x every error figure; among settings of the "
                "same rotation, times within %.1f%% equal)\n",
                first.scene.c_str(), iso_text(*first.def).c_str(), voxel_sizes[k], 100 * tol);
    print_scene_table(rows, begin, end);
    std::printf("the default measured twice: %.1f%% apart\n",
                100 * repeat_spread(rows, begin, end));
  }
  std::printf("\ntimes within %.1f%% count as equal on the fronts: the largest spread of the "
              "default measured twice (at least %.0f%%)\n",
              100 * tol, 100 * kMinTimeTolerance);
  write_csv(o.out_dir + "/study.csv", o, rows);
  std::printf("\nwrote %s/study.csv (%zu rows)\n", o.out_dir.c_str(), rows.size());
  draw_pareto(o, rows, done);

  // The targets for the shipped default on the two CT volumes.
  std::printf("\nshipped default against the targets (p99 <= 0.05 voxel, holes <= 0.01%%, on "
              "the front):\n");
  for (const Result &r : rows) {
    if (!r.setting.is_default) continue;
    std::printf("  %-14s p99 %.4f  holes %.4f%%  front(time x p99) %s  front(time x holes) %s  "
                "front(joint) %s\n",
                r.scene.c_str(), r.m.err_p99, 100 * r.m.hole_fraction(),
                r.pareto_depth ? "yes" : "no", r.pareto_holes ? "yes" : "no",
                r.pareto_joint ? "yes" : "no");
  }
}

int run_study(Args &args, const char *) {
  StudyOptions o;
  while (!args.done()) {
    std::string flag = args.next();
    if (flag == "--quick") o.quick = true;
    else if (flag == "--out") o.out_dir = args.value(flag);
    else if (flag == "--scenes") o.scenes = split(args.value(flag), ',');
    else if (flag == "--size") {
      parse_size(args.value(flag), flag, ISC_MAX_VIEWPORT, o.width, o.height);
      o.have_size = true;
    } else if (flag == "--frames") {
      o.frames = int(parse_int(args.value(flag), flag, 1, 1000));
      o.have_frames = true;
    } else if (flag == "--threads") o.threads = int(parse_int(args.value(flag), flag, 0, 1024));
    else if (flag == "--accuracy-only") o.scaling = false;
    else if (flag == "--scaling-only") o.accuracy = false;
    else if (flag == "--no-charts") o.charts = false;
    else throw Error("unknown option '" + flag + "' (see isocast study --help)");
  }
  if (!o.accuracy && !o.scaling) throw Error("--accuracy-only and --scaling-only exclude each other");
  if (o.quick) {
    if (!o.have_size) o.width = o.height = 128;
    if (!o.have_frames) o.frames = 3;
  }
  make_directories(o.out_dir);
  if (o.accuracy) run_study_accuracy(o);
  if (o.scaling) run_study_scaling(o);
  return 0;
}

}  // namespace iscli
