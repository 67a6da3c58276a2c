// bsurf_accuracy: how far isbs-full images are from minmax images of the
// same views (docs/bsurf.md, docs/results.md), and what it costs.
//
// Through the public C API: one isbs-full renderer carries its bounding
// surface along a turntable (the orbit camera's azimuth advancing STEP
// degrees per frame); a minmax renderer renders the same views. A pixel
// differs when any channel differs by more than 2/255. Per scene, step
// and setting it prints the differing pixels (count and fraction of all
// pixels of frames 1..N), full frames, and median frame times of both.
//
//   bsurf_accuracy [--volume PATH --dims X Y Z] [--size WxH] [--frames N]
//                  [--threads N] [--iso-list name=v,...] [--steps 5,20,45,90]
//                  [--margins 2] [--blocks 1] [--max-angle DEG]
//                  [--backend cpu|gl]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "isocast.h"
#include "volume_file.h"

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t a = 0;
  for (;;) {
    const size_t b = s.find(sep, a);
    out.push_back(s.substr(a, b - a));
    if (b == std::string::npos) return out;
    a = b + 1;
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

isc_camera orbit(const int dims[3], double azDeg, double elDeg) {
  const glm::dvec3 c(0.5 * (dims[0] - 1), 0.5 * (dims[1] - 1), 0.5 * (dims[2] - 1));
  const double r = std::max(1.0, glm::length(c));
  const double az = glm::radians(azDeg), el = glm::radians(elDeg);
  const glm::dvec3 dir(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
  const double fovy = glm::radians(30.0);
  const double dist = r / std::sin(0.5 * fovy);
  const glm::dmat4 view = glm::lookAt(c + dist * dir, c, glm::dvec3(0, 0, 1));
  const glm::dmat4 proj = glm::perspective(fovy, 1.0, dist - r * 1.01, dist + r * 1.01);
  isc_camera cam;
  std::memcpy(cam.view, &view[0][0], sizeof cam.view);
  std::memcpy(cam.projection, &proj[0][0], sizeof cam.projection);
  return cam;
}

void check(isc_status s, const char* what) {
  if (s != ISC_OK) {
    std::fprintf(stderr, "%s: %s (%s)\n", what, isc_status_string(s), isc_last_error_message());
    std::exit(1);
  }
}

struct Target {
  isc_renderer* r;
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  isc_frame_buffers fb;
  isc_frame_stats stats;
  Target(int w, int h) : r(isc_renderer_create(uint32_t(w), uint32_t(h))), rgba(size_t(w) * h * 4), depth(size_t(w) * h) {
    if (!r) check(isc_last_status(), "isc_renderer_create");
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = size_t(w) * 4;
    fb.depth = depth.data();
    fb.depth_pitch = size_t(w) * 4;
    fb.depth_mode = ISC_DEPTH_EYE;
  }
  ~Target() { isc_renderer_destroy(r); }
  void render(const isc_volume* v) {
    isc_frame_stats_init(&stats);
    check(isc_renderer_render(r, v, &fb, &stats), "isc_renderer_render");
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(ISC_SHARED_DATA_DIR) + "/vhm_hip_ct8.raw.gz";
  int dims[3] = {512, 512, 400};
  int w = 256, h = 256, frames = 36, threads = 2;
  std::string isoList = "bone=83,skin=40", steps = "5,20,45,90", margins = "2", blocks = "1";
  std::string backend = "cpu";
  double maxAngle = 180.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--volume") path = next();
    else if (a == "--dims") for (int k = 0; k < 3; ++k) dims[k] = std::stoi(next());
    else if (a == "--size") { const auto p = split(next(), 'x'); w = std::stoi(p[0]); h = std::stoi(p[1]); }
    else if (a == "--frames") frames = std::stoi(next());
    else if (a == "--threads") threads = std::stoi(next());
    else if (a == "--iso-list") isoList = next();
    else if (a == "--steps") steps = next();
    else if (a == "--margins") margins = next();
    else if (a == "--blocks") blocks = next();
    else if (a == "--max-angle") maxAngle = std::stod(next());
    else if (a == "--backend") backend = next();
    else { std::fprintf(stderr, "unknown option %s (see the source's header)\n", a.c_str()); return 2; }
  }
  const uint64_t bytes = uint64_t(dims[0]) * dims[1] * dims[2];
  std::vector<uint8_t> vox = iscli::is_gzip_path(path) ? iscli::read_exact_gzip_file(path, bytes)
                                                       : iscli::read_exact_raw_file(path, bytes);
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_UINT8;
  d.data = vox.data();
  d.data_bytes = vox.size();
  for (int k = 0; k < 3; ++k) d.dims[k] = uint64_t(dims[k]);
  isc_volume* vol = isc_volume_create(&d);
  if (!vol) check(isc_last_status(), "isc_volume_create");

  std::printf("volume %s %dx%dx%d, image %dx%d, %d frames after the first, azimuth 30 + STEP per "
              "frame, elevation 20, %d threads, backend %s, max angle %g\n\n",
              path.c_str(), dims[0], dims[1], dims[2], w, h, frames, threads, backend.c_str(), maxAngle);
  std::printf("%-6s %5s %6s %5s %10s %10s %23s %6s %10s %10s %8s\n", "scene", "step", "margin", "block",
              "differ", "fraction", "lost/gained/later/earl", "full", "isbs ms", "minmax ms", "ratio");
  for (const std::string& scene : split(isoList, ',')) {
    const auto kv = split(scene, '=');
    const double iso = std::stod(kv.back());
    for (const std::string& st : split(steps, ','))
      for (const std::string& mg : split(margins, ','))
        for (const std::string& bk : split(blocks, ',')) {
          Target a(w, h), b(w, h);
          const isc_isosurface s = {float(iso), {0.9f, 0.85f, 0.8f, 1.0f}};
          for (Target* t : {&a, &b}) {
            check(isc_renderer_set_isosurfaces(t->r, &s, 1), "set_isosurfaces");
            check(isc_renderer_set_int(t->r, ISC_PARAM_THREADS, threads), "threads");
          }
          check(isc_renderer_set_int(a.r, ISC_PARAM_METHOD, ISC_METHOD_ISBS_FULL), "method");
          check(isc_renderer_set_int(a.r, ISC_PARAM_POLY_BACKEND, backend == "gl" ? ISC_POLY_GL : ISC_POLY_CPU),
                "backend");
          check(isc_renderer_set_float(a.r, ISC_PARAM_BSURF_MARGIN, std::stof(mg)), "margin");
          check(isc_renderer_set_int(a.r, ISC_PARAM_BSURF_BLOCK, std::stoi(bk)), "block");
          check(isc_renderer_set_float(a.r, ISC_PARAM_BSURF_MAX_ANGLE, float(maxAngle)), "max angle");
          check(isc_renderer_set_int(b.r, ISC_PARAM_METHOD, ISC_METHOD_MINMAX), "method");
          size_t differ = 0, pixels = 0, full = 0, lost = 0, gained = 0, later = 0, earlier = 0;
          std::vector<double> ta, tb;
          for (int f = 0; f <= frames; ++f) {
            const isc_camera cam = orbit(dims, 30.0 + f * std::stod(st), 20.0);
            check(isc_renderer_set_camera(a.r, &cam), "camera");
            check(isc_renderer_set_camera(b.r, &cam), "camera");
            a.render(vol);
            b.render(vol);
            if (f == 0) continue;  // the first frame is a full frame of both
            ta.push_back(a.stats.ms_total);
            tb.push_back(b.stats.ms_total);
            full += a.stats.full_frame;
            for (size_t i = 0; i < a.rgba.size(); i += 4) {
              bool diff = false;
              for (int c = 0; c < 4; ++c) diff |= std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])) > 2;
              differ += diff;
              if (!diff) continue;
              const float da = a.depth[i / 4], db = b.depth[i / 4];
              if (std::isinf(da) && !std::isinf(db)) ++lost;
              else if (!std::isinf(da) && std::isinf(db)) ++gained;
              else if (da > db) ++later;
              else ++earlier;
            }
            pixels += size_t(w) * h;
          }
          char kinds[64];
          std::snprintf(kinds, sizeof kinds, "%zu/%zu/%zu/%zu", lost, gained, later, earlier);
          std::printf("%-6s %5s %6s %5s %10zu %9.4f%% %23s %6zu %10.2f %10.2f %7.2fx\n", kv.front().c_str(),
                      st.c_str(), mg.c_str(), bk.c_str(), differ, 100.0 * double(differ) / double(pixels),
                      kinds, full, median(ta), median(tb), median(tb) / median(ta));
          std::fflush(stdout);
        }
  }
  isc_volume_destroy(vol);
  return 0;
}
