// brick_bench: memory bricking measured side by side (docs/bricking.md).
//
// A test-only program on the library's internals (isocast_core): it renders
// the same turntable frames with bricking off and with each brick size in
// turn, frame by frame, so that machine noise hits every
// configuration alike, and prints median frame times, ratios to "off" and
// the bricked copies' bytes. It checks that every configuration gives the
// same image as "off" (byte for byte).
//
//   brick_bench [--volume PATH --dims X Y Z] [--size WxH] [--frames N]
//               [--threads N] [--elevation E] [--iso-list name=v,...]
//               [--methods brute,minmax] [--configs off,4,8,16]
//
// (Commit 50cd4fe also took apron:B / parker:B, both layouts;
// docs/bricking.md has both layouts' figures.)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "render/renderer.h"
#include "volume/bricked.h"
#include "volume/volume.h"
#include "volume_file.h"

namespace {

struct Config {
  std::string name;
  bool brick = false;
  isc::BrickSpec spec;
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t a = 0;
  for (;;) {
    size_t b = s.find(sep, a);
    out.push_back(s.substr(a, b - a));
    if (b == std::string::npos) return out;
    a = b + 1;
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

isc_camera orbit(const int dims[3], double azDeg, double elDeg, double aspect) {
  const glm::dvec3 c(0.5 * (dims[0] - 1), 0.5 * (dims[1] - 1), 0.5 * (dims[2] - 1));
  const double r = std::max(1.0, glm::length(c));
  const double az = glm::radians(azDeg), el = glm::radians(elDeg);
  const glm::dvec3 dir(std::cos(el) * std::sin(az), -std::cos(el) * std::cos(az), std::sin(el));
  const glm::dvec3 up(-std::sin(el) * std::sin(az), std::sin(el) * std::cos(az), std::cos(el));
  const double fovy = glm::radians(30.0);
  const double half = std::min(0.5 * fovy, std::atan(std::tan(0.5 * fovy) * aspect));
  const double dist = r / std::sin(half);
  const glm::dmat4 view = glm::lookAt(c + dist * dir, c, up);
  const glm::dmat4 proj = glm::perspective(fovy, aspect, dist - r * 1.01, dist + r * 1.01);
  isc_camera cam;
  std::memcpy(cam.view, &view[0][0], sizeof cam.view);
  std::memcpy(cam.projection, &proj[0][0], sizeof cam.projection);
  return cam;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(ISC_SHARED_DATA_DIR) + "/vhm_hip_ct8.raw.gz";
  int dims[3] = {512, 512, 400};
  int w = 512, h = 512, frames = 12, threads = 2;
  double elevation = 20;
  std::string isoList = "bone=83,skin=40", methods = "brute,minmax";
  std::string configs = "off,4,8,16";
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
    else if (a == "--elevation") elevation = std::stod(next());
    else if (a == "--iso-list") isoList = next();
    else if (a == "--methods") methods = next();
    else if (a == "--configs") configs = next();
    else { std::fprintf(stderr, "unknown option %s (see the source's header)\n", a.c_str()); return 2; }
  }
  const uint64_t bytes = uint64_t(dims[0]) * dims[1] * dims[2];
  std::vector<uint8_t> vox = iscli::is_gzip_path(path) ? iscli::read_exact_gzip_file(path, bytes)
                                                       : iscli::read_exact_raw_file(path, bytes);
  isc_volume_desc d;
  isc::initVolumeDesc(d);
  d.type = ISC_VOXEL_UINT8;
  d.data = vox.data();
  d.data_bytes = vox.size();
  for (int k = 0; k < 3; ++k) d.dims[k] = uint64_t(dims[k]);
  auto vol = isc::Volume::create(d);

  std::vector<Config> cfgs;
  for (const std::string& c : split(configs, ',')) {
    Config cf;
    cf.name = c;
    if (c != "off") {
      cf.brick = true;
      cf.spec.size = std::stoi(c);
    }
    cfgs.push_back(cf);
  }
  std::printf("volume %s %dx%dx%d uint8 (%llu voxel bytes), image %dx%d, %d frames "
              "(azimuth 30 + 5/frame, elevation %g), %d threads\n\n",
              path.c_str(), dims[0], dims[1], dims[2], (unsigned long long)bytes, w, h,
              frames, elevation, threads);
  std::printf("%-12s %10s %10s %8s %12s\n", "config", "build ms", "MB", "% voxels", "brick bytes");
  for (const Config& c : cfgs) {
    if (!c.brick) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const isc::BrickedVolume& b = vol->bricked(c.spec);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%-12s %10.0f %10.1f %8.1f %12llu\n", c.name.c_str(), ms, b.memoryBytes() / 1048576.0,
                100.0 * double(b.memoryBytes()) / double(bytes), (unsigned long long)b.memoryBytes());
  }
  std::printf("\n");

  isc::Renderer r{uint32_t(w), uint32_t(h)};
  r.setInt(ISC_PARAM_THREADS, threads);
  std::vector<uint8_t> rgba(size_t(w) * h * 4), ref(rgba.size());
  std::vector<float> depth(size_t(w) * h);
  isc_frame_buffers fb;
  std::memset(&fb, 0, sizeof fb);
  fb.struct_size = sizeof fb;
  fb.rgba = rgba.data();
  fb.rgba_pitch = size_t(w) * 4;
  fb.depth = depth.data();
  fb.depth_pitch = size_t(w) * 4;
  fb.depth_mode = ISC_DEPTH_EYE;
  bool allSame = true;
  for (const std::string& scene : split(isoList, ',')) {
    const auto kv = split(scene, '=');
    isc_isosurface s;
    std::memset(&s, 0, sizeof s);
    s.value = std::stod(kv.back());
    s.rgba[0] = s.rgba[1] = s.rgba[2] = s.rgba[3] = 1.0f;
    r.setIsosurfaces(&s, 1);
    for (const std::string& m : split(methods, ',')) {
      r.setInt(ISC_PARAM_METHOD, m == "brute" ? ISC_METHOD_BRUTE : ISC_METHOD_MINMAX);
      std::vector<std::vector<double>> ms(cfgs.size());
      for (int f = -1; f < frames; ++f) {  // frame -1: warm-up, not counted
        const isc_camera cam = orbit(dims, 30.0 + 5.0 * std::max(f, 0), elevation, double(w) / h);
        r.setCamera(cam);
        for (size_t c = 0; c < cfgs.size(); ++c) {
          if (cfgs[c].brick) isc::setDefaultBrickSpecForBench(cfgs[c].spec);
          r.setInt(ISC_PARAM_BRICK, cfgs[c].brick ? ISC_BRICK_ON : ISC_BRICK_OFF);
          isc_frame_stats st;
          std::memset(&st, 0, sizeof st);
          st.struct_size = sizeof st;
          const auto t0 = std::chrono::steady_clock::now();
          r.render(*vol, fb, &st);
          const double t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          if (f >= 0) ms[c].push_back(t);
          if (c == 0) ref = rgba;
          else if (rgba != ref) allSame = false;
        }
      }
      const double base = median(ms[0]);
      std::printf("%s=%s %-7s", kv.front().c_str(), kv.back().c_str(), m.c_str());
      for (size_t c = 0; c < cfgs.size(); ++c)
        std::printf("  %s %.1f ms (x%.2f)", cfgs[c].name.c_str(), median(ms[c]), base / median(ms[c]));
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  std::printf("\nimages identical to the first config: %s\n", allSame ? "yes" : "NO");
  return allSame ? 0 : 1;
}
