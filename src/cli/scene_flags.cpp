#include "scene_flags.h"

#include <set>

#include "cli_common.h"
#include "error.h"
#include "json.h"

namespace iscli {

void default_surface_color(size_t index, float rgba[4]) {
  // Index 0 is what a lone --iso has always been; a CT's second surface
  // is usually the skin or the bone, so those come next.
  static const float kFirst[4] = {1.0f, 0.94f, 0.86f, 1.0f};
  static const float kPalette[][4] = {
      {0.90f, 0.64f, 0.52f, 1.0f},  // skin
      {0.90f, 0.88f, 0.66f, 1.0f},  // bone
      {0.82f, 0.26f, 0.22f, 1.0f},  // red
      {0.36f, 0.52f, 0.90f, 1.0f},  // blue
      {0.42f, 0.76f, 0.46f, 1.0f},  // green
      {0.66f, 0.46f, 0.86f, 1.0f},  // violet
      {0.36f, 0.80f, 0.84f, 1.0f},  // cyan
      {0.95f, 0.62f, 0.22f, 1.0f},  // orange
  };
  const size_t n = sizeof kPalette / sizeof kPalette[0];
  const float *c = index == 0 ? kFirst : kPalette[(index - 1) % n];
  for (int i = 0; i < 4; ++i) rgba[i] = c[i];
}

namespace {

// V or V:R,G,B[,A]. The value comes first, so a negative one ("-500:...")
// needs no quoting.
SurfaceFlag parse_surface(const std::string &text, const std::string &flag) {
  SurfaceFlag s;
  const size_t colon = text.find(':');
  if (colon == 0) throw Error(flag + ": '" + text + "' has no value before the colon (want V or V:R,G,B[,A])");
  s.value = parse_float(text.substr(0, colon), flag);
  if (colon != std::string::npos) {
    parse_rgba(text.substr(colon + 1), flag + " " + text.substr(0, colon) + ":R,G,B[,A]", s.rgba);
    s.have_color = true;
  }
  return s;
}

std::string number_text(float v) { return json_number(v); }

}  // namespace

bool parse_scene_flag(const std::string &f, Args &args, SceneFlags &s) {
  if (f == "--iso") {
    s.surfaces.push_back(parse_surface(args.value(f), f));
  } else if (f == "--color") {
    parse_rgba(args.value(f), f, s.color);
    s.have_color = true;
  } else if (f == "--clip-plane") {
    const std::string text = args.value(f);
    std::vector<double> v = parse_number_list(text, f, 4, 4);
    if (v[0] == 0 && v[1] == 0 && v[2] == 0)
      throw Error(f + ": '" + text + "': the normal A,B,C must not be zero");
    if (s.clip_planes.size() == ISC_MAX_CLIP_PLANES)
      throw Error(f + ": at most " + std::to_string(ISC_MAX_CLIP_PLANES) + " clip planes");
    s.clip_planes.push_back({v[0], v[1], v[2], v[3]});
  } else if (f == "--clip-box") {
    const std::string text = args.value(f);
    std::vector<double> v = parse_number_list(text, f, 6, 6);
    for (int a = 0; a < 3; ++a)
      if (!(v[a] <= v[a + 3]))
        throw Error(f + ": '" + text + "': want X0,Y0,Z0,X1,Y1,Z1 with X0 <= X1, Y0 <= Y1, Z0 <= Z1");
    for (int a = 0; a < 3; ++a) {
      s.box_lo[a] = v[a];
      s.box_hi[a] = v[a + 3];
    }
    s.have_clip_box = true;
  } else if (f == "--clip-box-outside") {
    s.clip_box_outside = true;
  } else if (f == "--no-cap") {
    s.no_cap = true;
  } else if (f == "--cap-window") {
    const std::string text = args.value(f);
    std::vector<std::string> parts = split(text, ',');
    if (parts.size() != 2)
      throw Error(f + ": '" + text + "' should be LEVEL,WIDTH (two comma-separated numbers)");
    s.cap_level = parse_float_param(parts[0], f + " level", ISC_PARAM_CAP_LEVEL);
    s.cap_width = parse_float_param(parts[1], f + " width", ISC_PARAM_CAP_WIDTH);
    s.have_cap_window = true;
  } else if (f == "--opacity-threshold") {
    s.opacity_threshold = parse_float_param(args.value(f), f, ISC_PARAM_OPACITY_THRESHOLD);
    s.have_opacity_threshold = true;
  } else {
    return false;
  }
  return true;
}

void validate_scene(const SceneFlags &s) {
  if (s.surfaces.empty()) throw Error("--iso V is required");
  if (s.surfaces.size() > ISC_MAX_ISOSURFACES)
    throw Error("--iso: " + std::to_string(s.surfaces.size()) + " isosurfaces, at most " +
                std::to_string(ISC_MAX_ISOSURFACES));
  // The library renders only the first of equal values; from the command
  // line a repeat is a mistake, not a choice.
  std::set<float> seen;
  for (const SurfaceFlag &sf : s.surfaces)
    if (!seen.insert(sf.value).second)
      throw Error("--iso: the value " + number_text(sf.value) + " is given twice");
  if (s.have_color && s.surfaces[0].have_color)
    throw Error("--color and --iso " + number_text(s.surfaces[0].value) +
                ":R,G,B,A both colour the first surface; give one");
  if (s.clip_box_outside && !s.have_clip_box)
    throw Error("--clip-box-outside needs --clip-box X0,Y0,Z0,X1,Y1,Z1");
  if (s.no_cap && s.have_cap_window)
    throw Error("--cap-window sets the caps' grey map, but --no-cap turns the caps off");
}

std::vector<isc_isosurface> isosurfaces_of(const SceneFlags &s) {
  std::vector<isc_isosurface> out;
  for (size_t i = 0; i < s.surfaces.size(); ++i) {
    const SurfaceFlag &sf = s.surfaces[i];
    isc_isosurface surf;
    surf.value = sf.value;
    const float *given = sf.have_color ? sf.rgba : i == 0 && s.have_color ? s.color : nullptr;
    if (given)
      for (int c = 0; c < 4; ++c) surf.rgba[c] = given[c];
    else
      default_surface_color(i, surf.rgba);
    out.push_back(surf);
  }
  return out;
}

void apply_scene(isc_renderer *r, const SceneFlags &s) {
  std::vector<isc_isosurface> surfs = isosurfaces_of(s);
  check(isc_renderer_set_isosurfaces(r, surfs.data(), uint32_t(surfs.size())), r,
        "cannot set the isosurfaces (--iso)");
  if (!s.clip_planes.empty()) {
    std::vector<double> planes;
    for (const auto &p : s.clip_planes) planes.insert(planes.end(), p.begin(), p.end());
    check(isc_renderer_set_clip_planes(r, planes.data(), uint32_t(s.clip_planes.size())), r,
          "cannot set --clip-plane");
  }
  if (s.have_clip_box) {
    isc_clip_box box;
    isc_clip_box_init(&box);  // box_to_world stays the identity: a world-aligned box
    box.mode = s.clip_box_outside ? ISC_CLIP_BOX_OUTSIDE : ISC_CLIP_BOX_INSIDE;
    for (int a = 0; a < 3; ++a) {
      box.lo[a] = s.box_lo[a];
      box.hi[a] = s.box_hi[a];
    }
    check(isc_renderer_set_clip_box(r, &box), r,
          s.clip_box_outside ? "cannot set --clip-box with --clip-box-outside"
                             : "cannot set --clip-box");
  }
  if (s.no_cap) check(isc_renderer_set_int(r, ISC_PARAM_CAP, 0), r, "cannot set --no-cap");
  if (s.have_cap_window) {
    check(isc_renderer_set_float(r, ISC_PARAM_CAP_LEVEL, s.cap_level), r,
          "cannot set the --cap-window level");
    check(isc_renderer_set_float(r, ISC_PARAM_CAP_WIDTH, s.cap_width), r,
          "cannot set the --cap-window width");
  }
  if (s.have_opacity_threshold)
    check(isc_renderer_set_float(r, ISC_PARAM_OPACITY_THRESHOLD, s.opacity_threshold), r,
          "cannot set --opacity-threshold");
}

std::string iso_list_text(const SceneFlags &s) {
  std::string t;
  for (const SurfaceFlag &sf : s.surfaces) t += (t.empty() ? "" : "+") + number_text(sf.value);
  return t;
}

}  // namespace iscli
