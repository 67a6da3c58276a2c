/**
 * \file fuzz_capi_sequence.cpp
 * \brief Fuzz target: a sequence of C API calls chosen by the input.
 *
 * A volume (fuzz_volume.h: any type, dims, strides, matrix, rescale, flags,
 * sometimes invalid on purpose), a renderer with a viewport up to 64x64,
 * then up to 32 calls: cameras (orbit, axis-aligned, inside the volume,
 * raw matrices), isosurfaces (0..17, values at stored values, the range
 * ends, non-finite), every int and float parameter (in and out of bounds,
 * every method: the reserved ones may answer ISC_ERROR_UNSUPPORTED),
 * viewport changes, backgrounds, and up to 6 renders with fuzzed output
 * buffers (pitches, NULL outputs, depth modes, flags, stats sizes); small
 * orbit steps between renders exercise frame-to-frame reuse.
 *
 * Checked on every call: the status is one the header documents for it, a
 * failure leaves a non-empty message, a failed setter keeps the old value,
 * a failed render writes nothing, a successful one writes only inside the
 * rows (pitch padding and guard bytes untouched), never a NaN depth, window
 * z in [0,1], and statistics that add up.
 *
 * TODO(issue 7, clipping): fuzz the clip planes / box once they exist.
 */
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "fuzz_data.h"
#include "fuzz_volume.h"
#include "isocast.h"

using namespace iscfuzz;

namespace {

constexpr uint8_t kGuard = 0xA5;
constexpr uint64_t kPixelBudget = 4 * 64 * 64;
constexpr size_t kGuardBytes = 64;

bool isOneOf(isc_status s, std::initializer_list<isc_status> allowed) {
  for (isc_status a : allowed)
    if (s == a) return true;
  return false;
}

void checkFailure(isc_status s, isc_renderer *r,
                  std::initializer_list<isc_status> allowed, const char *call) {
  if (s == ISC_OK) return;
  if (!isOneOf(s, allowed)) {
    std::fprintf(stderr, "%s returned %s (%d): %s\n", call,
                 isc_status_string(s), int(s), isc_renderer_error_message(r));
    fail("undocumented status from", call);
  }
  ISC_FUZZ_CHECK(isc_renderer_error_message(r)[0] != '\0', call);
}

const isc_param kIntParams[] = {
    ISC_PARAM_METHOD,       ISC_PARAM_INTERSECT,   ISC_PARAM_SECANT_STEPS,
    ISC_PARAM_MINMAX_NODE,  ISC_PARAM_THREADS,     ISC_PARAM_BRICK,
    ISC_PARAM_POLY_BACKEND, ISC_PARAM_BSURF_BLOCK, ISC_PARAM_PARC_CELL};
const isc_param kFloatParams[] = {
    ISC_PARAM_STEP,         ISC_PARAM_MINMAX_BETA,
    ISC_PARAM_BSURF_MARGIN, ISC_PARAM_BSURF_MAX_ANGLE,
    ISC_PARAM_AMBIENT,      ISC_PARAM_DIFFUSE,
    ISC_PARAM_SPECULAR,     ISC_PARAM_SHININESS};

struct State {
  isc_renderer *r = nullptr;
  isc_volume *vol = nullptr;
  FuzzVolume *fv = nullptr;
  uint32_t w = 1, h = 1;
  Orbit orbit;
  bool saneCamera = false;  // built by isc_camera_*: window z must be in [0,1]
  int renders = 0;
  uint64_t pixels = 0;  // pixels asked for so far (the cost budget)
  int rendered = 0;     // successful renders
  uint64_t hits = 0;    // pixels hit in them
};

/** ISC_FUZZ_VERBOSE=1: one summary line per input (to judge seeds). */
bool verbose() {
  static const bool v = std::getenv("ISC_FUZZ_VERBOSE") != nullptr;
  return v;
}

void opCamera(Data &in, State &s, int kind) {
  isc_camera cam;
  std::memset(&cam, 0x5b, sizeof cam);
  isc_camera before = cam;
  isc_status st;
  if (kind == 0) {  // orbit, or a small step of the last one
    if (in.flag()) {
      s.orbit.azimuth += in.unit(-5, 5);
      s.orbit.elevation =
          std::max(-89.0, std::min(89.0, s.orbit.elevation + in.unit(-3, 3)));
    } else {
      s.orbit = makeOrbit(in);
    }
    const bool ok = orbitCamera(s.fv->desc, s.orbit, double(s.w) / s.h, &cam);
    if (!ok) {
      ISC_FUZZ_CHECK(std::memcmp(&cam, &before, sizeof cam) == 0,
                     "a failed camera helper changed *camera");
      return;
    }
    st = isc_renderer_set_camera(s.r, &cam);
    checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT},
                 "isc_renderer_set_camera");
    if (st == ISC_OK) s.saneCamera = true;
    return;
  }
  if (kind == 1) {  // the helpers with hostile arguments
    double eye[3], center[3], up[3];
    for (double *v : {eye, center, up})
      for (int a = 0; a < 3; ++a) v[a] = in.number(-50, 50);
    const double p = in.number(-10, 179), aspect = in.number(0, 4),
                 zn = in.number(-1, 10), zf = in.number(-1, 1000);
    st = in.flag()
             ? isc_camera_ortho(&cam, eye, center, up, p, aspect, zn, zf)
             : isc_camera_look_at(&cam, eye, center, up, p, aspect, zn, zf);
    ISC_FUZZ_CHECK(st == ISC_OK || st == ISC_ERROR_INVALID_ARGUMENT,
                   "camera helper status");
    if (st != ISC_OK) {
      ISC_FUZZ_CHECK(std::memcmp(&cam, &before, sizeof cam) == 0,
                     "a failed camera helper changed *camera");
      return;
    }
    for (int i = 0; i < 16; ++i)
      ISC_FUZZ_CHECK(
          std::isfinite(cam.view[i]) && std::isfinite(cam.projection[i]),
          "a camera helper returned non-finite matrices");
  } else {  // raw matrices
    for (int i = 0; i < 16; ++i) cam.view[i] = in.number(-2, 2);
    for (int i = 0; i < 16; ++i) cam.projection[i] = in.number(-2, 2);
  }
  st = isc_renderer_set_camera(s.r, in.range(0, 31) ? &cam : nullptr);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT},
               "isc_renderer_set_camera");
  if (st == ISC_OK) s.saneCamera = kind == 1;
}

void opIsosurfaces(Data &in, State &s) {
  isc_isosurface surfaces[ISC_MAX_ISOSURFACES + 2];
  const uint32_t count =
      uint32_t(in.range(0, 7) ? in.range(0, 2) : in.range(0, 18));
  double lo = 0, hi = 0;
  if (s.vol) isc_volume_value_range(s.vol, &lo, &hi);
  for (uint32_t i = 0; i < ISC_MAX_ISOSURFACES + 2; ++i) {
    double v;
    switch (in.range(0, 7)) {
      case 0:
        v = lo;
        break;
      case 1:
        v = hi;
        break;
      case 2:
        v = std::round(in.unit(lo, hi));
        break;  // a stored value, often
      case 3:
        v = in.rawFloat();
        break;
      case 4:
        v = in.number(lo - 1, hi + 1);
        break;
      default:
        v = in.unit(lo, hi);
        break;
    }
    surfaces[i].value = float(v);
    for (int c = 0; c < 4; ++c)
      surfaces[i].rgba[c] =
          in.range(0, 15) ? float(in.unit(0, 1)) : float(in.number(-1, 2));
  }
  const isc_status st = isc_renderer_set_isosurfaces(
      s.r, count || in.flag() ? surfaces : nullptr, count);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_UNSUPPORTED},
               "isc_renderer_set_isosurfaces");
  ISC_FUZZ_CHECK(!(st == ISC_OK && count > ISC_MAX_ISOSURFACES),
                 "too many isosurfaces accepted");
}

void opSetInt(Data &in, State &s) {
  isc_param p =
      kIntParams[in.range(0, sizeof kIntParams / sizeof kIntParams[0] - 1)];
  // Any value C++ allows for the enum (0..511: the enumerators need 9 bits);
  // C callers may pass more, which the library reads as plain bits.
  if (in.range(0, 15) == 0) p = static_cast<isc_param>(in.range(0, 511));
  double lo = 0, hi = 0;
  int isFloat = 0;
  const bool known = isc_param_bounds(p, &lo, &hi, nullptr, &isFloat) == ISC_OK;
  int32_t v = in.range(0, 7) ? int32_t(in.range(int64_t(lo), int64_t(hi)))
                             : int32_t(in.u32());
  // Thread counts above 2 only cost time on a 2-core machine.
  if (p == ISC_PARAM_THREADS && (v < 1 || v > 2)) v = 1 + (v & 1);
  // The GL backend creates an OSMesa context: rarely.
  if (p == ISC_PARAM_POLY_BACKEND && v == ISC_POLY_GL && in.range(0, 7))
    v = ISC_POLY_CPU;
  int32_t before = -12345, after = -12345;
  const bool readable = isc_renderer_get_int(s.r, p, &before) == ISC_OK;
  const isc_status st = isc_renderer_set_int(s.r, p, v);
  checkFailure(st, s.r,
               {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_UNSUPPORTED,
                ISC_ERROR_OUT_OF_MEMORY},
               "isc_renderer_set_int");
  ISC_FUZZ_CHECK(
      st != ISC_OK || (known && !isFloat && v >= lo && v <= hi),
      "set_int accepted an unknown parameter or a value out of bounds");
  if (readable) {
    ISC_FUZZ_CHECK(isc_renderer_get_int(s.r, p, &after) == ISC_OK, "get_int");
    ISC_FUZZ_CHECK(st == ISC_OK ? after == v : after == before,
                   "set_int: the value read back is wrong");
  }
}

void opSetFloat(Data &in, State &s) {
  isc_param p = kFloatParams[in.range(
      0, sizeof kFloatParams / sizeof kFloatParams[0] - 1)];
  if (in.range(0, 15) == 0) p = static_cast<isc_param>(in.range(0, 511));
  double lo = 0, hi = 0;
  int isFloat = 0;
  const bool known = isc_param_bounds(p, &lo, &hi, nullptr, &isFloat) == ISC_OK;
  float v = in.range(0, 7) ? float(in.unit(lo, hi)) : in.rawFloat();
  // Tiny steps are valid but make brute force slow: only on small viewports.
  if (p == ISC_PARAM_STEP && v < 0.25f && uint64_t(s.w) * s.h > 256) v = 0.25f;
  float before = -1, after = -1;
  const bool readable = isc_renderer_get_float(s.r, p, &before) == ISC_OK;
  const isc_status st = isc_renderer_set_float(s.r, p, v);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT}, "isc_renderer_set_float");
  ISC_FUZZ_CHECK(st != ISC_OK || (known && isFloat && std::isfinite(v) &&
                                  v >= float(lo) && v <= float(hi)),
                 "set_float accepted an unknown parameter or a bad value");
  if (readable) {
    ISC_FUZZ_CHECK(isc_renderer_get_float(s.r, p, &after) == ISC_OK,
                   "get_float");
    ISC_FUZZ_CHECK(std::memcmp(st == ISC_OK ? &v : &before, &after, 4) == 0,
                   "set_float: the value read back is wrong");
  }
}

void opViewport(Data &in, State &s) {
  uint32_t w = uint32_t(in.range(1, 64)), h = uint32_t(in.range(1, 64));
  if (in.range(0, 15) == 0)
    w = in.flag() ? 0 : ISC_MAX_VIEWPORT + uint32_t(in.range(1, 9));
  const isc_status st = isc_renderer_set_viewport(s.r, w, h);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_OUT_OF_MEMORY},
               "isc_renderer_set_viewport");
  ISC_FUZZ_CHECK(st != ISC_OK || (w >= 1 && w <= 64),
                 "a bad viewport was accepted");
  if (st == ISC_OK) s.w = w, s.h = h;
}

void opBackground(Data &in, State &s) {
  float rgba[4];
  for (float &c : rgba)
    c = in.range(0, 15) ? float(in.unit(0, 1)) : float(in.number(-1, 2));
  const isc_status st =
      isc_renderer_set_background(s.r, in.range(0, 31) ? rgba : nullptr);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT},
               "isc_renderer_set_background");
}

/** plain: both outputs, exact pitches, eye depth, stats (the last render). */
void opRender(Data &in, State &s, bool plain = false) {
  const uint32_t w = s.w, h = s.h;
  // At most 6 renders and 4 full 64x64 frames per input, so that inputs
  // stay fast under the sanitizers (the fuzzer drifts towards slow ones).
  if (!plain && (s.renders >= 6 || s.pixels + uint64_t(w) * h > kPixelBudget))
    return;
  ++s.renders;
  s.pixels += uint64_t(w) * h;
  const uint8_t mode = plain ? 0xff : in.u8();
  const bool withRgba = (mode & 3) != 0, withDepth = (mode & 12) != 0;
  size_t rgbaPitch =
      size_t(w) * 4 + size_t(in.range(0, 3)) * (in.flag() ? 1 : 4);
  size_t depthPitch =
      size_t(w) * 4 + size_t(in.range(0, 2)) * (in.flag() ? 1 : 4);
  if (!plain && in.range(0, 15) == 0) rgbaPitch = size_t(in.range(0, 4 * w));
  if (!plain && in.range(0, 15) == 0) depthPitch = size_t(in.range(0, 4 * w));
  // Rows plus guards on either side; the depth buffer stays 4-aligned at
  // its start unless the input says otherwise.
  std::vector<uint8_t> rgbaBuf(rgbaPitch * h + 2 * kGuardBytes, kGuard);
  std::vector<float> depthStore((depthPitch * h + 2 * kGuardBytes) / 4 + 2);
  uint8_t *depthBytes = reinterpret_cast<uint8_t *>(depthStore.data());
  std::memset(depthBytes, kGuard, depthStore.size() * 4);
  const size_t misalign =
      !plain && in.range(0, 31) == 0 ? size_t(in.range(1, 3)) : 0;
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = withRgba ? rgbaBuf.data() + kGuardBytes : nullptr;
  fb.rgba_pitch = rgbaPitch;
  fb.depth =
      withDepth ? reinterpret_cast<float *>(depthBytes + kGuardBytes + misalign)
                : nullptr;
  fb.depth_pitch = depthPitch;
  fb.depth_mode = plain             ? int32_t(ISC_DEPTH_EYE)
                  : in.range(0, 15) ? int32_t(in.range(0, 1))
                                    : int32_t(in.u32());
  fb.flags = plain ? 0u : in.range(0, 15) ? uint32_t(in.range(0, 1)) : in.u32();
  if (!plain && in.range(0, 31) == 0)
    fb.struct_size = uint32_t(in.range(0, 200));
  isc_frame_stats stats;
  isc_frame_stats_init(&stats);
  const bool withStats = plain || in.flag();
  if (!plain && in.range(0, 15) == 0)
    stats.struct_size = uint32_t(in.range(0, sizeof stats + 8));
  const std::vector<uint8_t> rgbaBefore = rgbaBuf;
  const std::vector<uint8_t> depthBefore(depthBytes,
                                         depthBytes + depthStore.size() * 4);
  const isc_volume *vol = plain || in.range(0, 31) ? s.vol : nullptr;
  const isc_status st =
      isc_renderer_render(s.r, vol, plain || in.range(0, 63) ? &fb : nullptr,
                          withStats ? &stats : nullptr);
  checkFailure(st, s.r,
               {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_INVALID_OPERATION,
                ISC_ERROR_OUT_OF_MEMORY},
               "isc_renderer_render");
  if (st != ISC_OK) {
    ISC_FUZZ_CHECK(rgbaBuf == rgbaBefore, "a failed render wrote the image");
    ISC_FUZZ_CHECK(
        std::memcmp(depthBytes, depthBefore.data(), depthBefore.size()) == 0,
        "a failed render wrote the depth buffer");
    return;
  }
  ++s.rendered;
  if (withStats && stats.struct_size == sizeof stats) s.hits += stats.rays_hit;
  // Only the rows' first 4*w bytes may change.
  if (withRgba)
    for (size_t i = 0; i < rgbaBuf.size(); ++i) {
      const bool inRow = i >= kGuardBytes && i < kGuardBytes + rgbaPitch * h &&
                         (i - kGuardBytes) % rgbaPitch < size_t(w) * 4;
      if (!inRow)
        ISC_FUZZ_CHECK(rgbaBuf[i] == kGuard,
                       "render wrote outside the image rows");
    }
  uint64_t finite = 0;
  if (withDepth) {
    const size_t start = kGuardBytes + misalign;
    for (size_t i = 0; i < depthBefore.size(); ++i) {
      const bool inRow = i >= start && i < start + depthPitch * h &&
                         (i - start) % depthPitch < size_t(w) * 4;
      if (!inRow)
        ISC_FUZZ_CHECK(depthBytes[i] == kGuard,
                       "render wrote outside the depth rows");
    }
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        float d;
        std::memcpy(&d, depthBytes + start + y * depthPitch + x * 4, 4);
        ISC_FUZZ_CHECK(!std::isnan(d), "NaN depth");
        if (fb.depth_mode == ISC_DEPTH_WINDOW_Z) {
          ISC_FUZZ_CHECK(!s.saneCamera || (d >= -1e-4f && d <= 1.0f + 1e-4f),
                         "window z outside [0,1]");
          finite += d < 1.0f;
        } else {
          ISC_FUZZ_CHECK(!(d == -HUGE_VALF), "eye depth -inf");
          finite += std::isfinite(d);
        }
      }
  }
  if (withStats && stats.struct_size == sizeof stats) {
    ISC_FUZZ_CHECK(stats.rays_cast + stats.rays_ruled_out == uint64_t(w) * h,
                   "rays_cast + rays_ruled_out != pixels");
    ISC_FUZZ_CHECK(stats.rays_hit <= stats.rays_cast, "rays_hit > rays_cast");
    if (withDepth && fb.depth_mode == ISC_DEPTH_EYE)
    {
      if (finite != stats.rays_hit && std::getenv("ISC_FUZZ_VERBOSE")) {
        int32_t method = -1, backend = -1;
        isc_renderer_get_int(s.r, ISC_PARAM_METHOD, &method);
        isc_renderer_get_int(s.r, ISC_PARAM_POLY_BACKEND, &backend);
        std::fprintf(stderr, "method %d backend %d: %llu finite depths, rays_hit %llu, cast %llu\n",
                     method, backend, (unsigned long long)finite,
                     (unsigned long long)stats.rays_hit, (unsigned long long)stats.rays_cast);
      }
      ISC_FUZZ_CHECK(finite == stats.rays_hit, "rays_hit != finite depths");
    }
    ISC_FUZZ_CHECK(stats.ms_total >= 0 && std::isfinite(stats.ms_total),
                   "ms_total");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  Data in(data, size);
  FuzzVolume fv;
  makeVolume(in, true, &fv);
  isc_volume *vol = isc_volume_create(&fv.desc);
  if (!vol) {
    const isc_status st = isc_last_status();
    ISC_FUZZ_CHECK(st == ISC_ERROR_INVALID_ARGUMENT || st == ISC_ERROR_LIMIT ||
                       st == ISC_ERROR_OUT_OF_MEMORY,
                   "isc_volume_create: undocumented status");
    ISC_FUZZ_CHECK(isc_last_error_message()[0] != '\0',
                   "isc_volume_create: no message");
    ISC_FUZZ_CHECK(!fv.expectValid || st == ISC_ERROR_LIMIT,
                   "isc_volume_create refused a valid description");
    ISC_FUZZ_CHECK(st != ISC_ERROR_LIMIT || fv.limitLowered,
                   "LIMIT under the default limit");
    // Go on with a renderer and no volume: renders must refuse.
  } else {
    ISC_FUZZ_CHECK(
        isc_last_status() == ISC_OK && isc_last_error_message()[0] == '\0',
        "a successful create left an error");
    double lo = 0, hi = 0;
    ISC_FUZZ_CHECK(isc_volume_value_range(vol, &lo, &hi) == ISC_OK,
                   "value_range");
    // +-Inf voxels give an infinite range; NaN voxels are ignored.
    ISC_FUZZ_CHECK(!std::isnan(lo) && !std::isnan(hi) && lo <= hi,
                   "value range");
    ISC_FUZZ_CHECK(isc_volume_memory_bytes(vol) > 0, "memory_bytes");
    ISC_FUZZ_CHECK(
        isc_volume_value_range(vol, nullptr, &hi) == ISC_ERROR_INVALID_ARGUMENT,
        "value_range(NULL)");
  }

  uint32_t w = uint32_t(in.range(1, 64)), h = uint32_t(in.range(1, 64));
  if (in.range(0, 31) == 0) {  // a bad viewport at create
    isc_renderer *bad =
        isc_renderer_create(in.flag() ? 0 : ISC_MAX_VIEWPORT + 1, h);
    ISC_FUZZ_CHECK(!bad && isc_last_status() == ISC_ERROR_INVALID_ARGUMENT,
                   "isc_renderer_create accepted a bad viewport");
  }
  State s;
  s.r = isc_renderer_create(w, h);
  ISC_FUZZ_CHECK(s.r != nullptr, "isc_renderer_create");
  s.vol = vol;
  s.fv = &fv;
  s.w = w;
  s.h = h;
  ISC_FUZZ_CHECK(isc_renderer_set_int(s.r, ISC_PARAM_THREADS, 1) == ISC_OK,
                 "threads 1");
  if (vol) {  // a camera that sees the volume, and a surface in its range
    s.orbit = makeOrbit(in);
    isc_camera cam;
    if (orbitCamera(fv.desc, s.orbit, double(w) / h, &cam) &&
        isc_renderer_set_camera(s.r, &cam) == ISC_OK)
      s.saneCamera = true;
    double lo, hi;
    isc_volume_value_range(vol, &lo, &hi);
    isc_isosurface surf = {float(lo + (hi - lo) * in.unit(0, 1)),
                           {1, 0.9f, 0.8f, 1}};
    isc_renderer_set_isosurfaces(s.r, &surf, 1);
  }

  for (int op = 0; op < 32 && !in.empty(); ++op) {
    switch (in.u8() % 12) {
      case 0:
        opCamera(in, s, 0);
        break;
      case 1:
        opCamera(in, s, 1);
        break;
      case 2:
        opCamera(in, s, 2);
        break;
      case 3:
        opIsosurfaces(in, s);
        break;
      case 4:
      case 5:
        opSetInt(in, s);
        break;
      case 6:
        opSetFloat(in, s);
        break;
      case 7:
        opViewport(in, s);
        break;
      case 8:
        opBackground(in, s);
        break;
      default:
        opRender(in, s);
        break;
    }
  }
  // A last render of whatever state the sequence left.
  s.renders = std::min(s.renders, 5);
  opRender(in, s, true);

  if (verbose())
    std::fprintf(stderr,
                 "capi_sequence: volume %s (%s), viewport %ux%u, %d of %d "
                 "renders ok, %llu hits\n",
                 vol ? "ok" : "refused", vol ? "" : isc_last_error_message(),
                 s.w, s.h, s.rendered, s.renders, (unsigned long long)s.hits);
  // NULL handles everywhere: clear statuses, never a crash.
  ISC_FUZZ_CHECK(isc_renderer_render(nullptr, vol, nullptr, nullptr) ==
                     ISC_ERROR_INVALID_ARGUMENT,
                 "render(NULL)");
  isc_renderer_destroy(s.r);
  isc_volume_destroy(vol);
  return 0;
}
