// What `isocast render` shows of a volume beyond the camera: several
// isosurfaces with colours, clip planes, a clip box, caps and the opacity
// threshold. Parsing checks each value as far as the CLI can, so a bad one
// fails with a message naming its flag before any work; apply() hands the
// rest to the library.
#ifndef ISOCAST_CLI_SCENE_FLAGS_H
#define ISOCAST_CLI_SCENE_FLAGS_H

#include <isocast.h>

#include <array>
#include <string>
#include <vector>

#include "args.h"

namespace iscli {

// One --iso V[:R,G,B[,A]].
struct SurfaceFlag {
  float value = 0;
  bool have_color = false;
  float rgba[4] = {0, 0, 0, 0};
};

struct SceneFlags {
  std::vector<SurfaceFlag> surfaces;  // in the order given (pick reports this index)
  bool have_color = false;            // --color: the first surface's colour
  float color[4] = {0, 0, 0, 0};
  std::vector<std::array<double, 4>> clip_planes;  // world space, a,b,c,d
  bool have_clip_box = false, clip_box_outside = false;
  double box_lo[3] = {0, 0, 0}, box_hi[3] = {0, 0, 0};  // world, axis-aligned
  bool no_cap = false;
  bool have_cap_window = false;
  float cap_level = 0, cap_width = 0;
  bool have_opacity_threshold = false;
  float opacity_threshold = 0;
};

// The colour a surface without one gets: index 0 the single-surface
// default, then a skin-like, a bone-like and a few distinct opaque ones,
// repeating.
void default_surface_color(size_t index, float rgba[4]);

// Parses flag (--iso, --color, --clip-plane, --clip-box, --clip-box-outside,
// --no-cap, --cap-window, --opacity-threshold) and its value into scene;
// false if flag is none of them. Throws iscli::Error naming the flag.
bool parse_scene_flag(const std::string &flag, Args &args, SceneFlags &scene);

// Checks what needs all flags at once (--iso given, at most
// ISC_MAX_ISOSURFACES distinct values, --color against a coloured first
// --iso, --clip-box-outside without --clip-box, --cap-window with --no-cap).
void validate_scene(const SceneFlags &scene);

// The surfaces as the library takes them, colours filled in.
std::vector<isc_isosurface> isosurfaces_of(const SceneFlags &scene);

// Sets surfaces, clipping, caps and the threshold on the renderer; throws
// iscli::Error naming the flag the library refused.
void apply_scene(isc_renderer *renderer, const SceneFlags &scene);

// "400" or "-500+400": the isovalues in the order given.
std::string iso_list_text(const SceneFlags &scene);

}  // namespace iscli

#endif
