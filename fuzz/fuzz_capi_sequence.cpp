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
 * Inputs that begin with kV03Marker ("v3") are v0.3 programs: their calls
 * also set several isosurfaces (unsorted, equal values, opacity 0, up to
 * 16 and too many), the opacity threshold and cap parameters, clip planes
 * (valid, zero-normal, non-finite) and clip boxes (each mode, singular,
 * non-affine, lo > hi, bad struct_size), render over host depth buffers
 * (both conventions, NaN, infinities, out-of-range values, bad pitch,
 * alignment or mode) and pick pixels (in and outside the viewport, NULL
 * arguments, short and long result structs). Other inputs are read as
 * they were before v0.3, so the regress-* inputs keep what they found.
 *
 * Checked on every call: the status is one the header documents for it
 * (exactly the one it promises for isosurfaces, clip planes, clip boxes,
 * host depth and picks; either for a box whose invertibility is a matter
 * of rounding), a failure leaves a non-empty message, a failed
 * setter keeps the old value (read back, or for state without a getter
 * by picks before and after), a failed render writes nothing and changes
 * no pick, a successful one writes only inside the rows (pitch padding and
 * guard bytes untouched), never a NaN depth, window z in [0,1], eye depth
 * -inf only under a host's -inf, no output depth behind the host's depth,
 * the host buffer unchanged, and statistics that add up. A pick writes
 * only on success and only its struct_size bytes, a miss is all zeros, a
 * hit names a given surface of non-zero opacity (the first of equal
 * values), a cap only under clipping with caps on, finite position and
 * unit normal (facing the eye), and after a render that shows what minmax
 * shows (minmax; brute and parc unless the value range overflows) every
 * pick of a pixel grid agrees with the frame (checkPicksAgainstFrame).
 */
#include <cfloat>
#include <cmath>
#include <cstdarg>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "fuzz_data.h"
#include "fuzz_volume.h"
#include "isocast.h"

using namespace iscfuzz;

namespace {

constexpr uint8_t kGuard = 0xA5;
constexpr uint64_t kPixelBudget = 4 * 64 * 64;
constexpr size_t kGuardBytes = 64;
/** The first bytes of a v0.3 program (no committed older input starts so). */
constexpr uint8_t kV03Marker[2] = {'v', '3'};
constexpr int kOpsV02 = 12, kOpsV03 = 17;
/** Pixels per side of the grid checkPicksAgainstFrame picks (all pixels of
 *  views up to this size squared). */
constexpr uint32_t kPickGrid = 8;
/** A pick's depth (double) against the frame's eye depth (float): the
 *  float's rounding (2^-24 relative; 1e-6 leaves room for a few ulps) and
 *  the double arithmetic of the two ways to the same point (the frame
 *  multiplies view and index_to_world first, the pick the world point),
 *  bounded by 1e-9 of the largest terms either may sum for z_eye over the
 *  box (zEyeTerms; far above their 1e-16 rounding, far below any real
 *  difference of surface with sane matrices). */
constexpr double kPickDepthRel = 1e-6, kPickDepthTermRel = 1e-9;
/** An output depth against the host's depth it must not pass: float
 *  rounding of the same point reached by two ways (a few ulps). */
constexpr double kHostDepthRel = 1e-6, kHostWindowAbs = 1e-6;

bool isOneOf(isc_status s, std::initializer_list<isc_status> allowed) {
  for (isc_status a : allowed)
    if (s == a) return true;
  return false;
}

/** ISC_FUZZ_VERBOSE=1: the calls in words and a summary line per input. */
bool verbose() {
  static const bool v = std::getenv("ISC_FUZZ_VERBOSE") != nullptr;
  return v;
}

__attribute__((format(printf, 1, 2))) void note(const char *fmt, ...) {
  if (!verbose()) return;
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(stderr, fmt, ap);
  va_end(ap);
  std::fputc('\n', stderr);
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

/** A call whose status the header fixes: exactly `expected`. */
void checkStatus(isc_status st, isc_status expected, isc_renderer *r,
                 const char *call) {
  if (st != expected) {
    std::fprintf(stderr, "%s returned %s, the header says %s: %s\n", call,
                 isc_status_string(st), isc_status_string(expected),
                 isc_renderer_error_message(r));
    fail("wrong status from", call);
  }
  if (st != ISC_OK)
    ISC_FUZZ_CHECK(isc_renderer_error_message(r)[0] != '\0', call);
}

// The parameters older inputs choose from (their order fixes what those
// inputs mean), then those of v0.3.
const isc_param kIntParams[] = {
    ISC_PARAM_METHOD,       ISC_PARAM_INTERSECT,   ISC_PARAM_SECANT_STEPS,
    ISC_PARAM_MINMAX_NODE,  ISC_PARAM_THREADS,     ISC_PARAM_BRICK,
    ISC_PARAM_POLY_BACKEND, ISC_PARAM_BSURF_BLOCK, ISC_PARAM_PARC_CELL,
    ISC_PARAM_CAP};
const isc_param kFloatParams[] = {
    ISC_PARAM_STEP,         ISC_PARAM_MINMAX_BETA,
    ISC_PARAM_BSURF_MARGIN, ISC_PARAM_BSURF_MAX_ANGLE,
    ISC_PARAM_AMBIENT,      ISC_PARAM_DIFFUSE,
    ISC_PARAM_SPECULAR,     ISC_PARAM_SHININESS,
    ISC_PARAM_OPACITY_THRESHOLD, ISC_PARAM_CAP_LEVEL,
    ISC_PARAM_CAP_WIDTH};
constexpr size_t kIntParamsV02 = 9, kFloatParamsV02 = 8;

struct State {
  isc_renderer *r = nullptr;
  isc_volume *vol = nullptr;
  FuzzVolume *fv = nullptr;
  uint32_t w = 1, h = 1;
  Orbit orbit;
  bool saneCamera = false;  // built by isc_camera_*: window z must be in [0,1]
  bool cameraKnown = false;
  isc_camera camera;        // the renderer's, when cameraKnown
  bool v03 = false;         // the input is a v0.3 program
  // Stored values 1e38 or more apart (or infinite): sampled lerps may
  // overflow, so brute and parc may differ from minmax (docs/reliability.md,
  // findings 13, 18).
  bool rangeOverflows = false;
  // The surfaces last accepted, as given (picks name indices into them).
  std::vector<isc_isosurface> surfaces;
  bool planes = false, box = false;  // clip state accepted
  int renders = 0;
  uint64_t pixels = 0;  // pixels asked for so far (the cost budget)
  int rendered = 0;     // successful renders
  uint64_t hits = 0;    // pixels hit in them
  int picks = 0, pickHits = 0, framePicks = 0;
};

bool perspective(const State &s) { return isPerspective(s.camera); }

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
    if (st == ISC_OK) s.saneCamera = s.cameraKnown = true, s.camera = cam;
    note("set_camera orbit az %g el %g dist %g ortho %d: %s", s.orbit.azimuth,
         s.orbit.elevation, s.orbit.distance, int(s.orbit.ortho),
         isc_status_string(st));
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
  const bool given = in.range(0, 31) != 0;
  st = isc_renderer_set_camera(s.r, given ? &cam : nullptr);
  checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT},
               "isc_renderer_set_camera");
  if (st == ISC_OK) {
    s.saneCamera = kind == 1;
    s.cameraKnown = true;
    s.camera = cam;
  }
  note("set_camera %s: %s", kind == 1 ? "helper" : "raw matrices",
       isc_status_string(st));
  if (st == ISC_OK && verbose()) {
    std::fprintf(stderr, "  view");
    for (double v : cam.view) std::fprintf(stderr, " %.17g", v);
    std::fprintf(stderr, "\n  projection");
    for (double v : cam.projection) std::fprintf(stderr, " %.17g", v);
    std::fprintf(stderr, "\n");
  }
}

/** What a pick reports at a few pixels: for state without a getter, a
 *  failed call must leave all of it as it was. */
struct PickProbe {
  isc_status st[3];
  isc_pick_result res[3];
};

PickProbe probe(const State &s) {
  PickProbe p;
  std::memset(&p, 0, sizeof p);
  const uint32_t xs[3] = {0, s.w / 2, s.w - 1}, ys[3] = {0, s.h / 2, s.h - 1};
  for (int i = 0; i < 3; ++i) {
    isc_pick_result_init(&p.res[i]);
    p.st[i] = isc_renderer_pick(s.r, s.vol, xs[i], ys[i], &p.res[i]);
  }
  return p;
}

void checkProbeUnchanged(const State &s, const PickProbe &before,
                         const char *call) {
  if (!s.vol) return;  // picks refuse a NULL volume anyway
  const PickProbe after = probe(s);
  if (std::memcmp(&before, &after, sizeof before) != 0)
    fail("a failed call changed what picks see:", call);
}

/** The surfaces and the accepted copy after a set_isosurfaces call. */
void setIsosurfaces(State &s, const isc_isosurface *surfaces, uint32_t count,
                    bool pointerGiven) {
  bool valid = count <= ISC_MAX_ISOSURFACES && (count == 0 || pointerGiven);
  for (uint32_t i = 0; valid && i < count; ++i) {
    valid = std::isfinite(surfaces[i].value);
    for (int c = 0; c < 4; ++c)
      valid = valid && surfaces[i].rgba[c] >= 0.0f && surfaces[i].rgba[c] <= 1.0f;
  }
  const bool probing = !valid && s.vol;
  const PickProbe before = probing ? probe(s) : PickProbe();
  const isc_status st = isc_renderer_set_isosurfaces(
      s.r, pointerGiven ? surfaces : nullptr, count);
  note("set_isosurfaces count %u%s: %s", count, pointerGiven ? "" : " NULL",
       isc_status_string(st));
  checkStatus(st, valid ? ISC_OK : ISC_ERROR_INVALID_ARGUMENT, s.r,
              "isc_renderer_set_isosurfaces");
  if (st == ISC_OK) {
    s.surfaces.assign(surfaces, surfaces + count);
    for (uint32_t i = 0; i < count; ++i)
      note("  surface %u: value %.9g rgba %g %g %g %g", i,
           double(surfaces[i].value), surfaces[i].rgba[0], surfaces[i].rgba[1],
           surfaces[i].rgba[2], surfaces[i].rgba[3]);
  } else if (probing) {
    checkProbeUnchanged(s, before, "isc_renderer_set_isosurfaces");
  }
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
  const bool pointerGiven = count || in.flag();
  setIsosurfaces(s, surfaces, count, pointerGiven);
}

/** v0.3: mostly 1 to 4 surfaces, up to 16, sometimes too many; values
 *  unsorted, some equal to an earlier one; opacity 0, partial or 1. */
void opIsosurfacesV03(Data &in, State &s) {
  isc_isosurface surfaces[ISC_MAX_ISOSURFACES + 2];
  uint32_t count;
  switch (in.range(0, 15)) {
    case 0:
      count = 0;
      break;
    case 1:
      count = ISC_MAX_ISOSURFACES + uint32_t(in.range(1, 2));
      break;
    case 2:
      count = in.u32();  // never read: more than the maximum
      break;
    case 3:
    case 4:
      count = uint32_t(in.range(5, ISC_MAX_ISOSURFACES));
      break;
    default:
      count = uint32_t(in.range(1, 4));
      break;
  }
  double lo = 0, hi = 0;
  if (s.vol) isc_volume_value_range(s.vol, &lo, &hi);
  const uint32_t filled = std::min<uint32_t>(count, ISC_MAX_ISOSURFACES + 2);
  for (uint32_t i = 0; i < filled; ++i) {
    double v;
    switch (in.range(0, 11)) {
      case 0:
        v = lo;
        break;
      case 1:
        v = hi;
        break;
      case 2:
      case 3:
        v = std::round(in.unit(lo, hi));
        break;  // a stored value, often
      case 4:
        v = in.range(0, 15) ? in.unit(lo, hi) : in.rawFloat();
        break;
      case 5:
        v = in.number(lo - 1, hi + 1);
        break;
      case 6:
      case 7:
        v = i ? surfaces[in.range(0, i - 1)].value : in.unit(lo, hi);
        break;  // equal to an earlier one: only the first is rendered
      default:
        v = in.unit(lo, hi);
        break;
    }
    surfaces[i].value = float(v);
    for (int c = 0; c < 3; ++c) surfaces[i].rgba[c] = float(in.unit(0, 1));
    const int a = int(in.range(0, 5));
    surfaces[i].rgba[3] = a == 0 ? 0.0f : a <= 2 ? 1.0f : float(in.unit(0, 1));
    if (in.range(0, 31) == 0)
      surfaces[i].rgba[in.range(0, 3)] = float(in.number(-1, 2));
  }
  const bool pointerGiven = in.range(0, 31) ? count > 0 || in.flag() : false;
  setIsosurfaces(s, surfaces, count, pointerGiven);
}

void opSetInt(Data &in, State &s, size_t tableSize) {
  isc_param p = kIntParams[in.range(0, int64_t(tableSize) - 1)];
  // Any value C++ allows for the enum (0..511: the enumerators need 9 bits);
  // C callers may pass more, which the library reads as plain bits.
  if (in.range(0, 15) == 0) p = static_cast<isc_param>(in.range(0, 511));
  double lo = 0, hi = 0;
  int isFloat = 0;
  const bool known = isc_param_bounds(p, &lo, &hi, nullptr, &isFloat) == ISC_OK;
  // A float parameter's bounds (up to 1e30) as int32 ones.
  lo = std::max(lo, double(INT32_MIN));
  hi = std::min(hi, double(INT32_MAX));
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
  note("set_int %d = %d: %s", int(p), v, isc_status_string(st));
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

void opSetFloat(Data &in, State &s, size_t tableSize) {
  isc_param p = kFloatParams[in.range(0, int64_t(tableSize) - 1)];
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
  note("set_float %d = %.9g: %s", int(p), double(v), isc_status_string(st));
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
  note("set_viewport %ux%u: %s", w, h, isc_status_string(st));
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

/** A world point of the volume's box, at fractions u of its extent. */
void boxPoint(const State &s, const double u[3], double p[3]) {
  double lo[3], hi[3];
  worldBox(s.fv->desc, lo, hi);
  for (int a = 0; a < 3; ++a) {
    p[a] = lo[a] + u[a] * (hi[a] - lo[a]);
    if (!std::isfinite(p[a])) p[a] = 0.0;  // an invalid volume's box
  }
}

/** v0.3: up to 6 clip planes through the volume's box (some through a
 *  corner or past it), or too many, NULL, zero-normal or non-finite. */
void opClipPlanes(Data &in, State &s) {
  constexpr uint32_t kFilled = ISC_MAX_CLIP_PLANES + 3;
  double planes[4 * kFilled];
  uint32_t count;
  switch (in.range(0, 15)) {
    case 0:
      count = 0;
      break;
    case 1:
      count = ISC_MAX_CLIP_PLANES + uint32_t(in.range(1, 3));
      break;
    case 2:
      count = in.u32();  // never read: more than the maximum
      break;
    default:
      count = uint32_t(in.range(1, 3 + in.range(0, 3)));
      break;
  }
  bool valid = count <= ISC_MAX_CLIP_PLANES;
  for (uint32_t i = 0; i < std::min(count, kFilled); ++i) {
    double *q = planes + 4 * i;
    const int kind = int(in.range(0, 15));
    for (int a = 0; a < 3; ++a) q[a] = in.unit(-1, 1);
    if (kind == 0) {
      q[0] = q[1] = q[2] = 0.0;  // no normal
    } else if (kind == 1) {
      q[in.range(0, 2)] = in.number(-1, 1);  // extreme or non-finite
    } else if (kind <= 4) {
      q[0] = q[1] = q[2] = 0.0;  // along an axis
      q[in.range(0, 2)] = in.flag() ? 1.0 : -1.0;
    }
    const double u[3] = {in.unit(-0.1, 1.1), in.unit(-0.1, 1.1),
                         in.unit(-0.1, 1.1)};
    double p[3];
    boxPoint(s, u, p);
    q[3] = -(q[0] * p[0] + q[1] * p[1] + q[2] * p[2]);
    if (in.range(0, 15) == 0) q[3] = in.number(-100, 100);
    if (i < count) {
      bool finite = true, zero = true;
      for (int c = 0; c < 4; ++c) finite = finite && std::isfinite(q[c]);
      for (int c = 0; c < 3; ++c) zero = zero && q[c] == 0.0;
      valid = valid && finite && !zero;
    }
  }
  const bool pointerGiven = in.range(0, 31) ? count > 0 || in.flag() : false;
  valid = valid && (count == 0 || pointerGiven);
  const bool probing = !valid && s.vol;
  const PickProbe before = probing ? probe(s) : PickProbe();
  const isc_status st = isc_renderer_set_clip_planes(
      s.r, pointerGiven ? planes : nullptr, count);
  note("set_clip_planes count %u%s: %s", count, pointerGiven ? "" : " NULL",
       isc_status_string(st));
  for (uint32_t i = 0; i < std::min(count, kFilled); ++i)
    note("  plane %u: %.17g %.17g %.17g %.17g", i, planes[4 * i],
         planes[4 * i + 1], planes[4 * i + 2], planes[4 * i + 3]);
  // The header: each plane finite with (a, b, c) non-zero, whatever its
  // magnitude.
  checkStatus(st, valid ? ISC_OK : ISC_ERROR_INVALID_ARGUMENT, s.r,
              "isc_renderer_set_clip_planes");
  if (st == ISC_OK)
    s.planes = count > 0;
  else if (probing)
    checkProbeUnchanged(s, before, "isc_renderer_set_clip_planes");
}

/** v0.3: a clip box of either mode placed by a rotation, scale and shift
 *  around the volume's centre, or an invalid one: lo > hi, non-finite,
 *  singular, non-affine or non-finite matrix, bad struct_size or mode. */
void opClipBox(Data &in, State &s) {
  isc_clip_box box;
  isc_clip_box_init(&box);
  box.mode = in.range(0, 15) ? int32_t(in.range(0, 2)) : int32_t(in.u32());
  double wlo[3], whi[3], c[3], radius = 0.0;
  worldBox(s.fv->desc, wlo, whi);
  for (int a = 0; a < 3; ++a) {
    c[a] = 0.5 * (wlo[a] + whi[a]);
    if (!std::isfinite(c[a])) c[a] = 0.0;
    radius = std::max(radius, 0.5 * (whi[a] - wlo[a]));
  }
  if (!std::isfinite(radius) || radius <= 0.0) radius = 1.0;
  bool valid = true;
  for (int a = 0; a < 3; ++a) {
    box.lo[a] = radius * in.unit(-1.2, 1.0);
    box.hi[a] = box.lo[a] + radius * in.unit(0, 2.2);
    switch (in.range(0, 31)) {
      case 0:
        std::swap(box.lo[a], box.hi[a]);  // lo > hi unless equal
        break;
      case 1:
        box.hi[a] = box.lo[a];  // flat: valid
        break;
      case 2:
        (in.flag() ? box.lo[a] : box.hi[a]) = in.number(-radius, radius);
        break;
    }
    valid = valid && std::isfinite(box.lo[a]) && std::isfinite(box.hi[a]) &&
            box.lo[a] <= box.hi[a];
  }
  // box_to_world = translate(c) * rotate(axis, angle) * scale.
  double axis[3] = {in.unit(-1, 1), in.unit(-1, 1), in.unit(-1, 1)};
  const double len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(len > 1e-3)) axis[0] = 1, axis[1] = axis[2] = 0;
  else for (double &x : axis) x /= len;
  const double angle = in.range(0, 3) ? in.unit(-M_PI, M_PI) : 0.0;
  const double co = std::cos(angle), si = std::sin(angle), t = 1 - co;
  const double rot[3][3] = {
      {t * axis[0] * axis[0] + co, t * axis[0] * axis[1] - si * axis[2],
       t * axis[0] * axis[2] + si * axis[1]},
      {t * axis[0] * axis[1] + si * axis[2], t * axis[1] * axis[1] + co,
       t * axis[1] * axis[2] - si * axis[0]},
      {t * axis[0] * axis[2] - si * axis[1], t * axis[1] * axis[2] + si * axis[0],
       t * axis[2] * axis[2] + co}};
  double scale[3] = {in.unit(0.25, 4), in.unit(0.25, 4), in.unit(0.25, 4)};
  double *m = box.box_to_world;
  bool wellConditioned = true;  // else either status (see below)
  const int matrix = int(in.range(0, 15));
  if (matrix == 0) {  // extreme scales: invertible only in exact arithmetic
    for (double &x : scale) x = in.flag() ? 1e-150 : 1e150;
    wellConditioned = false;
  }
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[4 * col + row] = rot[row][col] * scale[col];
  for (int row = 0; row < 3; ++row) m[12 + row] = c[row];
  switch (matrix) {
    case 1: {  // singular: a zero column (its determinant is exactly 0)
      const int64_t col = in.range(0, 2);
      for (int row = 0; row < 3; ++row) m[4 * col + row] = 0.0;
      valid = false;
      break;
    }
    case 2:  // not affine
      m[3 + 4 * in.range(0, 3)] += in.flag() ? 0.5 : -1e-3;
      valid = false;
      break;
    case 3:  // non-finite or extreme
      m[in.range(0, 15)] = in.number(-4, 4);
      wellConditioned = false;
      break;
    case 4:  // a column in the plane of the others: singular but for rounding
      for (int row = 0; row < 3; ++row)
        m[8 + row] = m[row] + m[4 + row];
      wellConditioned = false;
      break;
  }
  bool finite = true;
  for (int i = 0; i < 16; ++i) finite = finite && std::isfinite(m[i]);
  const bool affine = m[3] == 0.0 && m[7] == 0.0 && m[11] == 0.0 && m[15] == 1.0;
  valid = valid && finite && affine;
  // struct_size and mode come first: a box that is off ignores the rest.
  if (in.range(0, 15) == 0) box.struct_size = uint32_t(in.range(0, 400));
  const bool given = in.range(0, 31) != 0;
  const bool sizeOk = box.struct_size == sizeof box;
  const bool modeOk = box.mode >= ISC_CLIP_BOX_OFF && box.mode <= ISC_CLIP_BOX_OUTSIDE;
  const bool off = !given || (sizeOk && box.mode == ISC_CLIP_BOX_OFF);
  valid = off || (sizeOk && modeOk && valid);
  // "Invertible" in floating point is not exact: a matrix singular but for
  // rounding, or with entries of 1e+-150 or beyond, may go either way.
  const bool eitherWay = !off && sizeOk && modeOk && valid && !wellConditioned;
  const PickProbe before = s.vol ? probe(s) : PickProbe();
  const isc_status st = isc_renderer_set_clip_box(s.r, given ? &box : nullptr);
  note("set_clip_box%s mode %d size %u lo %g %g %g hi %g %g %g matrix kind %d: %s",
       given ? "" : " NULL", box.mode, box.struct_size, box.lo[0], box.lo[1],
       box.lo[2], box.hi[0], box.hi[1], box.hi[2], matrix, isc_status_string(st));
  if (eitherWay)
    checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT}, "isc_renderer_set_clip_box");
  else
    checkStatus(st, valid ? ISC_OK : ISC_ERROR_INVALID_ARGUMENT, s.r,
                "isc_renderer_set_clip_box");
  if (st == ISC_OK)
    s.box = !off;
  else
    checkProbeUnchanged(s, before, "isc_renderer_set_clip_box");
}

/** A pick result followed by guard bytes (a pick writes at most its
 *  struct_size bytes, and never more than the struct). */
struct GuardedPick {
  isc_pick_result r;
  uint8_t guard[16];
};

#define ISC_PICK_END(field) \
  (offsetof(isc_pick_result, field) + sizeof(isc_pick_result::field))

/** A successful pick's fields, as far as `written` bytes hold them. */
void checkPickResult(const State &s, const isc_pick_result &p, size_t written) {
  if (written < ISC_PICK_END(hit)) return;
  ISC_FUZZ_CHECK(p.hit == 0 || p.hit == 1, "pick: hit is neither 0 nor 1");
  const uint8_t *bytes = reinterpret_cast<const uint8_t *>(&p);
  if (p.hit == 0) {
    for (size_t i = ISC_PICK_END(hit); i < written; ++i)
      ISC_FUZZ_CHECK(bytes[i] == 0, "pick: a miss with non-zero fields");
    return;
  }
  if (written >= ISC_PICK_END(surface)) {
    ISC_FUZZ_CHECK(p.surface >= 0 && size_t(p.surface) < s.surfaces.size(),
                   "pick: a surface index outside the array given");
    const isc_isosurface &g = s.surfaces[size_t(p.surface)];
    ISC_FUZZ_CHECK(g.rgba[3] > 0.0f, "pick: a surface of opacity 0");
    for (int i = 0; i < p.surface; ++i)
      ISC_FUZZ_CHECK(s.surfaces[size_t(i)].value != g.value,
                     "pick: a surface dropped for an earlier equal value");
  }
  if (written >= ISC_PICK_END(cap)) {
    ISC_FUZZ_CHECK(p.cap == 0 || p.cap == 1, "pick: cap is neither 0 nor 1");
    int32_t caps = -1;
    ISC_FUZZ_CHECK(isc_renderer_get_int(s.r, ISC_PARAM_CAP, &caps) == ISC_OK,
                   "get_int(CAP)");
    ISC_FUZZ_CHECK(!p.cap || ((s.planes || s.box) && caps == 1),
                   "pick: a cap without clipping or with caps off");
  }
  if (written >= ISC_PICK_END(normal)) {
    double n2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      ISC_FUZZ_CHECK(std::isfinite(p.position[a]) && std::isfinite(p.normal[a]),
                     "pick: non-finite position or normal");
      n2 += p.normal[a] * p.normal[a];
    }
    ISC_FUZZ_CHECK(std::fabs(n2 - 1.0) <= 1e-9, "pick: the normal is not a unit vector");
    if (s.saneCamera) {  // facing the eye: against the ray's direction
      const double *v = s.camera.view;
      double dir[3], mag = 0.0;
      for (int a = 0; a < 3; ++a) {
        // R^T (0, 0, -1): the world direction of the view axis.
        dir[a] = -v[4 * a + 2];
        if (perspective(s)) {  // the eye is -R^T t
          const double eye = -(v[4 * a] * v[12] + v[4 * a + 1] * v[13] +
                               v[4 * a + 2] * v[14]);
          dir[a] = p.position[a] - eye;
          mag = std::max(mag, std::max(std::fabs(p.position[a]), std::fabs(eye)));
        }
      }
      const double dl = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      const double dot = p.normal[0] * dir[0] + p.normal[1] * dir[1] + p.normal[2] * dir[2];
      // Only where this check's own arithmetic resolves the direction: a
      // volume 5.8e112 from the origin puts the hit and the eye within a
      // few ulps (1e96) of each other, and their difference says nothing.
      const bool resolved = dl > 1e6 * DBL_EPSILON * mag;
      ISC_FUZZ_CHECK(!resolved || !(dot > 1e-6 * dl), "pick: the normal faces away from the eye");
    }
  }
  if (written >= ISC_PICK_END(t))
    ISC_FUZZ_CHECK(p.t >= 0.0, "pick: t is negative or NaN");
  if (written >= ISC_PICK_END(depth))
    ISC_FUZZ_CHECK(!std::isnan(p.depth), "pick: a hit with a NaN depth");
}

/** v0.3: a pick at a pixel in or outside the viewport, with NULL
 *  arguments and result structs of any size. */
void opPick(Data &in, State &s) {
  uint32_t x = uint32_t(in.range(0, s.w - 1)), y = uint32_t(in.range(0, s.h - 1));
  switch (in.range(0, 15)) {
    case 0:
      x = s.w + uint32_t(in.range(0, 2));
      break;
    case 1:
      y = s.h + uint32_t(in.range(0, 2));
      break;
    case 2:
      (in.flag() ? x : y) = in.u32();
      break;
  }
  GuardedPick gp;
  std::memset(&gp, kGuard, sizeof gp);
  uint32_t size = sizeof(isc_pick_result);
  switch (in.range(0, 15)) {
    case 0:
      size = uint32_t(in.range(0, 7));  // too small
      break;
    case 1:
      size = uint32_t(in.range(8, sizeof(isc_pick_result) - 1));  // older
      break;
    case 2:
      size = sizeof(isc_pick_result) + uint32_t(in.range(1, 64));  // newer
      break;
  }
  std::memcpy(&gp.r.struct_size, &size, 4);
  const bool volGiven = in.range(0, 31) != 0, resultGiven = in.range(0, 31) != 0;
  const GuardedPick before = gp;
  const isc_status st = isc_renderer_pick(s.r, volGiven ? s.vol : nullptr, x, y,
                                          resultGiven ? &gp.r : nullptr);
  ++s.picks;
  note("pick (%u,%u) size %u%s%s: %s hit %d", x, y, size, volGiven ? "" : " NULL volume",
       resultGiven ? "" : " NULL result", isc_status_string(st),
       st == ISC_OK && size >= ISC_PICK_END(hit) ? gp.r.hit : -1);
  const bool badArgument = !s.vol || !volGiven || !resultGiven || size < 8 ||
                           x >= s.w || y >= s.h;
  if (badArgument) {
    // With no isosurface as well, either failure may be the one reported.
    ISC_FUZZ_CHECK(st == ISC_ERROR_INVALID_ARGUMENT ||
                       (s.surfaces.empty() && st == ISC_ERROR_INVALID_OPERATION),
                   "isc_renderer_pick: a bad argument without INVALID_ARGUMENT");
    checkFailure(st, s.r, {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_INVALID_OPERATION},
                 "isc_renderer_pick");
  } else if (s.surfaces.empty()) {
    checkStatus(st, ISC_ERROR_INVALID_OPERATION, s.r, "isc_renderer_pick");
  } else {
    checkFailure(st, s.r, {ISC_ERROR_OUT_OF_MEMORY}, "isc_renderer_pick");
  }
  if (st != ISC_OK) {
    ISC_FUZZ_CHECK(std::memcmp(&gp, &before, sizeof gp) == 0,
                   "a failed pick wrote its result");
    return;
  }
  const size_t written = std::min<size_t>(size, sizeof(isc_pick_result));
  const uint8_t *now = reinterpret_cast<const uint8_t *>(&gp);
  const uint8_t *was = reinterpret_cast<const uint8_t *>(&before);
  for (size_t i = written; i < sizeof gp; ++i)
    ISC_FUZZ_CHECK(now[i] == was[i], "a pick wrote past its struct_size");
  ISC_FUZZ_CHECK(gp.r.struct_size == size, "a pick changed struct_size");
  s.pickHits += gp.r.hit == 1;
  checkPickResult(s, gp.r, written);
}

/** A render's host depth buffer (v0.3 inputs): NULL (with a pitch and mode
 *  that must be ignored), or rows of one convention with NaN holes,
 *  infinities, negative or out-of-range values, or a bad pitch, alignment
 *  or mode. */
struct HostDepth {
  std::vector<uint8_t> store;  // rows between guards
  const float *ptr = nullptr;
  size_t pitch = 0;
  int32_t mode = ISC_DEPTH_WINDOW_Z;
  bool valid = true;  // passes the render's checks

  float at(uint32_t row, uint32_t x) const {
    float v;
    std::memcpy(&v, reinterpret_cast<const uint8_t *>(ptr) + row * pitch + 4 * x, 4);
    return v;
  }
};

void makeHostDepth(Data &in, const State &s, HostDepth &hd) {
  const uint32_t w = s.w, h = s.h;
  const int kind = int(in.range(0, 3));
  hd.pitch = size_t(w) * 4 + 4 * size_t(in.range(0, 2));
  hd.mode = in.range(0, 15) ? int32_t(in.range(0, 1)) : int32_t(in.u32());
  if (kind == 0) {  // none: pitch and mode are not looked at
    if (in.flag()) hd.pitch = size_t(in.range(0, 4 * w));
    return;
  }
  size_t misalign = 0;
  switch (in.range(0, 15)) {
    case 0:
      hd.pitch = size_t(in.range(0, 4 * w));
      break;
    case 1:
      hd.pitch = size_t(w) * 4 + size_t(in.range(1, 3));
      break;
    case 2:
      misalign = size_t(in.range(1, 3));
      break;
  }
  hd.valid = hd.pitch >= size_t(w) * 4 && hd.pitch % 4 == 0 && misalign == 0 &&
             (hd.mode == ISC_DEPTH_WINDOW_Z || hd.mode == ISC_DEPTH_EYE);
  hd.store.assign(std::max(hd.pitch, size_t(w) * 4) * h + 2 * kGuardBytes + 4, kGuard);
  uint8_t *rows = hd.store.data() + kGuardBytes + misalign;
  hd.ptr = reinterpret_cast<const float *>(rows);
  // Values: one special everywhere or per pixel, or a plane of depths
  // across the view (clamped to the convention's range) with NaN holes.
  const float specials[] = {NAN,   HUGE_VALF, -HUGE_VALF, 0.0f,   1.0f,
                            -0.5f, 1.5f,      -1e30f,     1e30f,  1e-40f};
  constexpr int kSpecials = int(sizeof specials / sizeof specials[0]);
  const int fill = int(in.range(0, 7));
  const float constant = specials[in.range(0, kSpecials - 1)];
  double lo = 0.0, hi = 1.0;
  if (hd.mode == ISC_DEPTH_EYE) {
    if (s.cameraKnown) nearFar(s.camera, &lo, &hi);
    else lo = 0.0, hi = 10.0;
  }
  const double a = in.unit(-0.2, 1.2), bx = in.unit(-1, 1), by = in.unit(-1, 1);
  const uint8_t holes = in.range(0, 3) ? uint8_t(in.range(0, 64)) : in.u8();
  const uint32_t seed = in.u32();
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const uint32_t hash = (x * 73856093u) ^ (y * 19349663u) ^ seed;
      float v;
      if (fill == 0) {
        v = constant;
      } else if (fill == 1) {
        v = specials[(hash >> 8) % kSpecials];
      } else {
        const double f = std::max(0.0, std::min(1.0, a + bx * x / w + by * y / h));
        v = (hash & 255) < holes ? NAN : float(lo + (hi - lo) * f);
      }
      if (y * hd.pitch + 4 * x + 4 <= hd.store.size() - kGuardBytes - misalign)
        std::memcpy(rows + y * hd.pitch + 4 * x, &v, 4);
    }
}

/** The largest sum of magnitudes z_eye = view row 2 . (index_to_world p)
 *  may add up over the volume's box, either way it is associated. */
double zEyeTerms(const State &s) {
  const isc_volume_desc &d = s.fv->desc;
  const bool matrix = (d.flags & ISC_VOLUME_MATRIX) != 0;
  const double *v = s.camera.view;
  double terms = std::fabs(v[14]);
  for (int r = 0; r < 3; ++r) {  // world coordinate r: sum_c |M[r][c] p_c| + |t_r|
    double world = matrix ? std::fabs(d.index_to_world[12 + r]) : std::fabs(d.origin[r]);
    for (int c = 0; c < 3; ++c) {
      const double m = matrix ? d.index_to_world[4 * c + r] : (c == r ? d.spacing[r] : 0.0);
      world += std::fabs(m) * double(d.dims[c] - 1);
    }
    terms += (s.cameraKnown ? std::fabs(v[4 * r + 2]) : 1.0) * world;
  }
  return terms;
}

/** After a successful render of a method that shows what minmax shows,
 *  with eye depth out: a pick at each pixel of a grid must agree with the
 *  frame. A miss: the frame shows no surface (+inf, or the host's own eye
 *  depth there, or +inf where that depth lies at or behind a perspective
 *  eye; a window z host is converted, so not compared). A hit:
 *  the frame's eye depth, within kPickDepthRel / kPickDepthTermRel (a
 *  depth past float's range is written as the largest float). */
void checkPicksAgainstFrame(State &s, const uint8_t *depth, size_t pitch,
                            bool bottomUp, const HostDepth *host) {
  const uint32_t sx = (s.w + kPickGrid - 1) / kPickGrid,
                 sy = (s.h + kPickGrid - 1) / kPickGrid;
  for (uint32_t y = 0; y < s.h; y += sy)
    for (uint32_t x = 0; x < s.w; x += sx) {
      isc_pick_result p;
      isc_pick_result_init(&p);
      const isc_status st = isc_renderer_pick(s.r, s.vol, x, y, &p);
      checkStatus(st, ISC_OK, s.r, "isc_renderer_pick after a render");
      ++s.framePicks;
      checkPickResult(s, p, sizeof p);
      const uint32_t row = bottomUp ? s.h - 1 - y : y;
      float d;
      std::memcpy(&d, depth + row * pitch + 4 * x, 4);
      const float hv = host ? host->at(row, x) : NAN;
      const bool hostThere = hv == hv;
      bool ok;
      double tol = 0.0;
      if (p.hit) {
        tol = kPickDepthRel * std::fabs(d) + kPickDepthTermRel * zEyeTerms(s);
        // Within the tolerance, or both past float's range (the frame
        // writes the largest float). Where the tolerance itself passes
        // float's range, the two roundings may leave one depth finite and
        // the other past it: the tolerance decides.
        const double floatMax = std::numeric_limits<float>::max();
        ok = std::isfinite(d) &&
             (std::fabs(p.depth - double(d)) <= tol ||
              (std::fabs(p.depth) > floatMax && std::fabs(d) == floatMax));
      } else if (!hostThere) {
        ok = d == HUGE_VALF;
      } else {
        // The header: an eye depth at or behind a perspective eye is no
        // geometry, so the frame shows none there (+inf). Under raw
        // matrices "behind" is the projected w's sign, which rounding
        // decides differently per build near 0: not compared there.
        const bool behindEye = host->mode == ISC_DEPTH_EYE && s.cameraKnown &&
                               (!s.saneCamera || (perspective(s) && !(hv > 0.0f)));
        ok = host->mode != ISC_DEPTH_EYE || std::memcmp(&d, &hv, 4) == 0 ||
             (behindEye && d == HUGE_VALF);
      }
      if (!ok) {
        std::fprintf(stderr,
                     "pixel (%u,%u): frame eye depth %.9g, host %.9g (mode %d); "
                     "pick hit %d surface %d cap %d depth %.17g (tolerance %.3g) "
                     "position %.9g %.9g %.9g\n",
                     x, y, double(d), double(hv), host ? host->mode : -1, p.hit,
                     p.surface, p.cap, p.depth, tol, p.position[0], p.position[1],
                     p.position[2]);
        fail("a pick disagrees with the render of the same state");
      }
    }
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
  HostDepth host;
  if (s.v03 && !plain) makeHostDepth(in, s, host);
  fb.host_depth = host.ptr;
  fb.host_depth_pitch = host.pitch;
  fb.host_depth_mode = host.mode;
  if (!plain && in.range(0, 31) == 0)
    fb.struct_size = uint32_t(in.range(0, 200));
  // A v0.2 caller's struct has no host depth: the render ignores it.
  const bool hostRead = fb.struct_size == sizeof fb && host.ptr;
  isc_frame_stats stats;
  isc_frame_stats_init(&stats);
  const bool withStats = plain || in.flag();
  if (!plain && in.range(0, 15) == 0)
    stats.struct_size = uint32_t(in.range(0, sizeof stats + 8));
  const std::vector<uint8_t> rgbaBefore = rgbaBuf;
  const std::vector<uint8_t> depthBefore(depthBytes,
                                         depthBytes + depthStore.size() * 4);
  const std::vector<uint8_t> hostBefore = host.store;
  const isc_volume *vol = plain || in.range(0, 31) ? s.vol : nullptr;
  const bool fbGiven = plain || in.range(0, 63);
  const PickProbe picksBefore = s.vol ? probe(s) : PickProbe();
  const isc_status st =
      isc_renderer_render(s.r, vol, fbGiven ? &fb : nullptr,
                          withStats ? &stats : nullptr);
  int32_t method = -1, backend = -1;
  isc_renderer_get_int(s.r, ISC_PARAM_METHOD, &method);
  isc_renderer_get_int(s.r, ISC_PARAM_POLY_BACKEND, &backend);
  note("render %ux%u method %d backend %d rgba %d depth %d mode %d flags 0x%x "
       "size %u host %s (pitch %zu mode %d valid %d): %s",
       w, h, method, backend, int(withRgba), int(withDepth), fb.depth_mode,
       fb.flags, fb.struct_size, host.ptr ? "yes" : "no", host.pitch, host.mode,
       int(host.valid), isc_status_string(st));
  checkFailure(st, s.r,
               {ISC_ERROR_INVALID_ARGUMENT, ISC_ERROR_INVALID_OPERATION,
                ISC_ERROR_OUT_OF_MEMORY, ISC_ERROR_UNSUPPORTED},
               "isc_renderer_render");
  ISC_FUZZ_CHECK(st == ISC_OK || backend == ISC_POLY_GL || st != ISC_ERROR_UNSUPPORTED,
                 "render: UNSUPPORTED without the GL backend");
  ISC_FUZZ_CHECK(host.store == hostBefore, "a render wrote the host depth buffer");
  if (fbGiven && hostRead && !host.valid)
    ISC_FUZZ_CHECK(st == ISC_ERROR_INVALID_ARGUMENT,
                   "a bad host depth pitch, alignment or mode was accepted");
  if (st != ISC_OK) {
    ISC_FUZZ_CHECK(rgbaBuf == rgbaBefore, "a failed render wrote the image");
    ISC_FUZZ_CHECK(
        std::memcmp(depthBytes, depthBefore.data(), depthBefore.size()) == 0,
        "a failed render wrote the depth buffer");
    checkProbeUnchanged(s, picksBefore, "isc_renderer_render");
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
  const HostDepth *hostUsed = hostRead ? &host : nullptr;
  const bool eyeOut = fb.depth_mode == ISC_DEPTH_EYE;
  uint64_t finite = 0, hostPixels = 0;
  const size_t start = kGuardBytes + misalign;
  if (withDepth) {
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
        const float hv = hostUsed ? host.at(y, x) : NAN;
        hostPixels += hv == hv;
        // The host's depth in the output's convention, where its meaning
        // is plain: window z in [0,1]; an eye depth in front of a
        // perspective eye (any for orthographic). Elsewhere only the
        // output's own range is checked.
        const bool sameMode = hostUsed && host.mode == fb.depth_mode && s.saneCamera;
        auto check = [&](bool ok, const char *what) {
          if (ok) return;
          std::fprintf(stderr, "pixel (%u, row %u): depth %.9g (mode %d), host %.9g (mode %d)\n",
                       x, y, double(d), fb.depth_mode, double(hv), hostUsed ? host.mode : -1);
          fail(what);
        };
        check(!std::isnan(d), "NaN depth");
        if (!eyeOut) {
          check(!s.saneCamera || (d >= -1e-4f && d <= 1.0f + 1e-4f),
                "window z outside [0,1]");
          finite += d < 1.0f;
          if (sameMode && hv >= 0.0f && hv <= 1.0f)
            check(d <= hv + kHostWindowAbs, "window z behind the host's depth");
        } else {
          check(!(d == -HUGE_VALF) || (hostUsed && host.mode == ISC_DEPTH_EYE &&
                                        hv == -HUGE_VALF),
                "eye depth -inf without a host depth of -inf");
          finite += std::isfinite(d);
          // Under raw matrices whether a host point lies in front of the
          // eye is the projected w's sign (rounding, per build): not held.
          if (sameMode && std::isfinite(hv) && s.saneCamera && (hv > 0.0f || !perspective(s)))
            check(d <= hv + kHostDepthRel * std::fabs(hv),
                  "eye depth behind the host's depth");
        }
      }
  }
  if (withStats && stats.struct_size == sizeof stats) {
    ISC_FUZZ_CHECK(stats.rays_cast + stats.rays_ruled_out == uint64_t(w) * h,
                   "rays_cast + rays_ruled_out != pixels");
    ISC_FUZZ_CHECK(stats.rays_hit <= stats.rays_cast, "rays_hit > rays_cast");
    if (withDepth && eyeOut) {
      // Pixels without a surface show the host's depth where it has one.
      const bool counted = stats.rays_hit <= finite && finite <= stats.rays_hit + hostPixels;
      if (!counted)
        std::fprintf(stderr, "method %d backend %d: %llu finite depths, rays_hit %llu, "
                     "cast %llu, host pixels %llu\n",
                     method, backend, (unsigned long long)finite,
                     (unsigned long long)stats.rays_hit,
                     (unsigned long long)stats.rays_cast, (unsigned long long)hostPixels);
      ISC_FUZZ_CHECK(counted, "rays_hit does not match the finite depths");
    }
    ISC_FUZZ_CHECK(stats.ms_total >= 0 && std::isfinite(stats.ms_total),
                   "ms_total");
  }
  // Picks trace as minmax does; brute and parc show the same surfaces
  // (but on overflowing ranges), the isbs methods may not.
  const bool likeMinmax = method == ISC_METHOD_MINMAX ||
                          (!s.rangeOverflows &&
                           (method == ISC_METHOD_BRUTE || method == ISC_METHOD_PARC));
  if (withDepth && eyeOut && likeMinmax)
    checkPicksAgainstFrame(s, depthBytes + start, depthPitch,
                           (fb.flags & ISC_FRAME_BOTTOM_UP) != 0, hostUsed);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  Data in(data, size);
  State s;
  s.v03 = size >= 2 && std::memcmp(data, kV03Marker, 2) == 0;
  if (s.v03) in.u16();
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
    s.rangeOverflows = !(std::fabs(hi - lo) / fv.desc.rescale_slope < 1e38);
  }

  uint32_t w = uint32_t(in.range(1, 64)), h = uint32_t(in.range(1, 64));
  if (in.range(0, 31) == 0) {  // a bad viewport at create
    isc_renderer *bad =
        isc_renderer_create(in.flag() ? 0 : ISC_MAX_VIEWPORT + 1, h);
    ISC_FUZZ_CHECK(!bad && isc_last_status() == ISC_ERROR_INVALID_ARGUMENT,
                   "isc_renderer_create accepted a bad viewport");
  }
  s.r = isc_renderer_create(w, h);
  ISC_FUZZ_CHECK(s.r != nullptr, "isc_renderer_create");
  s.vol = vol;
  s.fv = &fv;
  s.w = w;
  s.h = h;
  ISC_FUZZ_CHECK(isc_renderer_set_int(s.r, ISC_PARAM_THREADS, 1) == ISC_OK,
                 "threads 1");
  note("capi_sequence: %s input, volume %s, viewport %ux%u", s.v03 ? "v0.3" : "v0.2",
       vol ? "ok" : "refused", w, h);
  if (vol) {
    const isc_volume_desc &d = fv.desc;
    note("  volume type %d dims %llu %llu %llu flags 0x%x rescale %g %g", int(d.type),
         (unsigned long long)d.dims[0], (unsigned long long)d.dims[1],
         (unsigned long long)d.dims[2], d.flags, d.rescale_slope, d.rescale_intercept);
    if (d.flags & ISC_VOLUME_MATRIX)
      for (int r = 0; r < 3; ++r)
        note("  index_to_world row %d: %.9g %.9g %.9g %.9g", r, d.index_to_world[r],
             d.index_to_world[4 + r], d.index_to_world[8 + r], d.index_to_world[12 + r]);
    else
      note("  spacing %.9g %.9g %.9g origin %.9g %.9g %.9g", d.spacing[0], d.spacing[1],
           d.spacing[2], d.origin[0], d.origin[1], d.origin[2]);
  }
  if (vol) {  // a camera that sees the volume, and a surface in its range
    s.orbit = makeOrbit(in);
    isc_camera cam;
    if (orbitCamera(fv.desc, s.orbit, double(w) / h, &cam) &&
        isc_renderer_set_camera(s.r, &cam) == ISC_OK)
      s.saneCamera = s.cameraKnown = true, s.camera = cam;
    double lo, hi;
    isc_volume_value_range(vol, &lo, &hi);
    isc_isosurface surf = {float(lo + (hi - lo) * in.unit(0, 1)),
                           {1, 0.9f, 0.8f, 1}};
    setIsosurfaces(s, &surf, 1, true);
  }

  const int ops = s.v03 ? kOpsV03 : kOpsV02;
  const size_t ints = s.v03 ? sizeof kIntParams / sizeof kIntParams[0] : kIntParamsV02;
  const size_t floats =
      s.v03 ? sizeof kFloatParams / sizeof kFloatParams[0] : kFloatParamsV02;
  for (int op = 0; op < 32 && !in.empty(); ++op) {
    switch (in.u8() % ops) {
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
        if (s.v03) opIsosurfacesV03(in, s);
        else opIsosurfaces(in, s);
        break;
      case 4:
      case 5:
        opSetInt(in, s, ints);
        break;
      case 6:
        opSetFloat(in, s, floats);
        break;
      case 7:
        opViewport(in, s);
        break;
      case 8:
        opBackground(in, s);
        break;
      case 12:
        opClipPlanes(in, s);
        break;
      case 13:
        opClipBox(in, s);
        break;
      case 14:
      case 15:
        opPick(in, s);
        break;
      default:  // 9, 10, 11, 16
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
                 "renders ok, %llu hits, %d picks (%d hits), %d picks "
                 "checked against frames\n",
                 vol ? "ok" : "refused", vol ? "" : isc_last_error_message(),
                 s.w, s.h, s.rendered, s.renders, (unsigned long long)s.hits,
                 s.picks, s.pickHits, s.framePicks);
  // NULL handles everywhere: clear statuses, never a crash.
  ISC_FUZZ_CHECK(isc_renderer_render(nullptr, vol, nullptr, nullptr) ==
                     ISC_ERROR_INVALID_ARGUMENT,
                 "render(NULL)");
  ISC_FUZZ_CHECK(isc_renderer_pick(nullptr, vol, 0, 0, nullptr) ==
                     ISC_ERROR_INVALID_ARGUMENT,
                 "pick(NULL)");
  isc_renderer_destroy(s.r);
  isc_volume_destroy(vol);
  return 0;
}
