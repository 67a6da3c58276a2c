// `isocast render`: one image of one or more isosurfaces, written as PNG,
// with optional linear eye depth (PFM), frame statistics (JSON), the host's
// depth to end rays at (PFM) and the pick of one pixel (JSON on stdout).
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "cli_common.h"
#include "commands.h"
#include "error.h"
#include "image_io.h"
#include "json.h"
#include "orbit.h"
#include "scene_flags.h"
#include "table.h"

namespace iscli {

const char *const kRenderHelp =
    "usage: isocast render VOLUME.raw[.gz] --dims X Y Z --type uint8|int16|uint16|float32\n"
    "                      --iso V[:R,G,B[,A]] [--iso ...] [options]\n"
    "\n"
    "Renders isosurfaces of a headerless raw volume (x fastest, little-endian;\n"
    "NAME.raw.gz is read through zlib). The file must hold exactly X*Y*Z voxels.\n"
    "\n"
    "volume:\n"
    "  --dims X Y Z            voxels per axis (also X,Y,Z)\n"
    "  --type T                uint8, int16, uint16 or float32\n"
    "  --spacing SX SY SZ      voxel spacing in world units (default 1 1 1)\n"
    "  --rescale SLOPE,ICPT    stored s means s*SLOPE+ICPT (e.g. HU); --iso is in\n"
    "                          rescaled units (default 1,0)\n"
    "surfaces and image:\n"
    "  --iso V[:R,G,B[,A]]     an isovalue (required) and its straight colour in [0,1],\n"
    "                          alpha = opacity (default 1). Repeat it for up to 16\n"
    "                          surfaces of distinct values; translucent ones composite\n"
    "                          front to back. Without a colour: the first\n"
    "                          1,0.94,0.86,1, the next skin-like, bone-like, red, blue,\n"
    "                          green, violet, cyan, orange (all opaque), repeating\n"
    "  --color R,G,B[,A]       the first surface's colour (when its --iso has none)\n"
    "  --opacity-threshold F   a ray stops compositing surfaces once its opacity\n"
    "                          reaches F, in [0,1] (library default 0.95)\n"
    "  --background R,G,B[,A]  background in [0,1], A 1 if left out (default\n"
    "                          0,0,0,1: opaque black)\n"
    "  --material KA,KD,KS,N   ambient, diffuse, specular, shininess (library defaults)\n"
    "  --size WxH              image size (default 512x512)\n"
    "camera (world units):\n"
    "  --azimuth A             orbit camera azimuth in degrees (default 30)\n"
    "  --elevation E           orbit camera elevation in degrees (default 20)\n"
    "  --eye X,Y,Z             explicit eye position instead of the orbit camera\n"
    "  --center X,Y,Z          point looked at (with --eye; default: volume centre)\n"
    "  --up X,Y,Z              up vector (with --eye; default 0,0,1)\n"
    "  --fovy DEG              vertical field of view (default 30)\n"
    "  --near N --far F        clip distances (default: fitted around the volume)\n"
    "  --ortho                 orthographic projection (the view volume fits the volume)\n"
    "  Orbit convention: +z of the volume is up (these medical volumes run from\n"
    "  feet/neck at z=0 toward the head). Azimuth turns the eye about the z axis\n"
    "  through the volume centre, starting on the -y side (anterior for these CTs,\n"
    "  so azimuth 0 looks at the face) and reaching +x at 90. Elevation lifts the\n"
    "  eye toward +z. The camera frames the whole volume: its bounding sphere fits\n"
    "  the vertical and the horizontal field of view.\n"
    "clipping (world units, applied together: what is kept is kept by all):\n"
    "  --clip-plane A,B,C,D    keep the points where A*x + B*y + C*z + D >= 0 (up to 6;\n"
    "                          repeat the flag)\n"
    "  --clip-box X0,Y0,Z0,X1,Y1,Z1\n"
    "                          keep what lies inside this world-axis-aligned box\n"
    "  --clip-box-outside      keep what lies outside it instead (cut a window)\n"
    "  --cap-window LEVEL,WIDTH\n"
    "                          where a clip cuts the solid, the cap shows the field\n"
    "                          as grey: black below LEVEL-WIDTH/2, white above\n"
    "                          LEVEL+WIDTH/2 (rescaled units; WIDTH 0, the default,\n"
    "                          maps the volume's whole value range)\n"
    "  --no-cap                leave the cuts open (no caps)\n"
    "host geometry and picking:\n"
    "  --host-depth DEPTH.pfm  the host's opaque geometry as linear eye depth, in the\n"
    "                          format --depth-out writes (>= 0; +inf or NaN: none,\n"
    "                          and so is 0 with a perspective camera), exactly the\n"
    "                          image's size and seen with this camera: rays end\n"
    "                          there and --depth-out is the nearer of the two\n"
    "  --pick X,Y              print what lies under pixel X,Y (from the top left) as\n"
    "                          one JSON object on stdout instead of the summary line:\n"
    "                          x, y, hit, surface (the index of its --iso, from 0),\n"
    "                          cap, position, normal (world), value, t, depth (null\n"
    "                          when hit is false); after the render, with its host depth\n"
    "method and accuracy:\n"
    "  --method M              brute, minmax (default), parc, isbs, isbs-full (a method\n"
    "                          this library refuses is an error: exit status 2)\n"
    "  --isect I               sample, linear, secant:N, exact (default: the library's,\n"
    "                          exact since 0.4)\n"
    "  --step S                sampling step in voxels (library default 1)\n"
    "  --node M                min-max node size in cells (library default 4)\n"
    "  --beta B                min-max apron in voxels (library default m/2)\n"
    "  --threads N             worker threads; 0 = all cores (default 0)\n"
    "bounding surface, PARC and bricking (library defaults unless given):\n"
    "  --bsurf-backend B       cpu or gl: who draws the bounding surface and PARC's\n"
    "                          faces (gl needs a library built with OSMesa)\n"
    "  --bsurf-block K         one bounding-surface rectangle per KxK pixels\n"
    "  --bsurf-margin V        voxels each ray starts before the bounding surface\n"
    "  --bsurf-max-angle DEG   a view turned more than DEG from the previous frame is\n"
    "                          rendered as a full frame\n"
    "  --bsurf-cut-views 0|1   1: isbs-full uses the bounding surface where rays start\n"
    "                          inside the volume (clipping, a near plane cutting it);\n"
    "                          0 (default): it renders those frames as minmax\n"
    "  --parc-cell K           PARC macrocell size in cells per side\n"
    "  --brick on|off|auto     read voxels from a bricked copy (auto, the default:\n"
    "                          minmax and isbs-full, when it fits the memory limit)\n"
    "turntable (several frames with one renderer, so isbs carries its bounding\n"
    "surface from frame to frame):\n"
    "  --turntable N           render N frames; frame i is turned i*DEG degrees\n"
    "  --turn-step DEG         degrees per frame (default 5). The orbit camera's\n"
    "                          azimuth advances (a turn about +z, the orbit's up);\n"
    "                          with --eye the eye turns about --up through --center\n"
    "                          With --turntable, --out and --depth-out are printf\n"
    "                          patterns with exactly one %d-style conversion and no\n"
    "                          other % (frame_%03d.png: frame_000.png, ...; frames\n"
    "                          count from 0), and --stats is one JSON Lines file (one\n"
    "                          object per frame). Nothing is renamed into place until\n"
    "                          every frame has rendered.\n"
    "outputs (each written to a temporary file, renamed into place on success):\n"
    "  --out IMAGE.png         RGBA8 image, rows top-down\n"
    "  --depth-out DEPTH.pfm   linear eye depth in world units, +inf where nothing is\n"
    "                          hit; little-endian PFM (\"Pf\", scale -1.0, rows\n"
    "                          bottom-to-top)\n"
    "  --stats STATS.json      the frame statistics\n"
    "  -q, --quiet             no summary line on stdout\n"
    "\n"
    "Errors print one line \"isocast: error: ...\" on stderr and exit with status 2.\n"
    "example:\n"
    "  isocast render head.raw.gz --dims 64 64 93 --type int16 --spacing 3.2 3.2 1.5 \\\n"
    "      --iso 500 --azimuth 0 --elevation 10 --out head.png\n"
    "  skin at 30% opacity over the bone, front half cut away at y = 100:\n"
    "  isocast render head.raw.gz --dims 64 64 93 --type int16 --spacing 3.2 3.2 1.5 \\\n"
    "      --iso 500:0.9,0.64,0.52,0.3 --iso 1150 --clip-plane 0,1,0,-100 --out cut.png\n";

namespace {

struct RenderOptions {
  VolumeSpec volume;
  SceneFlags scene;  // --iso, --color, clipping, caps, --opacity-threshold
  float background[4] = {0, 0, 0, 1};
  bool have_material = false;
  double material[4] = {0, 0, 0, 0};
  uint32_t width = 512, height = 512;
  // camera
  bool have_eye = false, have_center = false, have_up = false;
  double eye[3] = {0, 0, 0}, center[3] = {0, 0, 0}, up[3] = {0, 0, 1};
  bool have_near = false, have_far = false;
  double z_near = 0, z_far = 0;
  double fovy = 30;
  bool have_orbit = false;
  double azimuth = 30, elevation = 20;
  bool ortho = false;
  // method
  isc_method method = ISC_METHOD_MINMAX;
  IsectMode isect;
  bool have_step = false, have_node = false, have_beta = false;
  float step = 1, beta = 0;
  int node = 8;
  int threads = 0;
  AccelOptions accel;
  // turntable: 0 = one frame, outputs are plain file names
  int turntable = 0;
  bool have_turn_step = false;
  double turn_step = 5;
  // the host's geometry and the pick
  std::string host_depth;
  bool have_pick = false;
  uint32_t pick_x = 0, pick_y = 0;
  // outputs
  std::string out, depth_out, stats;
  bool quiet = false;
};

// A --turntable output pattern: exactly one conversion %[0-]*[width]d|i|u
// (width at most two digits) and no other %.
void validate_frame_pattern(const std::string &p, const std::string &flag) {
  auto bad = [&](const std::string &why) {
    throw Error(flag + ": '" + p + "' is not a frame pattern (" + why +
                "; it needs exactly one %d-style conversion and no other %, e.g. frame_%03d.png)");
  };
  int conversions = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i] != '%') continue;
    size_t j = i + 1;
    while (j < p.size() && (p[j] == '0' || p[j] == '-')) ++j;
    size_t digits = 0;
    while (j < p.size() && p[j] >= '0' && p[j] <= '9') ++j, ++digits;
    if (j >= p.size() || !(p[j] == 'd' || p[j] == 'i' || p[j] == 'u'))
      bad("'%" + p.substr(i + 1, j + 1 - (i + 1)) + "' is not a %d-style conversion");
    if (digits > 2) bad("the field width has more than two digits");
    ++conversions;
    i = j;
  }
  if (conversions == 0) bad("no %d conversion");
  if (conversions > 1) bad(std::to_string(conversions) + " conversions");
  size_t slash = p.find_last_of('/');
  if (slash + 1 == p.size()) bad("no file name");
}

// Frame i's file: the pattern expanded with --turntable, else the name.
std::string frame_file_name(const RenderOptions &o, const std::string &pattern, int frame) {
  if (!o.turntable) return pattern;
  size_t start = pattern.find('%');
  size_t end = pattern.find_first_of("diu", start);
  std::string conv = pattern.substr(start, end + 1 - start);
  char buf[160];
  std::snprintf(buf, sizeof buf, conv.c_str(), frame);
  return pattern.substr(0, start) + buf + pattern.substr(end + 1);
}

void copy3(const std::vector<double> &v, double out[3]) {
  for (int a = 0; a < 3; ++a) out[a] = v[a];
}

RenderOptions parse_render_args(Args &args) {
  RenderOptions o;
  o.isect = library_default_isect();
  std::vector<std::string> positional;
  while (!args.done()) {
    std::string f = args.next();
    if (!is_flag(f)) {
      positional.push_back(f);
    } else if (f == "--dims") {
      std::vector<std::string> d = args.values(f, 3);
      for (int a = 0; a < 3; ++a) o.volume.dims[a] = parse_uint(d[a], f, 1, kMaxVolumeDim);
      o.volume.have_dims = true;
    } else if (f == "--type") {
      o.volume.type = parse_voxel_type(args.value(f));
      o.volume.have_type = true;
    } else if (f == "--spacing") {
      copy3(args.numbers(f, 3), o.volume.spacing);
      for (double s : o.volume.spacing)
        if (!(s > 0)) throw Error("--spacing: each spacing must be > 0");
    } else if (f == "--rescale") {
      std::vector<double> v = parse_number_list(args.value(f), f, 2, 2);
      if (!(v[0] > 0)) throw Error("--rescale: the slope must be > 0");
      o.volume.rescale_slope = v[0];
      o.volume.rescale_intercept = v[1];
    } else if (parse_scene_flag(f, args, o.scene)) {
      // --iso, --color, --clip-plane, --clip-box[-outside], caps, --opacity-threshold
    } else if (f == "--background") {
      parse_rgba(args.value(f), f, o.background);
    } else if (f == "--material") {
      std::vector<double> v = parse_number_list(args.value(f), f, 4, 4);
      for (int i = 0; i < 4; ++i) o.material[i] = v[i];
      o.have_material = true;
    } else if (f == "--size") {
      parse_size(args.value(f), f, ISC_MAX_VIEWPORT, o.width, o.height);
    } else if (f == "--eye") {
      copy3(args.numbers(f, 3), o.eye);
      o.have_eye = true;
    } else if (f == "--center") {
      copy3(args.numbers(f, 3), o.center);
      o.have_center = true;
    } else if (f == "--up") {
      copy3(args.numbers(f, 3), o.up);
      o.have_up = true;
    } else if (f == "--fovy") {
      o.fovy = parse_double(args.value(f), f);
      if (!(o.fovy > 0 && o.fovy < 180)) throw Error("--fovy must be in (0, 180) degrees");
    } else if (f == "--near") {
      o.z_near = parse_double(args.value(f), f);
      o.have_near = true;
    } else if (f == "--far") {
      o.z_far = parse_double(args.value(f), f);
      o.have_far = true;
    } else if (f == "--azimuth") {
      o.azimuth = parse_double(args.value(f), f);
      o.have_orbit = true;
    } else if (f == "--elevation") {
      o.elevation = parse_double(args.value(f), f);
      o.have_orbit = true;
    } else if (f == "--ortho") {
      o.ortho = true;
    } else if (f == "--method") {
      o.method = parse_method(args.value(f));
    } else if (f == "--isect") {
      o.isect = parse_isect(args.value(f));
    } else if (f == "--step") {
      o.step = parse_float(args.value(f), f);
      o.have_step = true;
    } else if (f == "--node") {
      o.node = int(parse_int(args.value(f), f, 1, 1 << 20));
      o.have_node = true;
    } else if (f == "--beta") {
      o.beta = parse_float(args.value(f), f);
      o.have_beta = true;
    } else if (f == "--threads") {
      o.threads = int(parse_int(args.value(f), f, 0, 1 << 16));
    } else if (parse_accel_flag(f, args, o.accel)) {
      // --bsurf-*, --parc-cell, --brick
    } else if (f == "--turntable") {
      o.turntable = int(parse_int(args.value(f), f, 1, 100000));
    } else if (f == "--turn-step") {
      o.turn_step = parse_double(args.value(f), f);
      if (!(std::fabs(o.turn_step) <= 360)) throw Error("--turn-step must be in [-360, 360] degrees");
      o.have_turn_step = true;
    } else if (f == "--host-depth") {
      o.host_depth = args.value(f);
    } else if (f == "--pick") {
      if (o.have_pick) throw Error("--pick is given twice (one pixel per run)");
      std::vector<std::string> xy = args.values(f, 2);
      o.pick_x = uint32_t(parse_uint(xy[0], f + " X", 0, ISC_MAX_VIEWPORT));
      o.pick_y = uint32_t(parse_uint(xy[1], f + " Y", 0, ISC_MAX_VIEWPORT));
      o.have_pick = true;
    } else if (f == "--out") {
      o.out = args.value(f);
    } else if (f == "--depth-out") {
      o.depth_out = args.value(f);
    } else if (f == "--stats") {
      o.stats = args.value(f);
    } else if (f == "-q" || f == "--quiet") {
      o.quiet = true;
    } else {
      throw Error("unknown flag '" + f + "' for render (see isocast render --help)");
    }
  }
  if (positional.empty()) throw Error("render needs a VOLUME file (see isocast render --help)");
  if (positional.size() > 1) throw Error("render takes one VOLUME file, got '" + positional[1] + "' too");
  o.volume.path = positional[0];
  if (!o.volume.have_dims) throw Error("--dims X Y Z is required");
  if (!o.volume.have_type) throw Error("--type uint8|int16|uint16|float32 is required");
  validate_scene(o.scene);
  if (o.have_pick && (o.pick_x >= o.width || o.pick_y >= o.height))
    throw Error(format("--pick: pixel %u,%u is outside the %ux%u image (x in [0, %u], y in [0, %u] "
                       "from the top left)",
                       o.pick_x, o.pick_y, o.width, o.height, o.width - 1, o.height - 1));
  // Both belong to one camera: a turntable moves it.
  if (o.turntable && !o.host_depth.empty())
    throw Error("--host-depth holds one view's depth; it cannot be combined with --turntable");
  if (o.turntable && o.have_pick) throw Error("--pick picks in one view; it cannot be combined with --turntable");
  if (!o.have_eye && (o.have_center || o.have_up))
    throw Error("--center and --up need --eye (the orbit camera uses --azimuth/--elevation)");
  if (o.have_eye && o.have_orbit)
    throw Error("--azimuth/--elevation set the orbit camera; they cannot be combined with --eye");
  if (o.have_turn_step && !o.turntable) throw Error("--turn-step needs --turntable N");
  if (o.turntable) {
    if (!o.out.empty()) validate_frame_pattern(o.out, "--out");
    if (!o.depth_out.empty()) validate_frame_pattern(o.depth_out, "--depth-out");
    if (o.stats.find('%') != std::string::npos)
      throw Error("--stats: with --turntable it is one JSON Lines file (one line per frame), "
                  "not a pattern: '" + o.stats + "' has a %");
  }
  // Distinct outputs, or one rename would clobber another: told apart by
  // the file they name (./a.png, dir/../a.png and a symlink to a.png are
  // a.png), not by their spelling.
  std::set<std::string> names;
  auto claim = [&](const std::string &name) {
    if (!names.insert(output_identity(name)).second)
      throw Error("the same file '" + name + "' is given for two outputs");
  };
  if (!o.stats.empty()) claim(o.stats);
  const int frames = std::max(1, o.turntable);
  for (int i = 0; i < frames; ++i) {
    if (!o.out.empty()) claim(frame_file_name(o, o.out, i));
    if (!o.depth_out.empty()) claim(frame_file_name(o, o.depth_out, i));
  }
  return o;
}

// Without overflow: --eye 1e200,1e200,1e200 squared is past double's range.
double length3(const double v[3]) { return std::hypot(v[0], std::hypot(v[1], v[2])); }

// The camera of frame turn_deg degrees into the turntable (0: the view as
// given).
CameraSetup camera_setup(const RenderOptions &o, const WorldBox &box, double aspect,
                         double turn_deg) {
  CameraSetup s;
  if (!o.have_eye) {
    s = orbit_camera(box, o.azimuth + turn_deg, o.elevation, o.fovy, aspect, o.ortho);
  } else {
    s.ortho = o.ortho;
    s.fovy_deg = o.fovy;
    for (int a = 0; a < 3; ++a) s.eye[a] = o.eye[a];
    if (o.have_center)
      for (int a = 0; a < 3; ++a) s.center[a] = o.center[a];
    else
      box.center(s.center);
    double f[3] = {s.center[0] - s.eye[0], s.center[1] - s.eye[1], s.center[2] - s.eye[2]};
    double flen = length3(f);
    if (!(flen > 1e-12 * std::max(1.0, length3(s.eye))))
      throw Error("degenerate camera: --eye equals " +
                  std::string(o.have_center ? "--center" : "the volume centre (the default --center)"));
    if (o.have_up) {
      for (int a = 0; a < 3; ++a) s.up[a] = o.up[a];
      if (!(length3(s.up) > 0)) throw Error("degenerate camera: --up is the zero vector");
      double c[3] = {f[1] * s.up[2] - f[2] * s.up[1], f[2] * s.up[0] - f[0] * s.up[2],
                     f[0] * s.up[1] - f[1] * s.up[0]};
      if (!(length3(c) > 1e-9 * flen * length3(s.up)))
        throw Error("degenerate camera: --up is parallel to the view direction");
    } else {
      // Default up +z; looking straight down or up, use +y or -y (as the
      // orbit camera does at elevation +-90).
      s.up[0] = 0, s.up[1] = 0, s.up[2] = 1;
      if (std::hypot(f[0], f[1]) <= 1e-9 * flen) s.up[1] = f[2] < 0 ? 1 : -1, s.up[2] = 0;
    }
    if (turn_deg != 0) {
      const double axis[3] = {s.up[0], s.up[1], s.up[2]};
      orbit_about_axis(s, axis, turn_deg);
    }
    fit_clip_to_box(s, box, aspect);
  }
  if (o.have_near) s.z_near = o.z_near;
  if (o.have_far) s.z_far = o.z_far;
  if (!(s.z_near < s.z_far)) throw Error("the near clip distance must be less than the far one");
  if (!s.ortho && !(s.z_near > 0)) throw Error("--near must be > 0 for a perspective camera");
  return s;
}

// The frame statistics as one JSON object; frame >= 0 adds the turntable
// fields.
void stats_json(JsonWriter &j, const isc_frame_stats &st, const RenderOptions &o, int frame,
                double turn_deg) {
  j.begin_object();
  if (frame >= 0) j.field("frame", frame).field("turn_deg", turn_deg);
  j.field("width", o.width).field("height", o.height);
  j.field("method", method_name(o.method)).field("isect", isect_name(o.isect));
  j.field("iso", o.scene.surfaces[0].value);  // the first, as before v0.3
  j.key("isosurfaces").begin_array();
  for (const isc_isosurface &surf : isosurfaces_of(o.scene)) {
    j.begin_object().field("value", surf.value);
    j.key("rgba").inline_array();
    for (float c : surf.rgba) j.value(c);
    j.end_array().end_object();
  }
  j.end_array();
  j.field("volume", o.volume.path);
  j.field("ms_surface", st.ms_surface).field("ms_polygon", st.ms_polygon);
  j.field("ms_raycast", st.ms_raycast).field("ms_total", st.ms_total);
  j.field("rays_cast", st.rays_cast).field("rays_ruled_out", st.rays_ruled_out);
  j.field("rays_hit", st.rays_hit).field("samples", st.samples);
  j.field("cells_tested", st.cells_tested).field("nodes_skipped", st.nodes_skipped);
  j.field("nodes_descended", st.nodes_descended).field("polygons", st.polygons);
  j.field("full_frame", st.full_frame).field("threads", st.threads);
  j.end_object();
}

// The host depth file: linear eye depth as --depth-out writes it, one value
// per pixel of this image (rows top-down once read).
FloatImage read_host_depth(const RenderOptions &o) {
  FloatImage img;
  try {
    img = read_pfm(o.host_depth);
  } catch (const Error &e) {
    throw Error(std::string("--host-depth: ") + e.what());
  }
  if (img.width != o.width || img.height != o.height)
    throw Error(format("--host-depth: '%s' is %ux%u, but the image is %ux%u (--size): they must "
                       "be equal",
                       printable(o.host_depth).c_str(), img.width, img.height, o.width, o.height));
  // Eye depth is a distance in front of the eye; NaN and +inf mean no
  // geometry there.
  for (size_t i = 0; i < img.values.size(); ++i) {
    const float d = img.values[i];
    if (d < 0)
      throw Error(format("--host-depth: '%s' has depth %g at pixel %zu,%zu (x, y from the top "
                         "left); eye depths are >= 0, +inf or NaN where there is no geometry",
                         printable(o.host_depth).c_str(), double(d), i % o.width, i / o.width));
  }
  return img;
}

// The pick as one JSON line, fields named after isc_pick_result; a miss
// has hit false and nulls where a hit has values.
std::string pick_json(const RenderOptions &o, const isc_pick_result &p) {
  JsonWriter j(true);
  j.begin_object();
  j.field("x", o.pick_x).field("y", o.pick_y);
  j.field("hit", p.hit != 0);
  auto vec3 = [&](const char *name, const double v[3]) {
    j.key(name).inline_array().value(v[0]).value(v[1]).value(v[2]).end_array();
  };
  if (p.hit) {
    j.field("surface", int(p.surface)).field("cap", p.cap != 0);
    vec3("position", p.position);
    vec3("normal", p.normal);
    j.field("value", p.value).field("t", p.t).field("depth", p.depth);
  } else {
    j.key("surface").null().field("cap", false);
    for (const char *k : {"position", "normal", "value", "t", "depth"}) j.key(k).null();
  }
  j.end_object();
  return j.str();
}

}  // namespace

int run_render(Args &args, const char *) {
  RenderOptions o = parse_render_args(args);
  const int frames = std::max(1, o.turntable);

  // Open the first frame's outputs before any work, so an unwritable one
  // fails at once. Every file is written to a temporary and only renamed
  // into place once all frames have rendered: a failure leaves nothing.
  std::vector<std::unique_ptr<AtomicFile>> staged;  // finished frames' files
  std::unique_ptr<AtomicFile> out_file, depth_file, stats_file;
  if (!o.out.empty()) out_file = std::make_unique<AtomicFile>(frame_file_name(o, o.out, 0));
  if (!o.depth_out.empty())
    depth_file = std::make_unique<AtomicFile>(frame_file_name(o, o.depth_out, 0));
  if (!o.stats.empty()) stats_file = std::make_unique<AtomicFile>(o.stats);

  // The renderer and its parameters before the volume is read, so a refused
  // method or value fails fast.
  RendererPtr r(isc_renderer_create(o.width, o.height));
  if (!r) check(isc_last_status(), "cannot create the renderer", isc_last_error_message());
  isc_renderer *rr = r.get();
  apply_scene(rr, o.scene);
  check(isc_renderer_set_background(rr, o.background), rr, "cannot set --background");
  check(isc_renderer_set_int(rr, ISC_PARAM_METHOD, o.method), rr,
        std::string("cannot use --method ") + method_name(o.method));
  set_isect(rr, o.isect);
  if (o.have_step) check(isc_renderer_set_float(rr, ISC_PARAM_STEP, o.step), rr, "cannot set --step");
  if (o.have_node)
    check(isc_renderer_set_int(rr, ISC_PARAM_MINMAX_NODE, o.node), rr, "cannot set --node");
  if (o.have_beta)
    check(isc_renderer_set_float(rr, ISC_PARAM_MINMAX_BETA, o.beta), rr, "cannot set --beta");
  if (o.have_material) {
    const isc_param p[4] = {ISC_PARAM_AMBIENT, ISC_PARAM_DIFFUSE, ISC_PARAM_SPECULAR,
                            ISC_PARAM_SHININESS};
    for (int i = 0; i < 4; ++i)
      check(isc_renderer_set_float(rr, p[i], float(o.material[i])), rr, "cannot set --material");
  }
  apply_accel(rr, o.accel);
  check(isc_renderer_set_int(rr, ISC_PARAM_THREADS, o.threads), rr, "cannot set --threads");

  FloatImage host_depth;
  if (!o.host_depth.empty()) host_depth = read_host_depth(o);

  LoadedVolume vol;
  load_volume(o.volume, 0, vol);

  const double aspect = double(o.width) / double(o.height);
  std::vector<uint8_t> rgba(size_t(o.width) * o.height * 4);
  std::vector<float> depth(o.depth_out.empty() ? 0 : size_t(o.width) * o.height);
  isc_frame_buffers fb;
  isc_frame_buffers_init(&fb);
  fb.rgba = rgba.data();
  fb.rgba_pitch = size_t(o.width) * 4;
  if (!o.depth_out.empty()) {
    fb.depth = depth.data();
    fb.depth_pitch = size_t(o.width) * sizeof(float);
    fb.depth_mode = ISC_DEPTH_EYE;
  }
  if (!o.host_depth.empty()) {
    fb.host_depth = host_depth.values.data();
    fb.host_depth_pitch = size_t(o.width) * sizeof(float);
    fb.host_depth_mode = ISC_DEPTH_EYE;
  }

  std::string summary;
  for (int frame = 0; frame < frames; ++frame) {
    const double turn = o.turntable ? frame * o.turn_step : 0.0;
    CameraSetup cs = camera_setup(o, vol.box, aspect, turn);
    isc_camera cam;
    check(make_camera(cs, aspect, &cam), "bad camera (check --eye, --center, --up, --near, --far)");
    check(isc_renderer_set_camera(rr, &cam), rr, "cannot set the camera");
    isc_frame_stats st;
    isc_frame_stats_init(&st);
    check(isc_renderer_render(rr, vol.handle.get(), &fb, &st), rr,
          o.turntable ? "render of frame " + std::to_string(frame) + " failed" : "render failed");

    if (!out_file && !o.out.empty())
      out_file = std::make_unique<AtomicFile>(frame_file_name(o, o.out, frame));
    if (!depth_file && !o.depth_out.empty())
      depth_file = std::make_unique<AtomicFile>(frame_file_name(o, o.depth_out, frame));
    if (out_file) {
      write_png_rgba(*out_file, o.width, o.height, rgba.data(), fb.rgba_pitch);
      out_file->finish();
      staged.push_back(std::move(out_file));
    }
    if (depth_file) {
      write_pfm(*depth_file, o.width, o.height, depth.data(), fb.depth_pitch);
      depth_file->finish();
      staged.push_back(std::move(depth_file));
    }
    if (stats_file) {
      JsonWriter j(o.turntable != 0);  // JSON Lines for a turntable
      stats_json(j, st, o, o.turntable ? frame : -1, turn);
      std::string text = j.str();
      stats_file->write(text.data(), text.size());
    }

    std::string line = format("%ux%u %s/%s iso %s: %.2f ms (raycast %.2f ms), %llu rays, %llu hits",
                              o.width, o.height, method_name(o.method), isect_name(o.isect).c_str(),
                              iso_list_text(o.scene).c_str(), st.ms_total, st.ms_raycast,
                              (unsigned long long)st.rays_cast, (unsigned long long)st.rays_hit);
    if (!o.out.empty()) line += " -> " + frame_file_name(o, o.out, frame);
    if (o.turntable) line = format("frame %d/%d turn %g: ", frame, frames, turn) + line;
    summary = "isocast: " + line + "\n";
    // A turntable reports each frame as it goes; one frame once it is written.
    if (!o.quiet && o.turntable) std::fputs(summary.c_str(), stdout);
  }
  // The pick before any file is committed, so a refused pick leaves none.
  std::string pick;
  if (o.have_pick) {
    isc_pick_result p;
    isc_pick_result_init(&p);
    check(isc_renderer_pick(rr, vol.handle.get(), o.pick_x, o.pick_y, &p), rr,
          format("--pick %u,%u failed", o.pick_x, o.pick_y));
    pick = pick_json(o, p);
  }
  // Every output written out before any replaces its target: a stats
  // file that cannot be written (a full disk) must not leave the images
  // committed.
  if (stats_file) stats_file->finish();
  for (auto &f : staged) f->commit();
  if (stats_file) stats_file->commit();
  // With --pick, stdout is the pick's JSON alone.
  if (o.have_pick) std::fputs(pick.c_str(), stdout);
  else if (!o.quiet && !o.turntable) std::fputs(summary.c_str(), stdout);
  return 0;
}

}  // namespace iscli
