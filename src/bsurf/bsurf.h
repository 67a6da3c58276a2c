/// \file bsurf.h
/// \brief The image-space bounding surface (the paper's section 3): what a
/// frame saves for the next one, the mesh built from it, and the rule that
/// starts each new ray at the surface. The rules and why they are
/// conservative are in docs/bsurf.md.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "common/line_vector.h"
#include "trace/ray.h"

namespace isc {

class ThreadPool;

class BoxContour;

/// indexToClip with its depth row remapped so that the box [0, n-1]^3
/// spans window z [0, 1] (clamped to the camera's own near and far): the
/// 24-bit depth buffer then spends its precision on the volume only. Under
/// perspective the near plane stays within kMaxDepthRatio of the farthest
/// corner's depth: a camera near 1e-7 of the box's depth would otherwise
/// round every face to window z 1. What lies nearer than that plane is not
/// drawn; the rays that enter the box there search it themselves
/// (SurfaceStart::tNearPlane); *nearRaised (if given) says whether the
/// ratio moved the near plane. farPad (index units, > 0) moves the far
/// plane out to the box grown by farPad on every side, past the camera's
/// own far plane if that cuts the box: a bounding surface's front up to
/// the margin beyond a ray's end must be drawn, or the ray that passes in
/// front of it is ruled out instead of searching the margin before its
/// end. *farZ (if given): the window z of the camera's far plane under
/// the result (>= 1 where it lies beyond the fitted range). *resolved (if
/// given) is false where the box's corners share one NDC depth to rounding
/// (a depth range of 1e118 against a box of a few units): the camera's
/// matrix is returned, and no drawn face then tells where along a ray it
/// lies.
constexpr double kMaxDepthRatio = 4096.0;
glm::dmat4 fitDepthToBox(const glm::dmat4& indexToClip, const int dims[3],
                         bool* nearRaised = nullptr, double farPad = 0.0,
                         double* farZ = nullptr, bool* resolved = nullptr);

/// Corner c (bit a: the high end along axis a) of the box [0, n-1]^3 of
/// dims, index space, homogeneous.
glm::dvec4 boxCorner(const int dims[3], int c);

/// Whether the far plane of indexToClip cuts the box [0, n-1]^3 (a corner
/// in front of the eye lies beyond it): rays then end there, not at the
/// box's far side, and a miss saw nothing beyond the far plane.
bool farPlaneCutsBox(const glm::dmat4& indexToClip, const int dims[3]);
/// Whether some of the box lies in front of the near plane of indexToClip
/// (or at or behind its eye): the frame's rays then start inside the box.
bool nearPlaneCutsBox(const glm::dmat4& indexToClip, const int dims[3]);

enum PixelKind : uint8_t { kNoBox = 0, kMiss = 1, kHit = 2 };

/// What a frame leaves for the next: per pixel its kind and the window z
/// (under the frame's fitted projection) of its hit or, for a miss, of
/// its exit from the box. Row 0 is the bottom row.
struct SavedFrame {
  LineVector<float> z;
  LineVector<uint8_t> kind;
  // With clipping or nearCut (levels): the ray's levelCode where it
  // entered what the clip keeps, or at the near plane (kNoLevel: not
  // known), for the entry-level rule (SurfaceStart::seen) and
  // markLevelWalls.
  LineVector<uint16_t> level;
  // For a ray in two parts: the window z of the middle of the hole
  // between them, to tell which part's level holds at a depth.
  LineVector<float> holeZ;
  glm::dmat4 indexToClip{1.0};  // fitted
  glm::dmat3 viewRotation{1.0};
  int width = 0, height = 0;
  bool farCut = false;   // farPlaneCutsBox for this frame's camera
  bool nearCut = false;  // nearPlaneCutsBox for this frame's camera
  bool levels = false;   // level holds the entry levels
  bool valid = false;

  /// Heap bytes held (capacities, not sizes).
  uint64_t memoryBytes() const noexcept {
    return (z.capacity() + holeZ.capacity()) * sizeof(float) + kind.capacity() +
           level.capacity() * sizeof(uint16_t);
  }
};

/// SavedFrame::level of a pixel without a ray.
constexpr uint16_t kNoLevel = 0xFFFF;

/// SavedFrame::level of a ray that entered at level `first` and, where a
/// clip box kept outside cut it in two, entered its second part at level
/// `second` (-1: one part). The two parts' levels both count: behind the
/// hole the saved rays sampled from the second entry on, so two of them
/// entering there at different levels have a surface between them too.
/// Levels are at most ISC_MAX_ISOSURFACES, so codes stay below kNoLevel.
inline uint16_t levelCode(int first, int second) noexcept {
  return uint16_t(first | (second + 1) << 8);
}

/// Where rays enter inside the box (on a clip plane, or at a near plane
/// that cuts it), two neighbouring saved rays that entered at different
/// levels have a surface between them that neither sampled, in front of
/// their hits: saves each such pixel (one with a known level and, among
/// the 8 around it, one with another level or a miss without one) as a
/// hit at its entry, entryZ[i] (window z), so the mesh bounds the space
/// there; at the middle of the hole (saved.holeZ) where only the second
/// parts' levels differ, since the wall starts behind the hole (the hole
/// itself is clipped alike in every frame).
/// Returns the number of pixels changed. scratch: working memory, kept
/// by the caller so that later frames allocate nothing.
int markLevelWalls(SavedFrame& saved, const float* entryZ, std::vector<uint16_t>& scratch);

/// The saved frame reduced to k x k blocks: a block is a hit if any pixel
/// of it or of the ring of pixels around it is (at the nearest such hit),
/// else a miss if any pixel is (at its farthest exit), else outside the
/// box.
struct BlockGrid {
  int k = 1, cols = 0, rows = 0, width = 0, height = 0;
  std::vector<float> z;
  std::vector<uint8_t> kind;
  std::vector<float> rowMin;  // scratch of build()
  std::vector<float> hitMin;  // per pixel, the nearest hit of its 3x3

  /// Builds the grid of blocks of k x k pixels from the saved frame, its
  /// rows split between the pool's threads (ThreadPool::runSplit).
  void build(const SavedFrame& f, int k, ThreadPool& pool);
  /// build()'s blocks of block rows [r0, r1) (hitMin done for their pixels).
  void buildBlocks(const SavedFrame& f, int r0, int r1, uint8_t miss);
  /// Allocates what build() needs for any k on a width x height frame.
  void reserve(int width, int height);
  /// Heap bytes held (capacities, not sizes).
  uint64_t memoryBytes() const noexcept {
    return (z.capacity() + rowMin.capacity() + hitMin.capacity()) * sizeof(float) +
           kind.capacity() * sizeof(uint8_t);
  }
  /// The depth a wall between two blocks reaches on this block's side.
  float wallDepth(size_t b) const noexcept {
    return kind[b] == kNoBox ? 1.0f : z[b];
  }

  /// The walls over the whole depth range on the viewport's border, for
  /// block (r, c) if it lies there; with bothSides each also in the
  /// opposite winding, so that culling keeps one (a ray may enter the
  /// saved frustum through them from either side). Returns their count.
  template <class Sink>
  int emitBorder(int r, int c, Sink& sink, bool bothSides = false) const {
    if (c != 0 && c != cols - 1 && r != 0 && r != rows - 1) return 0;
    const double x0 = double(c) * k, x1 = std::min(double(c + 1) * k, double(width));
    const double y0 = double(r) * k, y1 = std::min(double(r + 1) * k, double(height));
    int n = 0;
    auto wall = [&](double ax, double ay, double bx, double by) {
      const glm::dvec3 v[4] = {{ax, ay, 0.0}, {bx, by, 0.0}, {bx, by, 1.0}, {ax, ay, 1.0}};
      sink(v);
      if (bothSides) {
        const glm::dvec3 w[4] = {v[3], v[2], v[1], v[0]};
        sink(w);
      }
      ++n;
    };
    if (c == 0) wall(x0, y0, x0, y1);
    if (c == cols - 1) wall(x1, y0, x1, y1);
    if (r == 0) wall(x0, y0, x1, y0);
    if (r == rows - 1) wall(x0, y1, x1, y1);
    return n;
  }

  /// Emits the mesh of block rows [r0, r1) as quads in the saved frame's
  /// window coordinates (x, y in pixels, z window): per hit block a
  /// rectangle at its depth; between neighbours of different depth, at
  /// least one a hit, a wall joining the two depths; on the viewport's
  /// border a wall over the whole depth range (both windings). Every
  /// quad but the border walls is wound so that its normal (right-handed,
  /// in these coordinates) points away from the space the saved frame saw
  /// empty: seen from that side, its front, it turns counter-clockwise on
  /// a screen whose map from these coordinates keeps orientation
  /// (PolyPass::drawMesh culls the others). Returns the quad count (each
  /// border wall once).
  template <class Sink>
  int emit(int r0, int r1, Sink& sink) const {
    int quads = 0;
    // The normal of wall(a, b, za, zb) points to the right of the
    // direction a -> b (x right, y up) when za < zb, else to the left.
    // The saved frame saw empty the side of the farther depth, so with za
    // the block's own depth, a wall to its right runs down and one above
    // it runs right.
    auto wall = [&](double x0, double y0, double x1, double y1, double za,
                    double zb) {
      if (za == zb) return;
      const glm::dvec3 v[4] = {{x0, y0, za}, {x1, y1, za}, {x1, y1, zb},
                               {x0, y0, zb}};
      sink(v);
      ++quads;
    };
    for (int r = r0; r < r1; ++r) {
      const double y0 = double(r) * k, y1 = std::min(double(r + 1) * k, double(height));
      for (int c = 0; c < cols; ++c) {
        const size_t b = size_t(r) * cols + c;
        const double x0 = double(c) * k, x1 = std::min(double(c + 1) * k, double(width));
        const bool hit = kind[b] == kHit;
        if (hit) {
          const double zb = z[b];
          const glm::dvec3 v[4] = {{x0, y0, zb}, {x1, y0, zb}, {x1, y1, zb},
                                   {x0, y1, zb}};
          sink(v);
          ++quads;
        }
        if (kind[b] != kNoBox) quads += emitBorder(r, c, sink, true);
        if (c + 1 < cols && (hit || kind[b + 1] == kHit))
          wall(x1, y1, x1, y0, wallDepth(b), wallDepth(b + 1));
        if (r + 1 < rows && (hit || kind[b + cols] == kHit))
          wall(x0, y1, x1, y1, wallDepth(b), wallDepth(b + cols));
      }
    }
    return quads;
  }
};

/// Which faces of the box [0, n-1]^3 face the camera of indexToClip
/// (bit 2a for the face at 0 on axis a, 2a+1 for the one at n_a - 1).
unsigned frontFaces(const glm::dmat4& indexToClip, const int dims[3]);

/// Whether the whole box projects, beyond the near plane, inside the
/// rectangle of the pixel centres of a width x height viewport: only there
/// did the saved frame's rays sample it (a box reaching into the half
/// pixel outside the centres was partly never sampled).
bool boxInsideView(const glm::dmat4& indexToClip, const int dims[3], int width,
                   int height);

/// Draws the box faces in `faces` (bits as frontFaces) into cover, cleared
/// to 2 here: covered pixels get their window z (<= 1).
void drawBoxFaces(const glm::dmat4& indexToClip, const int dims[3],
                  unsigned faces, float* cover, int width, int height);

/// The band's width in saved pixels: seen() reads the four pixel centres
/// around a point's projection, all within sqrt(2) of it.
constexpr double kSilhouetteBand = 1.5;

/// A saved silhouette edge in saved window pixels: from (x, y) along the
/// unit (ux, uy) for len, the unit (nx, ny) pointing into the box's
/// projection.
struct SilhouetteEdge {
  float x, y, ux, uy, nx, ny, len;
};

/// The saved view's silhouette of the box (docs/bsurf.md, "The saved
/// silhouette's band and wedges"): per silhouette edge (one between a face
/// the saved frame saw from the front and one it did not) the strip of the
/// saved window within kSilhouetteBand of its projection, and the inner
/// side of its wedge: the plane of the saved rays through the strip's
/// inner line (reaching a band past each end, so that neighbouring edges'
/// sides meet), cut to the box. Between the last saved pixel centre that
/// met the box and the silhouette no saved ray sampled, yet the mesh
/// counts that space as seen (its blocks' fronts lie behind it).
struct Silhouette {
  glm::dvec4 strips[12][4];  // saved window pixels as (x, y, 0, 1)
  glm::dvec4 inner[12][12];  // index space
  int innerCount[12] = {};
  SilhouetteEdge edges[12];
  int count = 0;
  bool ok = false;  // false: a corner behind the saved eye, an edge end-on
};

/// The silhouette of the box (dims) in the saved view prev (fitted,
/// prevWidth x prevHeight). An edge whose wedge lies outside the box
/// [activeLo, activeHi] (index space; both null: no such box), outside
/// which the field reaches no isovalue, is left out: no crossing lies in it.
Silhouette savedSilhouette(const glm::dmat4& prev, int prevWidth, int prevHeight,
                           const int dims[3], const double* activeLo,
                           const double* activeHi);

/// Draws into cover (window z of m, nearest kept; not cleared) the band
/// of each face in `faces` (bits as frontFaces) that lies within
/// kSilhouetteBand saved pixels of an edge of sil (the silhouette in the
/// saved view prev, prevWidth x prevHeight), which SurfaceStart::seen()
/// says is not seen even on a face the saved frame saw from the front.
/// The band is the saved window's strip beside the edge, cut to each
/// face's projection and mapped back onto the face. Without a silhouette
/// to tell (!sil.ok) every face in `faces` is drawn whole.
void drawSilhouetteBands(const Silhouette& sil, const glm::dmat4& prev, int prevWidth,
                         int prevHeight, const glm::dmat4& m, const int dims[3],
                         unsigned faces, float* cover, int width, int height);

/// Draws into nearZ (window z of m, nearest kept) the inner side of each
/// wedge of sil, so that a ray that reaches a wedge from inside the box
/// searches from there; one that enters it through a face does so from
/// its entry (drawSilhouetteBands, the exposed faces and seen()). Returns
/// the polygons drawn, or -1 if !sil.ok.
int drawSilhouetteWedges(const Silhouette& sil, const glm::dmat4& m, float* nearZ,
                         int width, int height);

/// Narrows the rays of a frame to start at the bounding surface.
struct SurfaceStart {
  // The rasterized surface: nearest window z per pixel, the minimum over
  // `parts` buffers (one per raster thread); >= 1 where nothing was drawn.
  const float* parts[8] = {};
  int partCount = 0;
  int width = 0, height = 0;
  // Index-space homogeneous point at new window (x, y, z): base + x dx +
  // y dy + z dz (fitted projection).
  glm::dvec4 base, dx, dy, dz;
  // The saved frame, for the test of where a ray enters.
  glm::mat4 prevIndexToClipF{1.0f};
  const float* prevZ = nullptr;
  const uint8_t* prevKind = nullptr;
  const float* prevHitNear = nullptr;  // BlockGrid::hitMin: dilated hits
  // The mesh's blocks (BlockGrid z, kind, k, cols): a seen point also lies
  // in front of its block's rectangle, on the side the mesh's fronts face.
  const float* blockZ = nullptr;
  const uint8_t* blockKind = nullptr;
  int blockK = 1, blockCols = 0;
  // With clipping, the saved entry levels (levelCode): a ray whose entry
  // level differs from that of a saved pixel around it entered on the other
  // side of a surface cut by the clip, so that pixel's ray says nothing for
  // it.
  const uint16_t* prevLevel = nullptr;
  const float* prevHoleZ = nullptr;  // SavedFrame::holeZ, with prevLevel
  double margin = 0.0;
  // fitDepthToBox raised the near plane: rays may enter the box before it.
  bool nearRaised = false;
  // When set, a pixel the surface does not cover and whose entry cannot
  // lie on a face the saved frame saw from behind (entryMayBeUnseen >= 2)
  // is ruled out without setting up its ray: entries on faces the saved
  // frame saw from the front are seen (docs/bsurf.md). Set only when
  // every ray moves away from the saved eye (allRaysMoveAway): a ray that
  // got behind the mesh before its entry then crossed a drawn front.
  const float* entryMayBeUnseen = nullptr;
  // Face cells near a contour of the frame's surfaces on the box: rays
  // entering there search from their entry (entryMayBeUnseen covers them).
  const BoxContour* contour = nullptr;
  // The saved silhouette's edges (Silhouette::edges). A point projecting
  // within kSilhouetteBand of one lies in its wedge, past the inner side
  // drawn into the mesh, where a ray can drift into the strip no saved
  // ray sampled without meeting anything drawn: seen() says not seen.
  const SilhouetteEdge* silhouette = nullptr;
  int silhouetteCount = 0;

  /// Whether pixel i's ray enters through a face the saved frame saw from
  /// the front, off the marked contour cells: its entry is seen.
  bool entryOnSeenFace(size_t i) const noexcept {
    return entryMayBeUnseen && !(entryMayBeUnseen[i] < 2.0f);
  }
  /// Whether pixel i is ruled out before its ray is set up.
  bool quickRuledOut(size_t i) const noexcept {
    return entryOnSeenFace(i) && !(nearest(i) < 1.0f);
  }

  /// Whether the point p (index space, on the box) lies in space the saved
  /// frame saw empty: not within kSilhouetteBand of a saved silhouette
  /// edge (silhouette), in front of the saved depth (and dilated hit) of all
  /// four pixel centres around its projection, none of them outside the
  /// box, in front of the depth of the mesh block it projects into (if
  /// blockZ), and (with prevLevel, for level >= 0) each of them entered at
  /// `level` (for a saved ray a clip box kept outside cut in two, the
  /// level of the part nearer p's depth: in front of the hole's middle the
  /// first, behind it the second).
  bool seen(const glm::dvec3& p, int level = -1) const noexcept;

  /// Whether the saved frame's window z grows along the whole ray (where
  /// the saved w > 0): the ray moves away from the saved eye.
  bool movesAway(const Ray& ray) const noexcept;
  /// movesAway for every pixel's ray of a width x height frame under
  /// indexToClip (the new camera, fitted): all the rays meet at the
  /// camera's centre, so the sign movesAway tests is affine across the
  /// viewport and the four corner pixels' rays decide it.
  bool allRaysMoveAway(const glm::dmat4& indexToClip, int width, int height) const noexcept;

  /// Where the search of window pixel (x, y) may start along its ray: t,
  /// or -inf (from its entry at ray.tEnter, which the saved frame did not
  /// see). False if the ray is ruled out (its entry was seen and no
  /// surface lies along it). entryLevel: the ray's level at its entry, or
  /// -1 (not known: the entry-level rule does not apply).
  bool startT(int x, int y, const Ray& ray, double& t, int entryLevel = -1) const noexcept;

  /// The nearest z over the parts at pixel i.
  float nearest(size_t i) const noexcept {
    float z = parts[0][i];
    for (int p = 1; p < partCount; ++p) z = std::min(z, parts[p][i]);
    return z;
  }
  /// A window z read back is within this of the face's own depth: 24-bit
  /// buffers round to 2^-24, and OpenGL (llvmpipe) transforms in float, so
  /// its depths stray up to 4e-6 from the CPU rasterizer's (docs/bsurf.md).
  /// Near the eye a unit of z is a sizeable part of a voxel, so the t a
  /// buffer bounds a search with moves out by this (tBefore, tAfter).
  static constexpr double kDepthSlack = 1e-5;

  /// The t along ray (through the centre of pixel (x, y)) at window z;
  /// +inf where z lies past the projection's infinity (h.w <= 0: a
  /// fitted far plane may).
  double tAt(int x, int y, double z, const Ray& ray) const noexcept {
    const glm::dvec4 h = base + (x + 0.5) * dx + (y + 0.5) * dy + z * dz;
    if (!(h.w > 0.0)) return HUGE_VAL;
    const glm::dvec3 p = glm::dvec3(h) / h.w;
    return (p.x - ray.o[0]) * ray.d[0] + (p.y - ray.o[1]) * ray.d[1] +
           (p.z - ray.o[2]) * ray.d[2];
  }
  /// The t where the ray through pixel (x, y) crosses the near plane:
  /// nothing nearer was drawn.
  double tNearPlane(int x, int y, const Ray& ray) const noexcept { return tAt(x, y, 0.0, ray); }
  /// Whether the ray enters the box before the near plane (beyond
  /// rounding: a camera inside the box has its rays enter on it).
  bool entersNearerThanDrawn(int x, int y, const Ray& ray) const noexcept {
    return nearRaised &&
           ray.tEnter < tNearPlane(x, y, ray) - 1e-9 * (1.0 + std::fabs(ray.tExit));
  }
  /// The t at or before the face window z was read from (a start).
  double tBefore(int x, int y, double z, const Ray& ray) const noexcept {
    return tAt(x, y, std::max(0.0, z - kDepthSlack), ray);
  }
  /// The t at or after the face window z was read from (an end).
  double tAfter(int x, int y, double z, const Ray& ray) const noexcept {
    return tAt(x, y, std::min(1.0, z + kDepthSlack), ray);
  }
};

}  // namespace isc
