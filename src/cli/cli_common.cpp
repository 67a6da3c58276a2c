#include "cli_common.h"

#include <cmath>
#include <cstdio>

#include "error.h"

namespace iscli {
namespace {

// A bound for a message: "16", "0.5".
std::string json_like(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

isc_voxel_type to_isc(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8: return ISC_VOXEL_UINT8;
    case VoxelType::Int16: return ISC_VOXEL_INT16;
    case VoxelType::UInt16: return ISC_VOXEL_UINT16;
    case VoxelType::Float32: return ISC_VOXEL_FLOAT32;
  }
  return ISC_VOXEL_UINT8;
}

void load_volume(const VolumeSpec &spec, uint32_t extra_flags, LoadedVolume &out) {
  if (!spec.have_dims) throw Error("--dims X Y Z is required with a volume file");
  if (!spec.have_type) throw Error("--type uint8|int16|uint16|float32 is required with a volume file");
  auto t0 = std::chrono::steady_clock::now();
  out.data = read_volume_file(spec.path, spec.dims, spec.type);
  out.read_ms = ms_since(t0);

  isc_volume_desc vd;
  isc_volume_desc_init(&vd);
  vd.type = to_isc(spec.type);
  vd.data = out.data.voxels.data();
  vd.data_bytes = out.data.voxels.size();
  for (int a = 0; a < 3; ++a) {
    vd.dims[a] = spec.dims[a];
    vd.spacing[a] = spec.spacing[a];
  }
  vd.rescale_slope = spec.rescale_slope;
  vd.rescale_intercept = spec.rescale_intercept;
  vd.flags = extra_flags;
  t0 = std::chrono::steady_clock::now();
  out.handle.reset(isc_volume_create(&vd));
  out.create_ms = ms_since(t0);
  if (!out.handle)
    check(isc_last_status() == ISC_OK ? ISC_ERROR_UNKNOWN : isc_last_status(),
          "cannot create the volume", isc_last_error_message());
  // Voxel centres sit at index * spacing (origin 0): the world box is
  // [0, (n-1)*s] per axis.
  for (int a = 0; a < 3; ++a) {
    out.box.lo[a] = 0;
    out.box.hi[a] = double(spec.dims[a] - 1) * spec.spacing[a];
  }
}

isc_method parse_method(const std::string &name) {
  if (name == "brute") return ISC_METHOD_BRUTE;
  if (name == "minmax") return ISC_METHOD_MINMAX;
  if (name == "parc") return ISC_METHOD_PARC;
  if (name == "isbs") return ISC_METHOD_ISBS;
  if (name == "isbs-full") return ISC_METHOD_ISBS_FULL;
  throw Error("unknown method '" + name + "' (expected brute, minmax, parc, isbs or isbs-full)");
}

const char *method_name(isc_method m) {
  switch (m) {
    case ISC_METHOD_BRUTE: return "brute";
    case ISC_METHOD_MINMAX: return "minmax";
    case ISC_METHOD_PARC: return "parc";
    case ISC_METHOD_ISBS: return "isbs";
    case ISC_METHOD_ISBS_FULL: return "isbs-full";
  }
  return "?";
}

IsectMode library_default_isect() {
  double lo, hi, mode, steps;
  int is_float;
  check(isc_param_bounds(ISC_PARAM_INTERSECT, &lo, &hi, &mode, &is_float), "isc_param_bounds");
  check(isc_param_bounds(ISC_PARAM_SECANT_STEPS, &lo, &hi, &steps, &is_float), "isc_param_bounds");
  return IsectMode{isc_intersect(int(mode)), int(steps)};
}

IsectMode parse_isect(const std::string &name) {
  IsectMode m;
  if (name == "sample") {
    m.mode = ISC_INTERSECT_SAMPLE;
  } else if (name == "linear") {
    m.mode = ISC_INTERSECT_LINEAR;
  } else if (name == "exact") {
    m.mode = ISC_INTERSECT_EXACT;
  } else if (name == "secant") {
    m.mode = ISC_INTERSECT_SECANT;
  } else if (name.compare(0, 7, "secant:") == 0) {
    m.mode = ISC_INTERSECT_SECANT;
    std::string n = name.substr(7);
    bool digits = !n.empty() && n.size() <= 4;
    for (char c : n) digits = digits && c >= '0' && c <= '9';
    if (!digits) throw Error("intersection mode '" + name + "': N in secant:N must be an integer");
    m.secant_steps = std::stoi(n);
    double lo = 1, hi = 16;
    isc_param_bounds(ISC_PARAM_SECANT_STEPS, &lo, &hi, nullptr, nullptr);
    if (m.secant_steps < lo || m.secant_steps > hi)
      throw Error("intersection mode '" + name + "': N must be in [" + std::to_string(int(lo)) +
                  ", " + std::to_string(int(hi)) + "]");
  } else {
    throw Error("unknown intersection mode '" + name +
                "' (expected sample, linear, secant:N or exact)");
  }
  return m;
}

std::string threads_text(int threads) {
  if (threads == 0) return "threads: one per core the process may use (--threads 0)";
  return std::to_string(threads) + (threads == 1 ? " thread" : " threads");
}

std::string isect_name(const IsectMode &m) {
  switch (m.mode) {
    case ISC_INTERSECT_SAMPLE: return "sample";
    case ISC_INTERSECT_LINEAR: return "linear";
    case ISC_INTERSECT_SECANT: return "secant:" + std::to_string(m.secant_steps);
    case ISC_INTERSECT_EXACT: return "exact";
  }
  return "?";
}

std::string one_line(const std::string &s) {
  // A library message may span lines; the other control bytes come from
  // user text (a file name holding an escape sequence would drive the
  // terminal), so they are shown as printable() shows them.
  std::string out = s;
  for (char &c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return printable(out);
}

void check(isc_status status, const std::string &what, const char *message) {
  if (status == ISC_OK) return;
  std::string msg = what + ": " + isc_status_string(status);
  if (message && *message) msg += ": " + std::string(message);
  throw Error(one_line(msg));
}

void check(isc_status status, const isc_renderer *renderer, const std::string &what) {
  if (status == ISC_OK) return;
  check(status, what, renderer ? isc_renderer_error_message(renderer) : nullptr);
}

void set_isect(isc_renderer *r, const IsectMode &m) {
  check(isc_renderer_set_int(r, ISC_PARAM_INTERSECT, m.mode), r, "cannot set --isect");
  if (m.mode == ISC_INTERSECT_SECANT)
    check(isc_renderer_set_int(r, ISC_PARAM_SECANT_STEPS, m.secant_steps), r,
          "cannot set the secant steps");
}

isc_poly_backend parse_poly_backend(const std::string &name, const std::string &flag) {
  if (name == "cpu") return ISC_POLY_CPU;
  if (name == "gl") return ISC_POLY_GL;
  throw Error(flag + ": unknown polygon backend '" + name + "' (expected cpu or gl)");
}

const char *poly_backend_name(isc_poly_backend b) {
  switch (b) {
    case ISC_POLY_CPU: return "cpu";
    case ISC_POLY_GL: return "gl";
  }
  return "?";
}

isc_brick_mode parse_brick_mode(const std::string &name, const std::string &flag) {
  if (name == "auto") return ISC_BRICK_AUTO;
  if (name == "off") return ISC_BRICK_OFF;
  if (name == "on") return ISC_BRICK_ON;
  throw Error(flag + ": unknown brick mode '" + name + "' (expected on, off or auto)");
}

const char *brick_mode_name(isc_brick_mode m) {
  switch (m) {
    case ISC_BRICK_AUTO: return "auto";
    case ISC_BRICK_OFF: return "off";
    case ISC_BRICK_ON: return "on";
  }
  return "?";
}

namespace {

void param_bounds(isc_param param, const std::string &flag, double &lo, double &hi) {
  if (isc_param_bounds(param, &lo, &hi, nullptr, nullptr) != ISC_OK)
    throw Error(flag + ": the linked library does not know this parameter (" +
                std::to_string(int(param)) + ")");
}

}  // namespace

int32_t parse_int_param(const std::string &text, const std::string &flag, isc_param param) {
  double lo = 0, hi = 0;
  param_bounds(param, flag, lo, hi);
  return int32_t(parse_int(text, flag, int64_t(std::ceil(lo)), int64_t(std::floor(hi))));
}

float parse_float_param(const std::string &text, const std::string &flag, isc_param param) {
  double lo = 0, hi = 0;
  param_bounds(param, flag, lo, hi);
  float v = parse_float(text, flag);
  // Compared in float, as the library compares them (1e30 rounds past the
  // double bound 1e30 and is accepted).
  if (!(v >= float(lo) && v <= float(hi)))
    throw Error(flag + ": " + text + " is out of range [" + json_like(lo) + ", " + json_like(hi) +
                "]");
  return v;
}

bool parse_accel_flag(const std::string &f, Args &args, AccelOptions &o) {
  if (f == "--bsurf-backend") {
    o.backend = parse_poly_backend(args.value(f), f);
    o.have_backend = true;
  } else if (f == "--bsurf-block") {
    o.block = parse_int_param(args.value(f), f, ISC_PARAM_BSURF_BLOCK);
    o.have_block = true;
  } else if (f == "--bsurf-margin") {
    o.margin = parse_float_param(args.value(f), f, ISC_PARAM_BSURF_MARGIN);
    o.have_margin = true;
  } else if (f == "--bsurf-max-angle") {
    o.max_angle = parse_float_param(args.value(f), f, ISC_PARAM_BSURF_MAX_ANGLE);
    o.have_max_angle = true;
  } else if (f == "--bsurf-cut-views") {
    o.cut_views = parse_int_param(args.value(f), f, ISC_PARAM_BSURF_CUT_VIEWS);
    o.have_cut_views = true;
  } else if (f == "--parc-cell") {
    o.parc_cell = parse_int_param(args.value(f), f, ISC_PARAM_PARC_CELL);
    o.have_parc_cell = true;
  } else if (f == "--brick") {
    o.brick = parse_brick_mode(args.value(f), f);
    o.have_brick = true;
  } else {
    return false;
  }
  return true;
}

void apply_accel(isc_renderer *r, const AccelOptions &o) {
  if (o.have_backend)
    check(isc_renderer_set_int(r, ISC_PARAM_POLY_BACKEND, o.backend), r,
          std::string("cannot use --bsurf-backend ") + poly_backend_name(o.backend));
  if (o.have_block)
    check(isc_renderer_set_int(r, ISC_PARAM_BSURF_BLOCK, o.block), r, "cannot set --bsurf-block");
  if (o.have_margin)
    check(isc_renderer_set_float(r, ISC_PARAM_BSURF_MARGIN, o.margin), r,
          "cannot set --bsurf-margin");
  if (o.have_max_angle)
    check(isc_renderer_set_float(r, ISC_PARAM_BSURF_MAX_ANGLE, o.max_angle), r,
          "cannot set --bsurf-max-angle");
  if (o.have_cut_views)
    check(isc_renderer_set_int(r, ISC_PARAM_BSURF_CUT_VIEWS, o.cut_views), r,
          "cannot set --bsurf-cut-views");
  if (o.have_parc_cell)
    check(isc_renderer_set_int(r, ISC_PARAM_PARC_CELL, o.parc_cell), r, "cannot set --parc-cell");
  if (o.have_brick)
    check(isc_renderer_set_int(r, ISC_PARAM_BRICK, o.brick), r,
          std::string("cannot use --brick ") + brick_mode_name(o.brick));
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace iscli
