// `isocast bench --table1`: the paper's Table 1 protocol (Choi et al.,
// section 6) on this machine. Cases: 1 brute force, 2 PARC (each macrocell
// size and the best), 3 image-space bounding surface only, 4 bounding
// surface with all optimisations, plus the LF min-max map alone. Each row
// is one renderer rendering a sequence of frames, each turned DEG degrees
// about the screen's y and then its x axis from the previous one (the paper
// used 5, and notes about 20% more time at 20). Frame 0 is a full frame:
// reported apart, left out of the medians.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "bench_common.h"
#include "cli_common.h"
#include "error.h"
#include "json.h"
#include "orbit.h"
#include "table.h"

namespace iscli {
namespace {

// ---------------------------------------------------------------------------
// The paper's own Table 1 (seconds), as printed. Columns: Figure 7(a)
// skin+bone, 7(b) skin, 7(c) bone; machines SGI Onyx (196 MHz R10000,
// InfiniteReality) and PC (450 MHz Pentium II, Matrox Millennium G200).
// Visible Man CT, 512 slices of 512x512 at 8 bits, 256x256 images. Cases 3
// and 4: total, polygon rendering, ray casting, bounding-surface generation.
struct PaperMachine {
  double brute, parc;
  double isbs[4];       // case 3: total, polygon, raycast, surface
  double isbs_full[4];  // case 4
  double speedup_brute, speedup_parc;  // case 1 / case 4, case 2 / case 4
};
struct PaperScene {
  const char *scene;
  const char *figure;
  PaperMachine sgi, pc;
};
const PaperScene kPaperTable1[3] = {
    {"skin+bone", "7(a)",
     {26.6, 5.25, {2.82, 0.04, 2.58, 0.20}, {1.60, 0.05, 1.28, 0.20}, 16.6, 3.3},
     {21.19, 4.15, {2.92, 0.13, 2.67, 0.12}, {1.53, 0.15, 1.26, 0.12}, 13.8, 2.7}},
    {"skin", "7(b)",
     {23.9, 1.65, {0.93, 0.04, 0.69, 0.20}, {0.74, 0.04, 0.50, 0.20}, 32.3, 2.2},
     {18.40, 1.20, {0.76, 0.15, 0.49, 0.12}, {0.66, 0.15, 0.39, 0.12}, 27.9, 1.8}},
    {"bone", "7(c)",
     {27.3, 2.2, {0.90, 0.02, 0.74, 0.14}, {0.58, 0.02, 0.42, 0.14}, 47.1, 3.8},
     {21.24, 1.63, {0.59, 0.10, 0.41, 0.08}, {0.51, 0.10, 0.33, 0.08}, 41.6, 3.2}},
};
const char *const kPaperSource =
    "Choi, Shin, Shin, Cleary, \"Efficient Volumetric Ray Casting for Isosurface Rendering\", "
    "Table 1";
const char *const kPaperSetup =
    "the paper's 1999 figures, not measured here: Visible Man CT 512x512x512 8-bit, 256x256 "
    "images; SGI = Onyx, 196 MHz R10000, InfiniteReality; PC = 450 MHz Pentium II, Matrox "
    "Millennium G200; cases 3 and 4 with 5-degree turns about x and y between frames (20 "
    "degrees: about 20% more time); PARC = best of 2^3 to 16^3 macrocells";

// ---------------------------------------------------------------------------

// Figure 7(a) renders skin and bone in one pass: the skin at 30% opacity
// over the opaque bone. Each of its rows is compared with the same image
// made one surface per pass in the same frame loop (TwoPass), and with the
// plain sum of the opaque skin and bone rows of the same run
// (compare_passes). A library that refuses several surfaces
// (ISC_ERROR_UNSUPPORTED) shows those rows as unsupported. A user's
// --iso-list takes NAME=A+B the same way.
std::vector<Scene> table1_default_scenes() {
  return {Scene{"bone", 83, {83}}, Scene{"skin", 40, {40}},
          Scene{"skin+bone", 40, {40, 83}}};
}

// The colours of a scene's surfaces: one surface opaque; several, all but
// the last (innermost) at 30% opacity.
std::vector<isc_isosurface> scene_surfaces(const Scene &s) {
  std::vector<isc_isosurface> out;
  for (size_t i = 0; i < s.isos.size(); ++i) {
    bool last = i + 1 == s.isos.size();
    isc_isosurface surf = {s.isos[i], {1.0f, 0.94f, 0.86f, 1.0f}};
    if (!last) surf = {s.isos[i], {1.0f, 0.8f, 0.7f, 0.3f}};
    out.push_back(surf);
  }
  return out;
}

std::string iso_text(const Scene &s) {
  std::string t;
  for (float v : s.isos) t += (t.empty() ? "" : "+") + json_number(v);
  return t;
}

// One row of the table: a method with its backend and macrocell size.
struct Config {
  int case_no = 0;  // the paper's case 1..4; 0 = min-max alone (not in the paper)
  isc_method method = ISC_METHOD_BRUTE;
  bool has_backend = false;
  isc_poly_backend backend = ISC_POLY_CPU;
  int parc_cell = 0;  // 0: not PARC
};

std::string case_label(const Config &c) {
  switch (c.case_no) {
    case 1: return "1 brute force";
    case 2: return "2 PARC m=" + std::to_string(c.parc_cell);
    case 3: return "3 ISBS only";
    case 4: return "4 ISBS + all opt.";
  }
  return "- minmax only";
}

std::vector<Config> make_configs(const BenchOptions &o) {
  std::set<isc_method> want(o.methods.begin(), o.methods.end());
  std::vector<Config> out;
  if (want.count(ISC_METHOD_BRUTE)) out.push_back(Config{1, ISC_METHOD_BRUTE});
  if (want.count(ISC_METHOD_PARC))
    for (isc_poly_backend b : o.backends)
      for (int cell : o.parc_cells) out.push_back(Config{2, ISC_METHOD_PARC, true, b, cell});
  if (want.count(ISC_METHOD_ISBS))
    for (isc_poly_backend b : o.backends) out.push_back(Config{3, ISC_METHOD_ISBS, true, b});
  if (want.count(ISC_METHOD_ISBS_FULL))
    for (isc_poly_backend b : o.backends) out.push_back(Config{4, ISC_METHOD_ISBS_FULL, true, b});
  if (want.count(ISC_METHOD_MINMAX)) out.push_back(Config{0, ISC_METHOD_MINMAX});
  return out;
}

// The same image as a several-surface row without rendering several
// surfaces in one pass: what a user of a one-surface renderer does. Pass 1
// renders the last (innermost, opaque) surface alone with an ISC_DEPTH_EYE
// depth output; each further pass renders one of the other surfaces alone,
// at its opacity, over a transparent background, with pass 1's depth as
// the host depth (its rays end at the opaque surface); the layers are then
// composited front to back in the scene's order (straight-alpha "over",
// on this thread). For skin+bone: bone, then skin at 30% ending at the
// bone, skin over bone. Measured in the same frame loop as the one pass,
// with separate renderers (each keeps its own bounding surface).
struct TwoPass {
  bool measured = false;
  std::vector<size_t> surface;  // per pass, the scene's surface index (pass 0: the last)
  std::vector<std::vector<double>> pass_ms;  // [pass][frame]: ms_total, frame 0 first
  std::vector<double> composite_ms;          // per frame, the host-side composite
  std::vector<double> total_ms;              // per frame: the passes + the composite
  // Medians over frames 1..N.
  std::vector<double> pass_median;
  double composite = NAN, total = NAN;
  // The image check on the last frame: pixels where the composite and the
  // one-pass image differ by more than kTolerance in a channel.
  int check_frame = -1;
  uint64_t pixels = 0, differing = 0;
  // Of those, where the translucent layers' opacity reached the renderer's
  // opacity threshold (the one pass stops there and never adds the opaque
  // surface; the composite adds it under the remaining opacity).
  uint64_t differing_at_threshold = 0;
  uint64_t reached_threshold = 0;  // pixels, differing or not, where it did
  uint64_t reached_threshold_hit = 0;  // of those, with the opaque surface behind (pass 1 hit)
  int max_diff = 0;  // the largest channel difference, in 1/255
};
constexpr int kTolerance = 2;  // in 1/255

struct Row {
  size_t scene = 0;  // index into o.scenes
  Config config;
  double step_deg = 0;
  bool supported = true;
  std::string error;  // why not, when unsupported
  std::vector<isc_frame_stats> frames;  // frame 0 first
  FrameMedians med;     // over frames 1..N
  int full_frames = 0;  // among frames 1..N
  bool parc_best = false;
  double vs_brute = NAN, vs_parc_best = NAN;
  TwoPass two;  // several-surface rows only
};

struct Unsupported {};  // thrown inside run_row to stop a refused row

// Calls that may be refused as unsupported mark the row; anything else is
// an error of the whole run.
void call(isc_status st, isc_renderer *r, const std::string &what, Row &row) {
  if (st == ISC_ERROR_UNSUPPORTED) {
    row.supported = false;
    row.error = one_line(what + ": " + isc_renderer_error_message(r));
    throw Unsupported{};
  }
  check(st, r, what);
}

// A renderer with the row's settings and the given surfaces and background.
RendererPtr make_renderer(const BenchOptions &o, const Config &c,
                          const std::vector<isc_isosurface> &surfs, const float bg[4], Row &row) {
  RendererPtr r(isc_renderer_create(o.width, o.height));
  if (!r) check(isc_last_status(), "cannot create the renderer", isc_last_error_message());
  isc_renderer *rr = r.get();
  call(isc_renderer_set_int(rr, ISC_PARAM_METHOD, c.method), rr,
       std::string("method ") + method_name(c.method), row);
  check(isc_renderer_set_int(rr, ISC_PARAM_THREADS, o.threads), rr, "cannot set --threads");
  check(isc_renderer_set_float(rr, ISC_PARAM_STEP, o.step), rr, "cannot set --step");
  set_isect(rr, o.isects[0]);
  if (o.have_node)
    check(isc_renderer_set_int(rr, ISC_PARAM_MINMAX_NODE, o.node), rr, "cannot set --node");
  if (o.have_beta)
    check(isc_renderer_set_float(rr, ISC_PARAM_MINMAX_BETA, o.beta), rr, "cannot set --beta");
  check(isc_renderer_set_background(rr, bg), rr, "cannot set the background");
  if (c.has_backend)
    call(isc_renderer_set_int(rr, ISC_PARAM_POLY_BACKEND, c.backend), rr,
         std::string("polygon backend ") + poly_backend_name(c.backend), row);
  if (c.parc_cell)
    check(isc_renderer_set_int(rr, ISC_PARAM_PARC_CELL, c.parc_cell), rr,
          "cannot set the PARC macrocell size");
  if (o.accel.have_brick)
    call(isc_renderer_set_int(rr, ISC_PARAM_BRICK, o.accel.brick), rr,
         std::string("--brick ") + brick_mode_name(o.accel.brick), row);
  AccelOptions rest = o.accel;
  rest.have_brick = false;
  apply_accel(rr, rest);
  call(isc_renderer_set_isosurfaces(rr, surfs.data(), uint32_t(surfs.size())), rr,
       "isc_renderer_set_isosurfaces (count " + std::to_string(surfs.size()) + ")", row);
  return r;
}

// front over back, straight alpha, in place in back (RGBA8).
void composite_over(const uint8_t *front, uint8_t *back, size_t pixels) {
  for (size_t i = 0; i < pixels; ++i, front += 4, back += 4) {
    if (front[3] == 0) continue;
    const float fa = front[3] * (1.0f / 255.0f), ba = back[3] * (1.0f / 255.0f);
    const float bw = ba * (1.0f - fa), a = fa + bw;
    for (int k = 0; k < 3; ++k) {
      const float v = (front[k] * fa + back[k] * bw) / a;
      back[k] = uint8_t(std::min(255.0f, v + 0.5f));
    }
    back[3] = uint8_t(std::min(255.0f, a * 255.0f + 0.5f));
  }
}

// The several-surface pipeline's renderers and buffers for one row.
struct TwoPassRun {
  std::vector<RendererPtr> r;               // per pass
  std::vector<std::vector<uint8_t>> rgba;   // per pass; pass 0 receives the composite
  std::vector<float> depth;                 // pass 0's eye depth
  float threshold = 0.95f;
};

void setup_two_pass(const BenchOptions &o, const std::vector<isc_isosurface> &surfs, Row &row,
                    TwoPassRun &run) {
  const size_t n = surfs.size(), pixels = size_t(o.width) * o.height;
  const float opaque_bg[4] = {0, 0, 0, 1}, clear_bg[4] = {0, 0, 0, 0};
  row.two.surface.push_back(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) row.two.surface.push_back(k);
  for (size_t p = 0; p < n; ++p) {
    const isc_isosurface s = surfs[row.two.surface[p]];
    run.r.push_back(make_renderer(o, row.config, {s}, p == 0 ? opaque_bg : clear_bg, row));
    run.rgba.emplace_back(pixels * 4);
  }
  run.depth.resize(pixels);
  check(isc_renderer_get_float(run.r[1].get(), ISC_PARAM_OPACITY_THRESHOLD, &run.threshold),
        run.r[1].get(), "cannot read the opacity threshold");
  row.two.pass_ms.resize(n);
}

void render_two_pass(const BenchOptions &o, const LoadedVolume &vol, const isc_camera &cam,
                     Row &row, TwoPassRun &run) {
  const size_t pixels = size_t(o.width) * o.height;
  double ms = 0;
  for (size_t p = 0; p < run.r.size(); ++p) {
    isc_renderer *rr = run.r[p].get();
    check(isc_renderer_set_camera(rr, &cam), rr, "cannot set the camera");
    isc_frame_buffers fb;
    isc_frame_buffers_init(&fb);
    fb.rgba = run.rgba[p].data();
    fb.rgba_pitch = size_t(o.width) * 4;
    if (p == 0) {
      fb.depth = run.depth.data();
      fb.depth_pitch = size_t(o.width) * 4;
      fb.depth_mode = ISC_DEPTH_EYE;
    } else {
      fb.host_depth = run.depth.data();
      fb.host_depth_pitch = size_t(o.width) * 4;
      fb.host_depth_mode = ISC_DEPTH_EYE;
    }
    isc_frame_stats st;
    isc_frame_stats_init(&st);
    call(isc_renderer_render(rr, vol.handle.get(), &fb, &st), rr, "render (two-pass)", row);
    row.two.pass_ms[p].push_back(st.ms_total);
    ms += st.ms_total;
  }
  // Front to back in the scene's order: the last pass (the scene's
  // surface n-2) goes over the opaque one first, surface 0 last.
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t p = run.r.size() - 1; p >= 1; --p)
    composite_over(run.rgba[p].data(), run.rgba[0].data(), pixels);
  const double c = ms_since(t0);
  row.two.composite_ms.push_back(c);
  row.two.total_ms.push_back(ms + c);
}

// Compares the composite (run.rgba[0]) with the one-pass image.
void check_two_pass(const BenchOptions &o, const std::vector<uint8_t> &one, int frame, Row &row,
                    const TwoPassRun &run) {
  TwoPass &t = row.two;
  t.check_frame = frame;
  t.pixels = uint64_t(o.width) * o.height;
  t.differing = t.differing_at_threshold = t.reached_threshold = t.reached_threshold_hit = 0;
  t.max_diff = 0;
  for (size_t i = 0; i < t.pixels; ++i) {
    int d = 0;
    for (int k = 0; k < 4; ++k)
      d = std::max(d, std::abs(int(one[4 * i + k]) - int(run.rgba[0][4 * i + k])));
    t.max_diff = std::max(t.max_diff, d);
    float keep = 1;  // transparency left by the translucent layers
    for (size_t p = 1; p < run.r.size(); ++p) keep *= 1.0f - run.rgba[p][4 * i + 3] / 255.0f;
    // The layers' alpha is a byte: allow its rounding.
    const bool full = 1.0f - keep >= run.threshold - 0.5f / 255.0f;
    t.reached_threshold += full ? 1 : 0;
    t.reached_threshold_hit += full && std::isfinite(run.depth[i]) ? 1 : 0;
    if (d <= kTolerance) continue;
    ++t.differing;
    t.differing_at_threshold += full ? 1 : 0;
  }
}

void run_row(const BenchOptions &o, const LoadedVolume &vol, Row &row,
             std::vector<uint8_t> &rgba) {
  const Scene &scene = o.scenes[row.scene];
  const Config &c = row.config;
  try {
    const float bg[4] = {0, 0, 0, 1};
    std::vector<isc_isosurface> surfs = scene_surfaces(scene);
    RendererPtr r = make_renderer(o, c, surfs, bg, row);
    isc_renderer *rr = r.get();
    TwoPassRun two;
    const bool several = surfs.size() > 1;
    if (several) setup_two_pass(o, surfs, row, two);

    isc_frame_buffers fb;
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = size_t(o.width) * 4;
    const double aspect = double(o.width) / double(o.height);
    CameraSetup cs = orbit_camera(vol.box, o.azimuth, o.elevation, o.fovy, aspect, o.ortho);
    for (int f = 0; f <= o.frames; ++f) {
      if (f > 0) {
        rotate_view_xy(cs, row.step_deg);
        fit_clip_to_box(cs, vol.box, aspect);
      }
      isc_camera cam;
      check(make_camera(cs, aspect, &cam), "cannot build the camera");
      // The two pipelines take turns going first (caches, turbo).
      if (several && f % 2 == 1) render_two_pass(o, vol, cam, row, two);
      check(isc_renderer_set_camera(rr, &cam), rr, "cannot set the camera");
      isc_frame_stats st;
      isc_frame_stats_init(&st);
      call(isc_renderer_render(rr, vol.handle.get(), &fb, &st), rr, "render", row);
      row.frames.push_back(st);
      if (several && f % 2 == 0) render_two_pass(o, vol, cam, row, two);
      if (several && f == o.frames) check_two_pass(o, rgba, f, row, two);
    }
    row.two.measured = several;
  } catch (const Unsupported &) {
    row.frames.clear();
    row.two = TwoPass();
    return;
  }
  // Frame 0 (a full frame) is reported apart.
  const size_t counted = row.frames.empty() ? 0 : row.frames.size() - 1;
  row.med = frame_medians(row.frames.data() + 1, counted);
  for (size_t f = 1; f <= counted; ++f) row.full_frames += row.frames[f].full_frame ? 1 : 0;
  TwoPass &t = row.two;
  if (!t.measured) return;
  auto later = [](const std::vector<double> &v) {
    return median(std::vector<double>(v.begin() + 1, v.end()));
  };
  for (const std::vector<double> &p : t.pass_ms) t.pass_median.push_back(later(p));
  t.composite = later(t.composite_ms);
  t.total = later(t.total_ms);
}

bool same_group(const Row &a, const Row &b) { return a.scene == b.scene && a.step_deg == b.step_deg; }

// vs brute, the best PARC macrocell per backend, vs PARC best (the best of
// the same backend; for rows without a backend the best of any).
void compute_ratios(std::vector<Row> &rows) {
  for (Row &r : rows) {
    if (r.config.case_no != 2 || !r.supported) continue;
    bool best = true;
    for (const Row &q : rows)
      if (&q != &r && q.config.case_no == 2 && q.supported && same_group(q, r) &&
          q.config.backend == r.config.backend &&
          (q.med.total < r.med.total ||
           (q.med.total == r.med.total && q.config.parc_cell < r.config.parc_cell)))
        best = false;
    r.parc_best = best;
  }
  for (Row &r : rows) {
    if (!r.supported || !(r.med.total > 0)) continue;
    for (const Row &b : rows)
      if (b.config.case_no == 1 && b.supported && same_group(b, r))
        r.vs_brute = b.med.total / r.med.total;
    double parc = NAN;
    for (const Row &p : rows)
      if (p.parc_best && same_group(p, r) &&
          (!r.config.has_backend || p.config.backend == r.config.backend))
        if (std::isnan(parc) || p.med.total < parc) parc = p.med.total;
    r.vs_parc_best = parc / r.med.total;
  }
}

// A several-surface row against the same image made without several
// surfaces (its TwoPass: one pass per surface, the inner one's depth
// ending the others' rays, then composited), and, when the run has them,
// against the plain sum of its surfaces' single-surface rows (same case,
// backend, macrocell size and step): each of those renders its surface
// opaque, so an opaque skin stops at the skin, a cheaper and different
// image. That is the sum the paper's 7(a) / (7(b) + 7(c)) makes.
struct PassComparison {
  size_t row = 0;             // the several-surface row
  double ratio = NAN;         // one pass / two pass (TwoPass.total): below 1, one pass is cheaper
  std::vector<size_t> parts;  // the single-surface row of each isovalue, in the scene's
                              // order; empty when the run has not all of them
  double opaque_sum = NAN;    // of the parts' median totals
  double opaque_ratio = NAN;  // one pass / opaque_sum
};

bool same_config(const Config &a, const Config &b) {
  return a.case_no == b.case_no && a.method == b.method && a.has_backend == b.has_backend &&
         a.backend == b.backend && a.parc_cell == b.parc_cell;
}

// The measured single-surface row of isovalue v matching row r, or -1.
long part_row(const BenchOptions &o, const std::vector<Row> &rows, const Row &r, float v) {
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row &q = rows[k];
    const Scene &qs = o.scenes[q.scene];
    if (q.supported && qs.isos.size() == 1 && qs.isos[0] == v && q.step_deg == r.step_deg &&
        same_config(q.config, r.config))
      return long(k);
  }
  return -1;
}

std::vector<PassComparison> compare_passes(const BenchOptions &o, const std::vector<Row> &rows) {
  std::vector<PassComparison> out;
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row &r = rows[i];
    const Scene &scene = o.scenes[r.scene];
    if (scene.isos.size() < 2 || !r.supported || !r.two.measured) continue;
    PassComparison c;
    c.row = i;
    if (r.two.total > 0) c.ratio = r.med.total / r.two.total;
    for (float v : scene.isos) {
      long k = part_row(o, rows, r, v);
      if (k < 0) break;
      c.parts.push_back(size_t(k));
    }
    if (c.parts.size() == scene.isos.size()) {
      c.opaque_sum = 0;
      for (size_t k : c.parts) c.opaque_sum += rows[k].med.total;
      if (c.opaque_sum > 0) c.opaque_ratio = r.med.total / c.opaque_sum;
    } else {
      c.parts.clear();
    }
    out.push_back(c);
  }
  return out;
}

// The paper's own one pass / sum: 7(a) / (7(b) + 7(c)) for a case (NAN
// for min-max alone, which it does not have).
double paper_pass_ratio(int case_no, const PaperMachine PaperScene::*machine) {
  const PaperMachine &a = kPaperTable1[0].*machine, &b = kPaperTable1[1].*machine,
                     &c = kPaperTable1[2].*machine;
  switch (case_no) {
    case 1: return a.brute / (b.brute + c.brute);
    case 2: return a.parc / (b.parc + c.parc);
    case 3: return a.isbs[0] / (b.isbs[0] + c.isbs[0]);
    case 4: return a.isbs_full[0] / (b.isbs_full[0] + c.isbs_full[0]);
  }
  return NAN;
}

std::string ms(double v) { return std::isnan(v) ? "-" : format("%.2f", v); }
std::string ratio(double v) { return std::isnan(v) ? "-" : format("%.1fx", v); }

void add_table_row(TextTable &t, const Row &r, const std::string &label, int frames) {
  std::string poly = r.config.has_backend ? poly_backend_name(r.config.backend) : "-";
  if (!r.supported) {
    t.add_row({label, poly, "unsupported", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-"});
    return;
  }
  t.add_row({label, poly, ms(r.med.total), ms(r.med.polygon), ms(r.med.raycast), ms(r.med.surface),
             ratio(r.vs_brute), ratio(r.vs_parc_best), ms(r.frames[0].ms_total),
             count_text(r.med.polygons), count_text(r.med.rays_cast), count_text(r.med.ruled_out),
             format("%d/%d", r.full_frames, frames)});
}

void print_tables(const BenchOptions &o, const std::vector<Row> &rows) {
  for (double step : o.table1_steps) {
    for (size_t si = 0; si < o.scenes.size(); ++si) {
      const Scene &scene = o.scenes[si];
      std::printf("\nTable 1 (this machine, ms): scene %s (iso %s), %g deg about x and y per "
                  "frame (%.2f deg between views), medians of frames 1..%d\n",
                  scene.name.c_str(), iso_text(scene).c_str(), step,
                  rotate_view_xy_angle(step), o.frames);
      TextTable t({"case", "poly", "total", "polygon", "raycast", "surface", "vs brute",
                   "vs PARC best", "frame 0", "polygons", "rays cast", "ruled out", "full"},
                  {false, false, true, true, true, true, true, true, true, true, true, true, true});
      for (size_t i = 0; i < rows.size(); ++i) {
        const Row &r = rows[i];
        if (r.scene != si || r.step_deg != step) continue;
        add_table_row(t, r, case_label(r.config), o.frames);
        // After the last PARC row of a backend: its best macrocell again.
        bool last_parc = r.config.case_no == 2 &&
                         (i + 1 == rows.size() || rows[i + 1].config.case_no != 2 ||
                          rows[i + 1].config.backend != r.config.backend);
        if (last_parc)
          for (const Row &b : rows)
            if (b.parc_best && same_group(b, r) && b.config.backend == r.config.backend)
              add_table_row(t, b, "2 PARC best (m=" + std::to_string(b.config.parc_cell) + ")",
                            o.frames);
      }
      std::fputs(t.str().c_str(), stdout);
    }
  }
  std::printf("\ncolumns: medians in ms of the whole render (total) and of the paper's three "
              "components: polygon rendering (ms_polygon), ray casting (ms_raycast), "
              "bounding-surface generation (ms_surface); vs brute = brute total / total; vs "
              "PARC best = the best PARC macrocell's total (same backend; for rows without "
              "one, the best of all backends) / total; frame 0 = the first, full frame's total "
              "(left out of the medians); the components' medians need not add up to the total's; "
              "polygons, rays cast and ruled out are medians (PARC's on gl count its near and far "
              "passes, twice the cpu count); full = full frames among frames 1..N.\n");

  // Why rows were refused, once per message.
  std::set<std::string> seen;
  for (const Row &r : rows)
    if (!r.supported && seen.insert(r.error).second)
      std::printf("unsupported: %s\n", r.error.c_str());

  // The rotation step's effect, as the paper's "20 degrees: about 20% more".
  if (o.table1_steps.size() < 2) return;
  std::vector<std::string> header = {"scene", "case", "poly"};
  for (size_t k = 1; k < o.table1_steps.size(); ++k)
    header.push_back(format("%g/%g deg", o.table1_steps[k], o.table1_steps[0]));
  std::vector<bool> right(header.size(), true);
  right[0] = right[1] = right[2] = false;
  TextTable t(header, right);
  for (const Row &r : rows) {
    if (r.step_deg != o.table1_steps[0] || (r.config.case_no == 2 && !r.parc_best) ||
        !r.supported)
      continue;
    std::vector<std::string> cells = {o.scenes[r.scene].name,
                                      r.config.case_no == 2
                                          ? "2 PARC best (m=" + std::to_string(r.config.parc_cell) + ")"
                                          : case_label(r.config),
                                      r.config.has_backend ? poly_backend_name(r.config.backend) : "-"};
    for (size_t k = 1; k < o.table1_steps.size(); ++k) {
      double other = NAN;
      for (const Row &q : rows)
        if (q.scene == r.scene && q.step_deg == o.table1_steps[k] && q.supported &&
            q.config.method == r.config.method && q.config.has_backend == r.config.has_backend &&
            q.config.backend == r.config.backend && q.config.parc_cell == r.config.parc_cell)
          other = q.med.total;
      const bool none = std::isnan(other) || !(r.med.total > 0);
      cells.push_back(none ? "-" : format("%.2f", other / r.med.total));
    }
    t.add_row(cells);
  }
  std::printf("\nrotation step: median total at the larger step / at %g deg (the paper: about "
              "1.2 for 20 against 5 degrees; PARC at its best size of the first step)\n%s",
              o.table1_steps[0], t.str().c_str());
}

// The name of the single-surface scene at isovalue v, or "iso V".
std::string surface_name(const BenchOptions &o, float v) {
  for (const Scene &q : o.scenes)
    if (q.isos.size() == 1 && q.isos[0] == v) return q.name;
  return "iso " + json_number(v);
}

std::string percent(uint64_t n, uint64_t of) {
  return of ? format("%.3f%%", 100.0 * double(n) / double(of)) : "-";
}

void print_pass_comparison(const BenchOptions &o, const std::vector<Row> &rows,
                           const std::vector<PassComparison> &comps) {
  for (size_t si = 0; si < o.scenes.size(); ++si) {
    const Scene &scene = o.scenes[si];
    if (scene.isos.size() < 2) continue;
    std::vector<const PassComparison *> mine;
    for (const PassComparison &c : comps)
      if (rows[c.row].scene == si) mine.push_back(&c);
    if (mine.empty()) {
      std::printf("\n%s: no several-surface row was measured, so no one-pass comparison\n",
                  scene.name.c_str());
      continue;
    }
    const std::vector<isc_isosurface> surfs = scene_surfaces(scene);
    const size_t n = surfs.size();
    // The passes in the order rendered: the last surface, then the others.
    std::vector<size_t> order = {n - 1};
    for (size_t k = 0; k + 1 < n; ++k) order.push_back(k);
    auto pass_text = [&](size_t p) {
      const isc_isosurface &s = surfs[order[p]];
      return surface_name(o, s.value) + " " + json_number(s.value) +
             (s.rgba[3] < 1 ? format(" at %g%%", 100.0 * double(s.rgba[3])) : " opaque");
    };
    std::vector<std::string> header = {"deg", "case", "poly", "one pass"};
    for (size_t p = 0; p < n; ++p)
      header.push_back(format("(%zu) ", p + 1) + surface_name(o, surfs[order[p]].value));
    for (const char *h :
         {"composite", "two pass", "one / two", "differing", "reach 0.95", "(1) behind", "differing there",
          "max"})
      header.push_back(h);
    std::vector<bool> right(header.size(), true);
    right[1] = right[2] = false;
    TextTable t(header, right);
    int check_frame = -1;
    for (const PassComparison *c : mine) {
      const Row &r = rows[c->row];
      std::string label = case_label(r.config) + (r.parc_best ? " best" : "");
      std::vector<std::string> cells = {format("%g", r.step_deg), label,
                                        r.config.has_backend ? poly_backend_name(r.config.backend)
                                                             : "-",
                                        ms(r.med.total)};
      for (double v : r.two.pass_median) cells.push_back(ms(v));
      cells.push_back(ms(r.two.composite));
      cells.push_back(ms(r.two.total));
      cells.push_back(std::isnan(c->ratio) ? "-" : format("%.2f", c->ratio));
      cells.push_back(percent(r.two.differing, r.two.pixels));
      cells.push_back(format("%llu", (unsigned long long)r.two.reached_threshold));
      cells.push_back(format("%llu", (unsigned long long)r.two.reached_threshold_hit));
      cells.push_back(format("%llu", (unsigned long long)r.two.differing_at_threshold));
      cells.push_back(format("%d", r.two.max_diff));
      t.add_row(cells);
      check_frame = r.two.check_frame;
    }
    std::string passes;
    for (size_t p = 0; p < n; ++p)
      passes += format("%s(%zu) %s", p ? ", " : "", p + 1, pass_text(p).c_str()) +
                (p == 0 ? " writing its eye depth" : " ending at (1)'s depth (host_depth)");
    std::printf("\nSeveral surfaces in one pass against one pass per surface for the same image "
                "(same run, medians in ms): %s (iso %s, all but the last at 30%% opacity) "
                "against %s, composited front to back\n%s",
                scene.name.c_str(), iso_text(scene).c_str(), passes.c_str(), t.str().c_str());
    std::printf("one pass = the %s row's median total; (1)..(%zu) = each pass's median total "
                "(separate renderers with the row's settings, rendered in the same frame loop "
                "as the one pass, the two pipelines taking turns going first); composite = "
                "the layers composited over (1), straight alpha, on this thread; two pass = "
                "the median of the per-frame sums (1)+...+(%zu)+composite, the composite "
                "included (so the columns need not add up); one / two below 1: the single "
                "pass is cheaper. Image check on frame %d: differing = pixels where the "
                "composite and the one-pass image differ by more than %d/255 in a channel "
                "(as a fraction of all pixels); reach 0.95 = pixels where the translucent "
                "layers' opacity reached ISC_PARAM_OPACITY_THRESHOLD (0.95 by default): the "
                "one pass stops there without the opaque surface, the composite adds it under "
                "the rest; (1) behind = those of them where (1) has a surface (elsewhere "
                "both show the background behind); differing there = the differing pixels "
                "among them; max = the "
                "largest channel difference of any pixel (/255).\n",
                scene.name.c_str(), n, n, check_frame, kTolerance);

    // The old comparison, kept: the single-surface rows, each opaque.
    const bool paper = !o.have_volume && scene.name == "skin+bone";
    bool any = false;
    for (const PassComparison *c : mine) any = any || !c->parts.empty();
    if (!any) continue;
    header = {"deg", "case", "poly", "one pass"};
    for (float v : scene.isos) header.push_back(surface_name(o, v) + " opaque");
    header.push_back("opaque sum");
    header.push_back("one / opaque sum");
    if (paper) {
      header.push_back("paper SGI");
      header.push_back("paper PC");
    }
    right.assign(header.size(), true);
    right[1] = right[2] = false;
    TextTable u(header, right);
    for (const PassComparison *c : mine) {
      if (c->parts.empty()) continue;
      const Row &r = rows[c->row];
      std::string label = case_label(r.config) + (r.parc_best ? " best" : "");
      std::vector<std::string> cells = {format("%g", r.step_deg), label,
                                        r.config.has_backend ? poly_backend_name(r.config.backend)
                                                             : "-",
                                        ms(r.med.total)};
      for (size_t k : c->parts) cells.push_back(ms(rows[k].med.total));
      cells.push_back(ms(c->opaque_sum));
      cells.push_back(std::isnan(c->opaque_ratio) ? "-" : format("%.2f", c->opaque_ratio));
      if (paper) {
        // The paper's PARC is its best macrocell: shown beside ours.
        const bool comparable = r.config.case_no != 2 || r.parc_best;
        for (auto m : {&PaperScene::sgi, &PaperScene::pc}) {
          double pr = comparable ? paper_pass_ratio(r.config.case_no, m) : NAN;
          cells.push_back(std::isnan(pr) ? "-" : format("%.2f", pr));
        }
      }
      u.add_row(cells);
    }
    std::printf("\nNot the same image, kept for reference: the %s row against the sum of its "
                "surfaces' single-surface rows, each rendered opaque (an opaque skin stops at "
                "the skin; no bone is seen), same run, medians in ms\n%s",
                scene.name.c_str(), u.str().c_str());
    std::printf("opaque sum = the single-surface rows' median totals added (no composite); "
                "one / opaque sum = one pass / opaque sum%s\n",
                paper ? "; paper = its Table 1's 7(a) / (7(b) + 7(c)), totals, the same "
                        "opaque-sum comparison (PARC: at our best macrocell only)"
                      : "");
  }
}

void print_paper_table() {
  std::printf("\nThe paper's Table 1 (%s), seconds -- %s.\n", kPaperSource, kPaperSetup);
  std::vector<std::string> header = {"case"};
  for (const PaperScene &p : kPaperTable1) {
    header.push_back(std::string(p.figure) + " " + p.scene + " SGI");
    header.push_back("PC");
  }
  std::vector<bool> right(header.size(), true);
  right[0] = false;
  TextTable t(header, right);
  auto row = [&](const std::string &label, double PaperMachine::*field, int index, bool x) {
    std::vector<std::string> cells = {label};
    for (const PaperScene &p : kPaperTable1)
      for (const PaperMachine *m : {&p.sgi, &p.pc}) {
        double v = field ? m->*field : 0;
        cells.push_back(x ? format("%.1fx", v) : format("%.2f", v));
      }
    (void)index;
    t.add_row(cells);
  };
  auto comp = [&](const std::string &label, bool full, int k) {
    std::vector<std::string> cells = {label};
    for (const PaperScene &p : kPaperTable1)
      for (const PaperMachine *m : {&p.sgi, &p.pc})
        cells.push_back(format("%.2f", full ? m->isbs_full[k] : m->isbs[k]));
    t.add_row(cells);
  };
  row("1 brute force", &PaperMachine::brute, 0, false);
  row("2 PARC (best macrocell)", &PaperMachine::parc, 0, false);
  const char *parts[4] = {"total", "  polygon", "  raycast", "  surface"};
  for (int k = 0; k < 4; ++k) comp(k ? parts[k] : "3 ISBS only: total", false, k);
  for (int k = 0; k < 4; ++k) comp(k ? parts[k] : "4 all opt.: total", true, k);
  row("speed-up 1/4", &PaperMachine::speedup_brute, 0, true);
  row("speed-up 2/4", &PaperMachine::speedup_parc, 0, true);
  std::fputs(t.str().c_str(), stdout);
  std::printf("(as printed; the components of 7(a) SGI case 4 add up to 1.53, not 1.60)\n");
}

void paper_json(JsonWriter &j) {
  j.key("paper_table1").begin_object();
  j.field("source", kPaperSource);
  j.field("note", kPaperSetup);
  j.field("units", "seconds");
  j.key("scenes").begin_array();
  for (const PaperScene &p : kPaperTable1) {
    j.begin_object();
    j.field("scene", p.scene).field("figure", p.figure);
    for (const auto &mm : {std::make_pair("SGI", &p.sgi), std::make_pair("PC", &p.pc)}) {
      const PaperMachine &m = *mm.second;
      j.key(mm.first).begin_object();
      j.field("brute_total", m.brute).field("parc_best_total", m.parc);
      for (const auto &cc : {std::make_pair("isbs", m.isbs), std::make_pair("isbs_full", m.isbs_full)}) {
        j.key(cc.first).begin_object();
        j.field("total", cc.second[0]).field("polygon", cc.second[1]);
        j.field("raycast", cc.second[2]).field("surface", cc.second[3]);
        j.end_object();
      }
      j.field("speedup_vs_brute", m.speedup_brute).field("speedup_vs_parc", m.speedup_parc);
      j.end_object();
    }
    j.end_object();
  }
  j.end_array();
  // 7(a) / (7(b) + 7(c)): what the paper measured for one pass over skin and
  // bone against one pass per surface.
  j.key("skin_bone_one_pass_over_sum").begin_object();
  for (const auto &mm : {std::make_pair("SGI", &PaperScene::sgi), std::make_pair("PC", &PaperScene::pc)}) {
    j.key(mm.first).begin_object();
    j.field("brute", paper_pass_ratio(1, mm.second)).field("parc", paper_pass_ratio(2, mm.second));
    j.field("isbs", paper_pass_ratio(3, mm.second));
    j.field("isbs_full", paper_pass_ratio(4, mm.second));
    j.end_object();
  }
  j.end_object();
  j.end_object();
}

void pass_comparison_json(JsonWriter &j, const BenchOptions &o, const std::vector<Row> &rows,
                          const std::vector<PassComparison> &comps) {
  j.key("pass_comparison").begin_array();
  for (const PassComparison &c : comps) {
    const Row &r = rows[c.row];
    j.begin_object();
    j.field("scene", o.scenes[r.scene].name);
    j.field("step_deg", r.step_deg);
    j.field("case", r.config.case_no).field("case_name", case_label(r.config));
    j.field("method", method_name(r.config.method));
    if (r.config.has_backend) j.field("backend", poly_backend_name(r.config.backend));
    else j.key("backend").null();
    if (r.config.parc_cell) j.field("parc_cell", r.config.parc_cell);
    else j.key("parc_cell").null();
    j.field("one_pass_ms", r.med.total);
    const TwoPass &t = r.two;
    const std::vector<isc_isosurface> surfs = scene_surfaces(o.scenes[r.scene]);
    j.key("two_pass").begin_object();
    j.field("ms", t.total).field("composite_ms", t.composite);
    j.field("includes_composite", true);
    j.key("passes").begin_array();
    for (size_t p = 0; p < t.surface.size(); ++p) {
      const isc_isosurface &s = surfs[t.surface[p]];
      j.begin_object().field("isovalue", double(s.value)).field("opacity", s.rgba[3]);
      j.field("writes_eye_depth", p == 0).field("host_depth", p != 0);
      j.field("ms", t.pass_median[p]);
      j.key("ms_per_frame").inline_array();
      for (double v : t.pass_ms[p]) j.value(v);
      j.end_array().end_object();
    }
    j.end_array();
    j.key("ms_per_frame").inline_array();
    for (double v : t.total_ms) j.value(v);
    j.end_array();
    j.end_object();
    j.field("one_pass_over_two_pass", c.ratio);
    j.key("image_check").begin_object();
    j.field("frame", t.check_frame).field("pixels", t.pixels);
    j.field("tolerance_255", kTolerance).field("differing", t.differing);
    j.field("differing_fraction", t.pixels ? double(t.differing) / double(t.pixels) : 0.0);
    j.field("reached_opacity_threshold", t.reached_threshold);
    j.field("reached_opacity_threshold_over_opaque", t.reached_threshold_hit);
    j.field("differing_at_opacity_threshold", t.differing_at_threshold);
    j.field("max_diff_255", t.max_diff);
    j.end_object();
    if (c.parts.empty()) {
      j.key("opaque_sum").null();
    } else {
      j.key("opaque_sum").begin_object();
      j.field("note", "the single-surface rows, each surface opaque: not the same image");
      j.key("parts").begin_array();
      for (size_t k : c.parts) {
        const Scene &ps = o.scenes[rows[k].scene];
        j.begin_object().field("scene", ps.name).field("isovalue", double(ps.isos[0]));
        j.field("ms", rows[k].med.total).end_object();
      }
      j.end_array();
      j.field("ms", c.opaque_sum).field("one_pass_over_opaque_sum", c.opaque_ratio);
      j.end_object();
    }
    j.end_object();
  }
  j.end_array();
}

void write_table1_json(AtomicFile &file, const BenchOptions &o, const LoadedVolume &vol,
                       const std::vector<Row> &rows, const std::vector<PassComparison> &comps,
                       bool have_gl) {
  JsonWriter j;
  j.begin_object();
  j.field("mode", "table1");
  write_machine_json(j, o, vol, isc_volume_memory_bytes(vol.handle.get()));
  j.key("size").inline_array().value(o.width).value(o.height).end_array();
  j.field("threads", o.threads).field("step", double(o.step));
  j.field("isect", isect_name(o.isects[0]));
  j.field("frames", o.frames);
  j.key("camera").begin_object();
  j.field("azimuth", o.azimuth).field("elevation", o.elevation);
  j.field("projection", o.ortho ? "ortho" : "perspective");
  if (!o.ortho) j.field("fovy", o.fovy);
  j.end_object();
  j.key("protocol").begin_object();
  j.field("rotation", "each frame turned step_deg about the screen's y and then x axis through "
                      "the volume centre from the previous frame");
  j.key("steps_deg").inline_array();
  for (double s : o.table1_steps) j.value(s);
  j.end_array();
  j.key("view_angle_deg").inline_array();
  for (double s : o.table1_steps) j.value(rotate_view_xy_angle(s));
  j.end_array();
  j.field("medians", "over frames 1..frames; frame 0 (a full frame) is reported apart");
  j.end_object();
  j.key("features").begin_object().field("osmesa", have_gl).end_object();
  j.key("scenes").begin_array();
  for (const Scene &s : o.scenes) {
    j.begin_object().field("name", s.name);
    j.key("isovalues").inline_array();
    for (float v : s.isos) j.value(double(v));
    j.end_array().end_object();
  }
  j.end_array();
  j.key("rows").begin_array();
  for (const Row &r : rows) {
    const Scene &s = o.scenes[r.scene];
    j.begin_object();
    j.field("scene", s.name);
    j.key("isovalues").inline_array();
    for (float v : s.isos) j.value(double(v));
    j.end_array();
    j.field("case", r.config.case_no).field("case_name", case_label(r.config));
    j.field("method", method_name(r.config.method));
    if (r.config.has_backend) j.field("backend", poly_backend_name(r.config.backend));
    else j.key("backend").null();
    if (r.config.parc_cell) j.field("parc_cell", r.config.parc_cell);
    else j.key("parc_cell").null();
    j.field("parc_best", r.parc_best);
    j.field("step_deg", r.step_deg).field("view_angle_deg", rotate_view_xy_angle(r.step_deg));
    j.field("status", r.supported ? "ok" : "unsupported");
    if (!r.supported) {
      j.field("error", r.error);
      j.end_object();
      continue;
    }
    j.field("frames", int(r.frames.size()) - 1);
    const isc_frame_stats &f0 = r.frames[0];
    j.key("frame0").begin_object();
    j.field("ms_total", f0.ms_total).field("ms_surface", f0.ms_surface);
    j.field("ms_polygon", f0.ms_polygon).field("ms_raycast", f0.ms_raycast);
    j.field("full_frame", f0.full_frame).field("polygons", f0.polygons);
    j.end_object();
    j.key("median_ms").begin_object();
    j.field("total", r.med.total).field("surface", r.med.surface);
    j.field("polygon", r.med.polygon).field("raycast", r.med.raycast);
    j.end_object();
    j.key("median").begin_object();
    j.field("polygons", r.med.polygons).field("rays_cast", r.med.rays_cast);
    j.field("rays_ruled_out", r.med.ruled_out).field("rays_hit", r.med.rays_hit);
    j.field("samples", r.med.samples).field("nodes_skipped", r.med.nodes_skipped);
    j.end_object();
    j.field("full_frames", r.full_frames);
    j.field("vs_brute", r.vs_brute).field("vs_parc_best", r.vs_parc_best);
    j.key("ms_total_per_frame").inline_array();
    for (const isc_frame_stats &st : r.frames) j.value(st.ms_total);
    j.end_array();
    j.end_object();
  }
  j.end_array();
  pass_comparison_json(j, o, rows, comps);
  paper_json(j);
  j.end_object();
  std::string text = j.str();
  file.write(text.data(), text.size());
}

}  // namespace

int run_table1(BenchOptions &o) {
  if (!o.have_frames) o.frames = 30;
  if (!o.have_methods)
    o.methods = {ISC_METHOD_BRUTE, ISC_METHOD_PARC, ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL,
                 ISC_METHOD_MINMAX};
  if (!o.have_volume) {
    if (o.scenes.empty()) o.scenes = table1_default_scenes();
    use_default_volume(o);
  }
  // The GL backend only where the library has it.
  const bool have_gl = isc_has_feature(ISC_FEATURE_OSMESA) != 0;
  bool dropped_gl = false;
  if (!have_gl) {
    auto gl = std::remove(o.backends.begin(), o.backends.end(), ISC_POLY_GL);
    dropped_gl = gl != o.backends.end();
    o.backends.erase(gl, o.backends.end());
  }
  std::vector<Config> configs = make_configs(o);
  if (configs.empty())
    throw Error("--table1: nothing to measure (no method, or only the gl backend without OSMesa)");

  print_volume_line(o.volume);
  std::unique_ptr<AtomicFile> json_file;
  if (!o.json.empty()) json_file = std::make_unique<AtomicFile>(o.json);

  LoadedVolume vol;
  load_volume(o.volume, o.prebuild ? ISC_VOLUME_PREBUILD : 0, vol);
  std::string steps;
  for (double s : o.table1_steps) steps += (steps.empty() ? "" : ", ") + format("%g", s);
  std::string backends;
  for (isc_poly_backend b : o.backends) backends += (backends.empty() ? "" : ",") + std::string(poly_backend_name(b));
  std::printf("read %.0f ms, isc_volume_create %.1f ms\n", vol.read_ms, vol.create_ms);
  std::printf("Table 1 protocol: image %ux%u, %s, %s intersection, step %g; frame 0 "
              "then %d frames, each turned DEG about the screen's y and x axes (DEG = %s) from "
              "azimuth %g, elevation %g; polygon backends %s%s\n",
              o.width, o.height, threads_text(o.threads).c_str(),
              isect_name(o.isects[0]).c_str(), double(o.step), o.frames, steps.c_str(),
              o.azimuth, o.elevation, backends.empty() ? "-" : backends.c_str(),
              dropped_gl ? " (gl: not in this library, isc_has_feature(ISC_FEATURE_OSMESA) = 0)"
                         : "");
  std::fflush(stdout);

  std::vector<uint8_t> rgba(size_t(o.width) * o.height * 4);
  std::vector<Row> rows;
  for (double step : o.table1_steps)
    for (size_t si = 0; si < o.scenes.size(); ++si)
      for (const Config &c : configs) {
        Row row;
        row.scene = si;
        row.config = c;
        row.step_deg = step;
        run_row(o, vol, row, rgba);
        std::string two;
        if (row.two.measured)
          two = format("; two passes median %.2f ms, %s of the pixels differ", row.two.total,
                       percent(row.two.differing, row.two.pixels).c_str());
        std::printf("  %g deg  %-10s %-18s %-4s %s\n", step, o.scenes[si].name.c_str(),
                    case_label(c).c_str(), c.has_backend ? poly_backend_name(c.backend) : "-",
                    row.supported ? (format("median %.2f ms, frame 0 %.2f ms", row.med.total,
                                            row.frames[0].ms_total) +
                                     two)
                                        .c_str()
                                  : "unsupported");
        std::fflush(stdout);
        rows.push_back(std::move(row));
      }
  compute_ratios(rows);
  const std::vector<PassComparison> comps = compare_passes(o, rows);
  print_tables(o, rows);
  print_pass_comparison(o, rows, comps);
  print_paper_table();

  if (json_file) {
    write_table1_json(*json_file, o, vol, rows, comps, have_gl);
    json_file->commit();
    std::printf("json: %s\n", o.json.c_str());
  }
  return 0;
}

}  // namespace iscli
