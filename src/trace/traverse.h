/// \file traverse.h
/// \brief Per-ray traversal: brute-force stepping and hierarchical LF
/// min-max skipping, for the sampled intersection modes (float, fixed
/// step lattice) and the exact mode (double, cell by cell).
///
/// Brute force and min-max skipping visit the same sample lattice
/// t_k = tEnter + k*step (and the same cells in exact mode): skipping only
/// removes samples from segments whose node range excludes the isovalue, so
/// both find the same first crossing (tests/analytic checks this).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <new>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__SSE__)
#include <xmmintrin.h>
#endif

#include "accel/minmax_map.h"
#include "isocast.h"
#include "trace/cell_root.h"
#include "trace/ray.h"
#include "volume/volume.h"

namespace isc {

/// Four-lane float/int vectors (GCC/Clang vector extensions: SSE on x86,
/// NEON on ARM, scalar code elsewhere); lane 3 is padding.
using v4f = float __attribute__((vector_size(16)));
using v4i = int32_t __attribute__((vector_size(16)));

/// Lane-wise min and max (one instruction each with SSE; the generic
/// versions pick b when a is NaN, as minps/maxps do).
inline v4f vmin(v4f a, v4f b) noexcept {
#if defined(__SSE__)
  return v4f(_mm_min_ps(__m128(a), __m128(b)));
#else
  return a < b ? a : b;
#endif
}
inline v4f vmax(v4f a, v4f b) noexcept {
#if defined(__SSE__)
  return v4f(_mm_max_ps(__m128(a), __m128(b)));
#else
  return a > b ? a : b;
#endif
}
/// min(v[0], v[1], v[2], v[3]).
inline float hmin(v4f v) noexcept {
#if defined(__SSE__)
  __m128 m = _mm_min_ps(__m128(v), _mm_movehl_ps(__m128(v), __m128(v)));
  m = _mm_min_ss(m, _mm_shuffle_ps(m, m, 1));
  return _mm_cvtss_f32(m);
#else
  return std::min(std::min(v[0], v[1]), std::min(v[2], v[3]));
#endif
}

struct TraceCounters {
  uint64_t samples = 0;
  uint64_t cells = 0;
  uint64_t skipped = 0;
  uint64_t descended = 0;
};

/// One min-max level as a traversal sees it. Its size is kept a power of
/// two (128 bytes, padded) so that a test finds L.level[l] by a shift: at
/// 112 bytes min-max frames took 1.5 to 3% more instructions (alignas(64)
/// instead of the pad costs 1%: the stack frames are realigned).
template <class T>
struct LevelView {
  const MinMaxRange<T>* nodes;  // not uint8
  // uint8: the level's bytes, packed or (lo, hi) pairs, and how to decode
  // the two bytes w at a node: lo = w & loMask, hi = (w << 4 >> hiShift) | hiOr.
  const uint8_t* bytes;
  uint8_t loMask, hiOr;
  int32_t hiShift;
  float invSize;       // 1 / m_L
  v4f lastF;           // last node index per axis (count - 1), lane 3 zero
  v4i syz;             // node strides sy in lane 0, sz in lane 2: < 2^30, as m >= 2
  int32_t byteShift;   // uint8: a node's bytes start at its index << this
  int32_t q;           // test step in lattice steps (sampled modes)
  double s;            // test step in voxels
  float pad_[5];       // unused: see above
  float halfQ;         // q / 2: a segment's midpoint from its start
  float size;          // m_L
  float apron;         // a_L
  float span;          // m_L + 2 a_L, the widened box's side
};

static_assert((sizeof(LevelView<uint8_t>) & (sizeof(LevelView<uint8_t>) - 1)) == 0);

template <class T>
struct LevelStack {
  int count = 0;
  int top = 0;  // where a whole ray starts (chooseTopLevel), <= count
  int climbTop = 0;  // the highest level a ray climbs to (chooseTopLevel), <= count
  LevelView<T> level[kMaxMinMaxLevels];
};

/// The traversal's view of a built map for sampling step `step`: per level
/// the node array, grid bounds and the conservative test step
/// s <= 2*apron - 1/32 (docs/minmax.md), a whole number of lattice steps so
/// that skipping keeps brute force's sample positions.
template <class T>
LevelStack<T> makeLevelStack(const MinMaxMap& map, float step) noexcept {
  const auto& typed = static_cast<const MinMaxMapT<T>&>(map);
  LevelStack<T> out;
  out.count = map.levelCount();
  out.top = out.climbTop = out.count;
  for (int l = 0; l < out.count; ++l) {
    const MinMaxLevel& lv = map.level(l);
    LevelView<T>& v = out.level[l];
    v.nodes = typed.nodes(l);
    v.invSize = 1.0f / float(lv.size);
    for (int a = 0; a < 3; ++a) v.lastF[a] = float(lv.count[a] - 1);
    v.lastF[3] = 0.0f;
    v.byteShift = 0;
    v.syz = v4i{int32_t(lv.strideY), 0, int32_t(lv.strideZ), 0};
    v.bytes = nullptr;
    v.loMask = 0xFF;
    v.hiOr = 0;
    v.hiShift = 12;
    if constexpr (std::is_same_v<T, uint8_t>) {
      if (const uint8_t* packed = l == 0 ? typed.packedFinest() : nullptr) {
        v.bytes = packed;
        v.loMask = kPackedLoMask;  // unpackRange, branch-free in nodeAt
        v.hiOr = kPackedHiOr;
        v.hiShift = 0;
      } else {
        v.bytes = reinterpret_cast<const uint8_t*>(v.nodes);
        v.byteShift = 1;
      }
    }
    const double maxStep = 2.0 * lv.apron - 1.0 / 32.0;
    v.q = int32_t(std::max(1.0, std::floor(maxStep / step)));
    v.s = double(v.q) * step;
    v.halfQ = 0.5f * float(v.q);
    v.size = float(lv.size);
    v.apron = float(lv.apron);
    v.span = float(lv.size + 2 * lv.apron);
  }
  return out;
}

/// Most isovalues a frame traces (ISC_MAX_ISOSURFACES).
constexpr int kMaxIsovalues = 16;

/// What every ray of a frame shares.
struct TraceParams {
  int count = 0;                 // isovalues, ascending and distinct
  float iso[kMaxIsovalues];      // stored units
  // The same in double, as the user's values convert (exact mode compares
  // with these: rounding to float could move an isovalue onto a plateau
  // of stored values, or off it).
  double isoExact[kMaxIsovalues];
  float isoLo[kMaxIsovalues];    // skip a node only if its range lies
  float isoHi[kMaxIsovalues];    //   outside every [isoLo, isoHi]
  int32_t isoLoInt[kMaxIsovalues];  // the same for integer voxels:
  int32_t isoHiInt[kMaxIsovalues];  //   hi < isoLoInt or lo > isoHiInt
  float step;       // sampling step, voxels
  int secantSteps;
  isc_intersect mode;

  /// Sets n ascending, distinct isovalues (stored units), each widened by
  /// tol for the node test (float voxels: lerps may round an ulp past
  /// their corners). exact: the same in double (null: values), each
  /// within float rounding of its value, so the node test's tolerance
  /// holds it too.
  void setIsovalues(const float* values, int n, float tol,
                    const double* exact = nullptr) noexcept {
    count = n;
    const double lim = 2147483647.0;
    for (int j = 0; j < n; ++j) {
      iso[j] = values[j];
      isoExact[j] = exact ? exact[j] : double(values[j]);
      isoLo[j] = values[j] - tol;
      isoHi[j] = values[j] + tol;
      // Integer voxels: hi < iso <=> hi < ceil(iso); lo > iso <=> lo > floor(iso).
      isoLoInt[j] = int32_t(std::max(-lim, std::min(lim, std::ceil(double(isoLo[j])))));
      isoHiInt[j] = int32_t(std::max(-lim, std::min(lim, std::floor(double(isoHi[j])))));
    }
  }

  /// The ray's level at value v: how many isovalues v reaches (the
  /// paper's ray levels; NaN reaches none, as v >= iso is false).
  int levelOf(float v) const noexcept {
    int l = v >= iso[0] ? 1 : 0;
    if (l && count > 1)
      while (l < count && v >= iso[l]) ++l;
    return l;
  }
  /// levelOf in exact mode's arithmetic.
  int levelOfExact(double v) const noexcept {
    int l = 0;
    while (l < count && v >= isoExact[l]) ++l;
    return l;
  }
  /// The same with the count known at compile time when K is 1 or 2 (the
  /// hot loops are instantiated for 1, 2 and any count, so that one or two
  /// surfaces pay no loop); K = 0: any count.
  template <int K>
  int levelOf(float v) const noexcept {
    if constexpr (K == 1) return v >= iso[0] ? 1 : 0;
    else if constexpr (K == 2) return int(v >= iso[0]) + int(v >= iso[1]);
    else return levelOf(v);
  }
};

/// p clamped to [0, hi] per lane: its cell (clamped to cellMax, the last
/// cell) and the fraction within it. Every sampler locates points so.
inline void locateCell(v4f p, v4f hi, v4f cellMax, v4i& c, v4f& f) noexcept {
  p = vmin(vmax(p, v4f{}), hi);
  c = __builtin_convertvector(vmin(p, cellMax), v4i);
  f = p - __builtin_convertvector(c, v4f);
}

/// locateCell at p - e, p and p + e (e = 1 on each axis) into c[0..2] and
/// f[0..2]: per axis, the cells the six samples of central differences
/// need (a point shifted along one axis shares p's on the other two).
inline void locateShifts(float x, float y, float z, v4f hi, v4f cellMax, v4i c[3],
                         v4f f[3]) noexcept {
  const v4f p = {x, y, z, 0.0f}, e = {1.0f, 1.0f, 1.0f, 0.0f};
  locateCell(p - e, hi, cellMax, c[0], f[0]);
  locateCell(p, hi, cellMax, c[1], f[1]);
  locateCell(p + e, hi, cellMax, c[2], f[2]);
}

/// The trilinear interpolation every sampler performs, operation for
/// operation (so that all give the same floats): corners lo = (c000, c010,
/// c001, c011) and hi = the same +x; x first, then y, then z.
inline float lerp3(v4f lo, v4f hi, float fx, float fy, float fz) noexcept {
  const v4f x = lo + fx * (hi - lo);  // x00, x10, x01, x11
  const v4f xa = __builtin_shufflevector(x, x, 0, 2, 0, 2);  // x00, x01
  const v4f xb = __builtin_shufflevector(x, x, 1, 3, 1, 3);  // x10, x11
  const v4f y = xa + fy * (xb - xa);                         // y0, y1
  return y[0] + fz * (y[1] - y[0]);
}

/// The min-max level (1..count) a search of `ray` starts at: a search
/// narrowed to start at a bounding surface expects a crossing soon, so it
/// starts at the finest level and climbs where that skips, instead of
/// descending from the top through nodes that hold the surface; a whole ray
/// starts at L.top. Any start finds the same crossings.
template <class T>
inline int searchStartLevel(const LevelStack<T>& L, const Ray& ray) noexcept {
  return ray.nearSurface && L.count > 0 ? 1 : L.top;
}

/// Trilinear sampling in float with the position clamped to the domain.
template <class T>
struct Sampler {
  VoxelGrid<T> g;
  int cellMax[3];   // max(n - 2, 0)
  int64_t next[3];  // byte offset to the next voxel (0 on a flat axis)
  v4f hiV;          // n - 1 per axis, lane 3 zero
  v4f cellMaxF;     // cellMax, lane 3 zero

  explicit Sampler(const Volume& v) : g(v.grid<T>()) {
    for (int a = 0; a < 3; ++a) {
      cellMax[a] = std::max(v.dim(a) - 2, 0);
      next[a] = v.dim(a) > 1 ? v.stride(a) : 0;
      hiV[a] = float(v.dim(a) - 1);
      cellMaxF[a] = float(cellMax[a]);
    }
    hiV[3] = 0.0f;
    cellMaxF[3] = 0.0f;
  }

  float operator()(float x, float y, float z) const noexcept {
    const v4f p = {x, y, z, 0.0f};
    return at(p);
  }

  /// The field at p (lanes x, y, z), clamped to the domain.
  float at(v4f p) const noexcept {
    v4i c;
    v4f f;
    locateCell(p, hiV, cellMaxF, c, f);
    return interpolate(g.base + (c[0] * g.sx + c[1] * g.sy + c[2] * g.sz), f[0], f[1], f[2]);
  }

  /// at(p + e_a) - at(p - e_a) for each axis a (lanes x, y, z; lane 3
  /// zero), the same floats as six at() calls: a shifted point shares the
  /// clamped cell and fraction of p on the two other axes, so each axis is
  /// located three times instead of six samples locating all three.
  v4f centralDifferences(float x, float y, float z) const noexcept {
    v4i c[3];
    v4f f[3];  // [0] at p - e, [1] at p, [2] at p + e (per lane)
    locateShifts(x, y, z, hiV, cellMaxF, c, f);
    int64_t off[3][3];  // [shift][axis]
    const int64_t stride[3] = {g.sx, g.sy, g.sz};
    for (int s = 0; s < 3; ++s)
      for (int a = 0; a < 3; ++a) off[s][a] = c[s][a] * stride[a];
    const unsigned char* b = g.base;
    const float dx = interpolate(b + (off[2][0] + off[1][1] + off[1][2]), f[2][0], f[1][1], f[1][2]) -
                     interpolate(b + (off[0][0] + off[1][1] + off[1][2]), f[0][0], f[1][1], f[1][2]);
    const float dy = interpolate(b + (off[1][0] + off[2][1] + off[1][2]), f[1][0], f[2][1], f[1][2]) -
                     interpolate(b + (off[1][0] + off[0][1] + off[1][2]), f[1][0], f[0][1], f[1][2]);
    const float dz = interpolate(b + (off[1][0] + off[1][1] + off[2][2]), f[1][0], f[1][1], f[2][2]) -
                     interpolate(b + (off[1][0] + off[1][1] + off[0][2]), f[1][0], f[1][1], f[0][2]);
    return v4f{dx, dy, dz, 0.0f};
  }

 private:
  static T load(const unsigned char* p) noexcept {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return v;
  }

  /// The trilinear interpolant of the cell whose low corner is at b.
  float interpolate(const unsigned char* b, float fx, float fy, float fz) const noexcept {
    const int64_t ox = next[0], oy = next[1], oz = next[2];
    // Corners in lanes (c000, c010, c001, c011) and the same +x.
    v4f lo, hi;
    if constexpr (std::is_integral_v<T>) {
      const v4i l = {load(b), load(b + oy), load(b + oz), load(b + oy + oz)};
      const v4i h = {load(b + ox), load(b + ox + oy), load(b + ox + oz),
                     load(b + ox + oy + oz)};
      lo = __builtin_convertvector(l, v4f);
      hi = __builtin_convertvector(h, v4f);
    } else {
      lo = v4f{load(b), load(b + oy), load(b + oz), load(b + oy + oz)};
      hi = v4f{load(b + ox), load(b + ox + oy), load(b + ox + oz),
               load(b + ox + oy + oz)};
    }
    return lerp3(lo, hi, fx, fy, fz);
  }
};

/// What a ray needs to probe nodes and leave their widened boxes.
struct RayLanes {
  v4f o, d;
  v4f inv;  // 1/d, huge where d == 0 (and in lane 3)
  v4f up;   // 1 where the ray leaves a box through its upper face

  RayLanes(const float o3[3], const float d3[3]) noexcept {
    o = v4f{o3[0], o3[1], o3[2], 0.0f};
    d = v4f{d3[0], d3[1], d3[2], 0.0f};
    const v4f one = {1.0f, 1.0f, 1.0f, 1.0f}, huge = one * 1e30f;
    const v4f zero = {};
    inv = one / (d == zero ? one : d);
    // A zero component (and lane 3) gets a positive huge distance, so it
    // never wins the minimum in exitDistance().
    inv = d == zero ? huge : inv;
    up = d >= zero ? one : zero;
  }
};

/// The range of node i (x + y * sy + z * sz) of lv.
template <class T>
inline MinMaxRange<T> nodeRange(const LevelView<T>& lv, int64_t i) noexcept {
  if constexpr (std::is_same_v<T, uint8_t>) {
    // One decode for both layouts, without a branch on the level.
    const uint8_t* b = lv.bytes + (i << lv.byteShift);
    const uint32_t w = uint32_t(b[0]) | uint32_t(b[1]) << 8;
    return {uint8_t(w & lv.loMask), uint8_t(uint8_t((w << 4) >> lv.hiShift) | lv.hiOr)};
  } else {
    return lv.nodes[i];
  }
}

/// x + y * sy + z * sz for node n = (x, y, z) >= 0 of lv. With SSE2 the two
/// products are one unsigned 32 x 32 -> 64 bit multiply (pmuludq) in the
/// vector unit, instead of extracting each lane for a scalar multiply.
template <class T>
inline int64_t nodeIndex(const LevelView<T>& lv, v4i n) noexcept {
#if defined(__SSE2__) && defined(__x86_64__)  // _mm_cvtsi128_si64 is 64-bit only
  const __m128i yz = _mm_shuffle_epi32(__m128i(n), _MM_SHUFFLE(3, 2, 3, 1));  // y, -, z, -
  const __m128i prod = _mm_mul_epu32(yz, __m128i(lv.syz));
  const __m128i sum = _mm_add_epi64(prod, _mm_unpackhi_epi64(prod, prod));
  return int64_t(_mm_cvtsi128_si64(sum)) + n[0];
#else
  return n[0] + int64_t(n[1]) * lv.syz[0] + int64_t(n[2]) * lv.syz[2];
#endif
}

/// The node of `lv` holding point p (clamped to the grid: truncation sends
/// points a hair outside the domain to node 0, and a segment's midpoint
/// past the far side to the last node), and its index.
template <class T>
inline MinMaxRange<T> nodeAt(const LevelView<T>& lv, v4f p, v4i& n) noexcept {
  const v4f q = vmin(vmax(p * lv.invSize, v4f{}), lv.lastF);
  n = __builtin_convertvector(q, v4i);
  return nodeRange(lv, nodeIndex(lv, n));
}

/// Distance along the ray from p (inside node n's core box) to where it
/// leaves the node's widened box, in the units of inv = the per-axis
/// inverse speeds (huge where the ray does not move; 1/d for t, 1/(step d)
/// for lattice steps). Once the node's range excluded the isovalue the
/// whole widened box holds no crossing, so a ray may jump that far, not just
/// one test step.
template <class T>
inline float exitDistance(const LevelView<T>& lv, v4f up, v4f inv, v4f p, v4i n) noexcept {
  const v4f face = __builtin_convertvector(n, v4f) * lv.size - lv.apron + up * lv.span;
  return hmin((face - p) * inv);
}

/// The same in t.
template <class T>
inline float exitDistance(const LevelView<T>& lv, const RayLanes& r, v4f p,
                          v4i n) noexcept {
  return exitDistance(lv, r.up, r.inv, p, n);
}

/// Whether a node's range holds none of the isovalues (so no sample or
/// cell inside it changes the ray's level). The isovalues are sorted: only
/// the first one not below the range can lie in it.
template <class T, int K = 0>
inline bool excludes(const MinMaxRange<T>& r, const TraceParams& p) noexcept {
  if constexpr (std::is_integral_v<T>) {
    const int32_t lo = int32_t(r.lo), hi = int32_t(r.hi);
    if constexpr (K == 1) return hi < p.isoLoInt[0] || lo > p.isoHiInt[0];
    if constexpr (K == 2)
      return (hi < p.isoLoInt[0] || lo > p.isoHiInt[0]) &
             (hi < p.isoLoInt[1] || lo > p.isoHiInt[1]);
    for (int j = 0; j < p.count; ++j)
      if (!(lo > p.isoHiInt[j])) return hi < p.isoLoInt[j];
  } else {
    if constexpr (K == 1) return r.hi < p.isoLo[0] || r.lo > p.isoHi[0];
    if constexpr (K == 2)
      return (r.hi < p.isoLo[0] || r.lo > p.isoHi[0]) & (r.hi < p.isoLo[1] || r.lo > p.isoHi[1]);
    for (int j = 0; j < p.count; ++j)
      if (!(r.lo > p.isoHi[j])) return r.hi < p.isoLo[j];
  }
  return true;
}

/// Sets L.top for the isovalues of p: below the coarsest levels where
/// fewer than a quarter of the nodes exclude them, since a whole ray's
/// first test there nearly always fails and only costs a descent (skin of
/// vhm_hip_ct8: no 128^3 node and 18% of the 64^3 ones exclude iso 40).
/// L.climbTop drops only the levels none of whose nodes exclude them: a
/// climb to 64^3 still pays for skin, one to 128^3 never does.
/// Looks at the top two levels only, at most about 4096 nodes of each (a
/// regular subset of a larger level), so the scan stays a few microseconds.
template <class T>
void chooseTopLevel(LevelStack<T>& L, const TraceParams& p) noexcept {
  L.top = L.climbTop = L.count;
  while (L.top > std::max(1, L.count - 2)) {
    const LevelView<T>& lv = L.level[L.top - 1];
    const int nx = int(lv.lastF[0]) + 1, ny = int(lv.lastF[1]) + 1, nz = int(lv.lastF[2]) + 1;
    const int stride =
        std::max(1, int(std::cbrt(double(nx) * ny * nz / 4096.0)));
    int64_t excluding = 0, tested = 0;
    for (int z = 0; z < nz; z += stride)
      for (int y = 0; y < ny; y += stride)
        for (int x = 0; x < nx; x += stride) {
          excluding += excludes<T>(nodeRange(lv, nodeIndex(lv, v4i{x, y, z, 0})), p) ? 1 : 0;
          ++tested;
        }
    if (4 * excluding >= tested) break;
    // A level none of whose (examined) nodes excludes them is not climbed
    // to either: every test there would fail.
    if (excluding == 0 && L.climbTop == L.top) --L.climbTop;
    --L.top;
  }
}

/// Index-space bounds [lo, hi] (per axis) outside which the field holds
/// none of the isovalues of p: the union of the core boxes of the nodes of
/// one level whose range holds one, widened by a voxel so that a point
/// computed a rounding error inside still lies outside the true union.
/// Every point outside lies in the core box of a node whose range excludes
/// the isovalues, so the field along a ray's part before (or after) the
/// box never reaches an isovalue: its lattice samples there are all on one
/// side, and a search may start at the box's entry and stop at its exit
/// with the same crossings (docs/minmax.md). The level scanned is the
/// finest with at most kActiveScanNodes nodes (a coarser one cuts too
/// little: at 4096 nodes, 32^3 cells on the hip CT, skin gained nothing),
/// in kActiveChunks slabs of z that split(n, f) hands out as f(begin, end)
/// (ThreadPool::runSplit, or serially). False if no node holds an
/// isovalue (no crossing anywhere).
constexpr int64_t kActiveScanNodes = int64_t(1) << 15;
constexpr int kActiveChunks = 16;

template <class T, class Split>
bool activeBounds(const LevelStack<T>& L, const TraceParams& p, double lo[3], double hi[3],
                  Split&& split) noexcept {
  if (L.count == 0) {  // no map: nothing to bound
    for (int a = 0; a < 3; ++a) {
      lo[a] = -HUGE_VAL;
      hi[a] = HUGE_VAL;
    }
    return true;
  }
  auto nodes = [&](int i) {
    const LevelView<T>& lv = L.level[i];
    return (int64_t(lv.lastF[0]) + 1) * (int64_t(lv.lastF[1]) + 1) * (int64_t(lv.lastF[2]) + 1);
  };
  int l = 0;
  while (l + 1 < L.count && nodes(l) > kActiveScanNodes) ++l;
  const LevelView<T>& lv = L.level[l];
  const int nx = int(lv.lastF[0]) + 1, ny = int(lv.lastF[1]) + 1, nz = int(lv.lastF[2]) + 1;
  int n0[kActiveChunks][3], n1[kActiveChunks][3];  // node bounds per chunk
  split(kActiveChunks, [&](int c0, int c1) {
    for (int c = c0; c < c1; ++c) {
      int* b0 = n0[c];
      int* b1 = n1[c];
      b0[0] = nx, b0[1] = ny, b0[2] = nz;
      b1[0] = b1[1] = b1[2] = -1;
      for (int z = int(int64_t(nz) * c / kActiveChunks);
           z < int(int64_t(nz) * (c + 1) / kActiveChunks); ++z)
        for (int y = 0; y < ny; ++y)
          for (int x = 0; x < nx; ++x) {
            if (excludes<T>(nodeRange(lv, nodeIndex(lv, v4i{x, y, z, 0})), p)) continue;
            const int n[3] = {x, y, z};
            for (int a = 0; a < 3; ++a) {
              b0[a] = std::min(b0[a], n[a]);
              b1[a] = std::max(b1[a], n[a]);
            }
          }
    }
  });
  for (int c = 1; c < kActiveChunks; ++c)
    for (int a = 0; a < 3; ++a) {
      n0[0][a] = std::min(n0[0][a], n0[c][a]);
      n1[0][a] = std::max(n1[0][a], n1[c][a]);
    }
  if (n1[0][0] < 0) return false;
  for (int a = 0; a < 3; ++a) {
    lo[a] = double(n0[0][a]) * lv.size - 1.0;
    hi[a] = double(n1[0][a] + 1) * lv.size + 1.0;
  }
  return true;
}

/// The level of every value of a node that excludes() accepted.
template <class T>
inline int rangeLevel(const MinMaxRange<T>& r, const TraceParams& p) noexcept {
  int l = 0;
  while (l < p.count && float(r.lo) > p.isoHi[l]) ++l;
  return l;
}

/// Locates the crossing of iso inside [tLo, tHi] (values vLo, vHi on
/// opposite sides of it) as the intersection mode asks.
template <class Smp>
double refineSampled(const Smp& S, const float o[3], const float d[3],
                     float tLo, float vLo, float tHi, float vHi, float iso,
                     const TraceParams& p, TraceCounters& c) noexcept {
  if (p.mode == ISC_INTERSECT_SAMPLE) return tHi;
  const bool inLo = vLo >= iso;
  int steps = p.mode == ISC_INTERSECT_SECANT ? p.secantSteps : 0;
  for (;;) {
    float t = tLo + (iso - vLo) / (vHi - vLo) * (tHi - tLo);
    if (!(t >= tLo && t <= tHi)) t = tHi;  // NaN voxels: keep the sample
    if (steps-- <= 0) return t;
    const float v = S(o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]);
    ++c.samples;
    if ((v >= iso) == inLo) {
      tLo = t;
      vLo = v;
    } else {
      tHi = t;
      vHi = v;
    }
  }
}

/// A change of the ray's level between two lattice samples (the sampled
/// modes) or at one point (exact mode: tLo == tHi == the root).
struct Crossing {
  float tLo, vLo, tHi, vHi;  // sampled: the bracketing samples
  double t;                  // exact: the root
  int from, to;              // levels before and after
};

/// One ray's lattice in the sampled modes: t_k = tEnter + k step for
/// k = 0..kMax, plus the exit itself when the lattice stops short of it.
/// The search covers k = kFirst..kLast: the lattice points bracketing
/// [tStart, tStop].
struct Lattice {
  float o[3], d[3];
  float t0, tExit, step, invStep;
  int32_t kMax, kLast, kFirst;

  Lattice(const Ray& ray, float s) noexcept {
    for (int a = 0; a < 3; ++a) {
      o[a] = float(ray.o[a]);
      d[a] = float(ray.d[a]);
    }
    t0 = float(ray.tEnter);
    tExit = float(ray.tExit);
    step = s;
    invStep = 1.0f / s;
    const float span = tExit - t0;
    kMax = span > 0.0f ? int32_t(span / step) : 0;
    kLast = kMax + ((span - float(kMax) * step) > 1e-4f ? 1 : 0);
    kFirst = 0;
    if (ray.tStart > ray.tEnter)
      kFirst = std::min(kLast, int32_t(float(ray.tStart - ray.tEnter) * invStep));
    if (ray.tStop < ray.tExit)
      kLast = std::max(kFirst, std::min(kLast, int32_t(std::ceil(
                                            float(ray.tStop - ray.tEnter) * invStep))));
  }
  float tAt(int32_t k) const noexcept {
    return k <= kMax ? t0 + float(k) * step : tExit;
  }
};

/// Hierarchical min-max skipping for one ray, one operation (a node test or
/// a level-0 run of samples) per step(), so that two rays can be advanced
/// in turn: their dependency chains then overlap in the CPU.
///
/// `level` 1..count tests nodes, 0 samples. A level whose test failed is
/// not tried again before the end of the failed segment (blocked), so a ray
/// does not bounce between two levels. `band` is the ray's level among the
/// isovalues (the paper's ray level), not a min-max level.
///
/// step() returns false at a crossing (hit, with `crossing` set) or at the
/// end of the ray; resume() continues past a crossing on the same lattice.
///
/// A search from a bounding surface (ray.nearSurface) checks its first
/// point against the ray's entry (lattice point 0): at another level, the
/// start fell inside a solid, past a crossing the saved frame never
/// sampled, so the search starts again from the entry (docs/bsurf.md, "A
/// start inside a solid").
template <class T, class Smp = Sampler<T>, int K = 0>
struct SkipRay {
  const Smp& S;
  const LevelStack<T>& L;
  const TraceParams& p;
  const Lattice lat;
  const RayLanes lanes;
  // The lattice in lattice steps for the node tests: point k at
  // kOrigin + k * kStep, leaving a box at the rate kInv = 1 / kStep per axis
  // (huge where the ray does not move), so a test neither forms t nor
  // converts a jump's t back to k.
  const v4f kOrigin, kStep, kInv;
  const float kSlack;  // 1/64 voxel of slack for rounding, in lattice steps
  const float kMaxF;
  int32_t blocked[kMaxMinMaxLevels + 1] = {};
  int level;
  int32_t k;
  float vPrev = 0.0f;
  bool haveValue = false;  // vPrev holds the value at lattice point k
  int band = -1;           // -1 unknown
  bool hit = false;
  // A start from a bounding surface: the first band (set once; band never
  // returns to -1) is checked against the entry's.
  const bool fromSurface;
  Crossing crossing{};
  int32_t kHit = 0;

  SkipRay(const Smp& s, const LevelStack<T>& l, const TraceParams& tp,
          const Ray& ray) noexcept
      : S(s), L(l), p(tp), lat(ray, tp.step), lanes(lat.o, lat.d),
        kOrigin(lanes.o + lat.t0 * lanes.d), kStep(lat.step * lanes.d),
        kInv(lanes.inv * lat.invStep), kSlack(lat.invStep / 64.0f), kMaxF(float(lat.kMax)),
        level(searchStartLevel(l, ray)), k(lat.kFirst),
        fromSurface(ray.nearSurface && lat.kFirst > 0) {}

  float valueAt(float t, TraceCounters& c) const noexcept {
    ++c.samples;
    return S.at(lanes.o + t * lanes.d);
  }

  /// Sets the search's first band b; true if it differs from the level at
  /// the entry, and the search then starts again there (restartIfInside).
  bool startBand(int b, TraceCounters& c) noexcept {
    band = b;
    return fromSurface && restartIfInside(c);
  }

  /// Whether the band differs from the entry's level, and if so restarts
  /// the search there at the top level. The entry's level comes from the
  /// finest node holding it where that node excludes the isovalues (no
  /// sample), else from a sample. Not inlined: once per ray, and inlined
  /// into the batch loop it cost skin 2% more instructions.
  __attribute__((noinline)) bool restartIfInside(TraceCounters& c) noexcept {
    v4i n;
    const MinMaxRange<T> range = nodeAt(L.level[0], kOrigin, n);
    const bool sampled = !excludes<T, K>(range, p);
    float v0 = 0.0f;
    if (sampled) v0 = valueAt(lat.tAt(0), c);
    const int entry = sampled ? p.levelOf<K>(v0) : rangeLevel(range, p);
    if (entry == band) return false;
    band = entry;
    k = 0;
    vPrev = v0;
    haveValue = sampled;
    level = L.top;
    for (int32_t& bl : blocked) bl = 0;
    return true;
  }

  /// Advances by one operation; false at a crossing or once the ray is
  /// done. Inlined into the batch loop: a call per node test costs ~10%.
  __attribute__((always_inline)) bool step(TraceCounters& c) noexcept {
    if (k >= lat.kLast) return false;
    if (level > 0) {
      const LevelView<T>& lv = L.level[level - 1];
      const float km = float(k) + lv.halfQ;  // the segment's midpoint
      const v4f pm = kOrigin + km * kStep;
      v4i n;
      const MinMaxRange<T> range = nodeAt(lv, pm, n);
      if (excludes<T, K>(range, p)) {
        if (band < 0 && startBand(rangeLevel(range, p), c)) return true;
        // Jump to the last lattice point inside the widened box (1/64 voxel
        // of slack for rounding), and at least one test step.
        const float kx = std::min(km + exitDistance(lv, lanes.up, kInv, pm, n) - kSlack, kMaxF);
        k = std::max(k + lv.q, int32_t(kx));
        haveValue = false;
        ++c.skipped;
        if (level < L.climbTop && k >= blocked[level + 1]) ++level;
      } else {
        blocked[level] = k + lv.q;
        --level;
        ++c.descended;
      }
      return true;
    }
    // After a skip, point k lies in the excluded box, so its level is the
    // band: its value is needed only if the crossing is in the first step.
    if (band < 0) {
      vPrev = valueAt(lat.tAt(k), c);
      haveValue = true;
      if (startBand(p.levelOf<K>(vPrev), c)) return true;
    }
    const int32_t kEnd = std::min(k + L.level[0].q, lat.kLast);
    for (int32_t kk = k + 1; kk <= kEnd; ++kk) {
      const float v = valueAt(lat.tAt(kk), c);
      const int b = p.levelOf<K>(v);
      if (b != band) {
        if (!haveValue) vPrev = valueAt(lat.tAt(kk - 1), c);
        crossing = {lat.tAt(kk - 1), vPrev, lat.tAt(kk), v, 0.0, band, b};
        kHit = kk;
        hit = true;
        return false;
      }
      vPrev = v;
      haveValue = true;
    }
    k = kEnd;
    haveValue = true;
    level = 1;
    return true;
  }

  /// Continues after the crossing step() stopped at.
  void resume() noexcept {
    band = crossing.to;
    k = kHit;
    vPrev = crossing.vHi;
    haveValue = true;
    level = 1;
    hit = false;
  }
};

/// Brute force in the sampled modes: every lattice point, with the same
/// interface as SkipRay.
template <class Smp, int K = 0>
struct StepRay {
  const Smp& S;
  const TraceParams& p;
  const Lattice lat;
  const RayLanes lanes;
  int32_t k;
  float vPrev = 0.0f;
  int band = -1;
  bool hit = false;
  const bool fromSurface;  // as SkipRay's
  Crossing crossing{};

  StepRay(const Smp& s, const TraceParams& tp, const Ray& ray) noexcept
      : S(s), p(tp), lat(ray, tp.step), lanes(lat.o, lat.d), k(lat.kFirst),
        fromSurface(ray.nearSurface && lat.kFirst > 0) {}

  bool step(TraceCounters& c) noexcept {
    if (band < 0) {
      ++c.samples;
      vPrev = S.at(lanes.o + lat.tAt(k) * lanes.d);
      band = p.levelOf<K>(vPrev);
      if (fromSurface) {  // a start inside a solid searches from the entry
        ++c.samples;
        const float v0 = S.at(lanes.o + lat.tAt(0) * lanes.d);
        const int entry = p.levelOf<K>(v0);
        if (entry != band) {
          k = 0;
          vPrev = v0;
          band = entry;
        }
      }
    }
    for (; k < lat.kLast; ++k) {
      ++c.samples;
      const float v = S.at(lanes.o + lat.tAt(k + 1) * lanes.d);
      const int b = p.levelOf<K>(v);
      if (b != band) {
        crossing = {lat.tAt(k), vPrev, lat.tAt(k + 1), v, 0.0, band, b};
        ++k;
        hit = true;
        return false;
      }
      vPrev = v;
    }
    return false;
  }

  void resume() noexcept {
    band = crossing.to;
    vPrev = crossing.vHi;
    hit = false;
  }
};

/// The t of the first surface of a sampled crossing (the lowest isovalue
/// crossed going up, the highest going down).
template <class Smp>
double firstCrossingT(const Smp& S, const float o[3], const float d[3],
                      const Crossing& x, const TraceParams& p,
                      TraceCounters& c) noexcept {
  const int j = x.to > x.from ? x.from : x.from - 1;
  return refineSampled(S, o, d, x.tLo, x.vLo, x.tHi, x.vHi, p.iso[j], p, c);
}

/// Sampled modes, first crossing only. levels == nullptr means brute
/// force. Returns true and the index-space t of the first surface crossed.
template <class T, class Smp>
bool traceSampled(const Smp& S, const Ray& ray,
                  const LevelStack<T>* levels, const TraceParams& p,
                  TraceCounters& c, double& tHit) noexcept {
  if (levels && levels->count > 0) {
    SkipRay<T, Smp> r(S, *levels, p, ray);
    while (r.step(c)) {
    }
    if (r.hit) tHit = firstCrossingT(S, r.lat.o, r.lat.d, r.crossing, p, c);
    return r.hit;
  }
  StepRay<Smp> r(S, p, ray);
  r.step(c);
  if (r.hit) tHit = firstCrossingT(S, r.lat.o, r.lat.d, r.crossing, p, c);
  return r.hit;
}

/// Up to kBatch rays with min-max skipping, advanced in turn so that their
/// dependency chains overlap in the CPU (same results as one ray at a time,
/// bit for bit). At each crossing, onCrossing(i, ray) is called; if it
/// returns true the ray resumes past it, else it is done.
// 3, not 4 or 8: frame by frame against 4 (tests/bench/ab_frames.py, 2
// threads, four rounds) 3 took 0.93 to 0.99 of the time on the CT scenes
// for 0.2 to 1.4% more instructions; 8 took 1.03 to 1.07, and 2 was
// mixed (0.97 to 1.07).
constexpr int kBatch = 3;

template <class T, class Smp, int K, class OnCrossing>
void traceSampledBatch(const Smp& S, const Ray* rays, int n,
                       const LevelStack<T>& levels, const TraceParams& p,
                       TraceCounters& c, OnCrossing&& onCrossing) noexcept {
  using R = SkipRay<T, Smp, K>;
  // SkipRay holds references, so it is built in place; it is trivially
  // destructible, so nothing is torn down.
  static_assert(std::is_trivially_destructible_v<R>);
  alignas(R) unsigned char storage[kBatch * sizeof(R)];
  R* r = reinterpret_cast<R*>(storage);
  for (int i = 0; i < n; ++i) new (&r[i]) R(S, levels, p, rays[i]);
  bool live[kBatch];
  int alive = n;
  for (int i = 0; i < kBatch; ++i) live[i] = i < n;
  while (alive > 0)
    for (int i = 0; i < kBatch; ++i) {
      if (!live[i] || r[i].step(c)) continue;
      if (r[i].hit && onCrossing(i, r[i])) {
        r[i].resume();
        continue;
      }
      live[i] = false;
      --alive;
    }
}

/// Exact mode: walks the cells crossed by [tFrom, tTo] starting at the cell
/// holding p(tFrom); each cell is examined over its whole span inside the
/// box, so the answer (bit for bit) never depends on where a walk started.
/// The trilinear field at t along r, in double (exact mode's own
/// arithmetic), clamped to the box.
template <class G>
double fieldAt(const G& g, const int cellMax[3], const Ray& r,
               double t) noexcept {
  int64_t off[2][3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const int n = a == 0 ? g.nx : a == 1 ? g.ny : g.nz;
    const double x = std::min(std::max(r.o[a] + t * r.d[a], 0.0), double(n - 1));
    const int cell = int(std::min(std::floor(x), double(cellMax[a])));
    f[a] = x - cell;
    off[0][a] = g.offset(a, cell);
    off[1][a] = g.offset(a, std::min(cell + 1, n - 1));
  }
  double v[8];
  for (int n = 0; n < 8; ++n)
    v[n] = g.atOffset(off[n & 1][0] + off[(n >> 1) & 1][1] + off[(n >> 2) & 1][2]);
  for (int n = 0; n < 4; ++n) v[n] = v[2 * n] + f[0] * (v[2 * n + 1] - v[2 * n]);
  for (int n = 0; n < 2; ++n) v[n] = v[2 * n] + f[1] * (v[2 * n + 1] - v[2 * n]);
  return v[0] + f[2] * (v[1] - v[0]);
}

/// The cell-by-cell walk of exact mode along one ray. start() places it in
/// the cell holding tFrom; run() examines cells from there until tTo and
/// may be called again to go on from where it stopped (the cell it
/// stopped in is examined again, as a walk restarted there would), which
/// spares ExactRay the start-up per min-max leaf.
///
/// `band` is the ray's level where its search started; a crossing is
/// where it changes, so touching an isovalue (a plateau at it, a double
/// root) is not one. Cells are examined from tMin on (the last crossing,
/// when resuming past one) and otherwise over their whole span inside the
/// ray's [tEnter, tExit]. run() returns the root and the new level.
template <bool Multi, class G>
struct CellWalk {
  const G& g;
  const int* cellMax;
  const Ray& r;
  const TraceParams& p;
  int cell[3];
  double inv[3];
  // Per axis: the current cell's slab [slabIn, slabOut] along the ray and
  // the offsets of its low and high corner planes. A step changes one
  // axis, so only that axis is recomputed (the same expressions, hence
  // the same values as recomputing all three).
  double slabIn[3], slabOut[3];
  int64_t off[2][3];
  /// Where the last run() stopped short of tTo inside the volume (the
  /// current cell's exit), NaN when the walk cannot go on.
  double stoppedAt = NAN;

  CellWalk(const G& grid, const int cm[3], const Ray& ray, const TraceParams& tp) noexcept
      : g(grid), cellMax(cm), r(ray), p(tp) {
    for (int a = 0; a < 3; ++a) inv[a] = r.d[a] != 0.0 ? 1.0 / r.d[a] : 0.0;
  }

  void start(double tFrom) noexcept {
    for (int a = 0; a < 3; ++a) {
      const double x = std::floor(r.o[a] + tFrom * r.d[a]);
      cell[a] = int(std::min(std::max(x, 0.0), double(cellMax[a])));
      if (r.d[a] != 0.0) {
        // The cell a walk from the entry would be in at tFrom, by the
        // walk's own slab arithmetic: on a ray within rounding of a cell
        // face the rounded position may say the neighbour, and a walk
        // started later (behind skipped space) would then examine other
        // cells than one started at the entry.
        const int fwd = r.d[a] > 0.0 ? 1 : -1;
        enterCell(a);
        for (int i = 0; i < 2 && tFrom < slabIn[a]; ++i) {
          const int c = cell[a] - fwd;
          if (c < 0 || c > cellMax[a]) break;
          cell[a] = c;
          enterCell(a);
        }
        for (int i = 0; i < 2 && tFrom >= slabOut[a]; ++i) {
          const int c = cell[a] + fwd;
          if (c < 0 || c > cellMax[a]) break;
          cell[a] = c;
          enterCell(a);
        }
      } else {
        enterCell(a);
      }
    }
    stoppedAt = NAN;
  }

  bool run(int band, double tTo, double tMin, TraceCounters& c, double& tHit,
           int& bandOut, double& tDone) noexcept {
    stoppedAt = NAN;
    double corner[8];
    const int maxSteps = cellMax[0] + cellMax[1] + cellMax[2] + 4;
    for (int stepCount = 0; stepCount <= maxSteps; ++stepCount) {
      double t0 = -HUGE_VAL, t1 = HUGE_VAL;
      int exitAxis = -1;
      for (int a = 0; a < 3; ++a) {  // an axis the ray runs along is (-inf, inf)
        t0 = std::max(t0, slabIn[a]);
        if (slabOut[a] < t1) {
          t1 = slabOut[a];
          exitAxis = a;
        }
      }
      const double lo = std::max(std::max(t0, r.tEnter), tMin);
      const double hi = std::min(t1, r.tExit);
      if (hi >= lo) {
        ++c.cells;
        // (Reusing the face shared with the previous cell costs more
        // instructions than the four loads it saves: measured with
        // callgrind.)
        for (int n = 0; n < 8; ++n) corner[n] = load(n);
        if (crossesHere(corner, band, lo, hi, tHit, bandOut)) return true;
      }
      tDone = t1;
      if (t1 >= r.tExit || exitAxis < 0) return false;
      if (t1 >= tTo) {
        stoppedAt = t1;
        return false;
      }
      cell[exitAxis] += r.d[exitAxis] > 0.0 ? 1 : -1;
      if (cell[exitAxis] < 0 || cell[exitAxis] > cellMax[exitAxis]) {
        tDone = r.tExit;
        return false;
      }
      enterCell(exitAxis);
    }
    tDone = r.tExit;
    return false;
  }

 private:
  void enterCell(int a) noexcept {
    const int n = a == 0 ? g.nx : a == 1 ? g.ny : g.nz;
    off[0][a] = g.offset(a, cell[a]);
    off[1][a] = g.offset(a, std::min(cell[a] + 1, n - 1));
    if (r.d[a] == 0.0) {
      slabIn[a] = -HUGE_VAL;
      slabOut[a] = HUGE_VAL;
      return;
    }
    double ta = (double(cell[a]) - r.o[a]) * inv[a];
    double tb = (double(cell[a] + 1) - r.o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    slabIn[a] = ta;
    slabOut[a] = tb;
  }

  double load(int n) const noexcept {
    return double(g.atOffset(off[n & 1][0] + off[(n >> 1) & 1][1] + off[(n >> 2) & 1][2]));
  }

  static bool usable(const double corner[8]) noexcept {
    bool ok = true;
    for (int n = 0; n < 8; ++n) ok &= std::isfinite(corner[n]);
    return ok;
  }

  // Cells with NaN or infinite corners have no usable cubic: exact mode
  // passes over them (every method alike); elsewhere the level can change
  // only where the corners reach past a bounding isovalue.
  bool crossesHere(const double corner[8], int band, double lo, double hi, double& tHit,
                   int& bandOut) const noexcept {
    double u0[3];
    if constexpr (!Multi) {
      // One surface: only the bound the band can cross is needed for the
      // cheap test; the full check runs on the few cells it passes.
      const double iso = p.isoExact[0];
      bool reaches = false;
      if (band) {
        double mn = corner[0];
        for (int n = 1; n < 8; ++n) mn = std::min(mn, corner[n]);
        reaches = mn < iso;
      } else {
        double mx = corner[0];
        for (int n = 1; n < 8; ++n) mx = std::max(mx, corner[n]);
        reaches = mx >= iso;
      }
      if (!reaches || !usable(corner)) return false;
      for (int a = 0; a < 3; ++a) u0[a] = r.o[a] + lo * r.d[a] - cell[a];
      double tau;
      if (!cellFirstRoot(corner, iso, u0, r.d, hi - lo, band == 1, tau)) return false;
      tHit = lo + tau;
      bandOut = 1 - band;
      return true;
    } else {
      double mn = HUGE_VAL, mx = -HUGE_VAL;
      for (int n = 0; n < 8; ++n) {
        mn = std::min(mn, corner[n]);
        mx = std::max(mx, corner[n]);
      }
      const bool up = band < p.count && mx >= p.isoExact[band];
      const bool down = band > 0 && mn < p.isoExact[band - 1];
      if (!(up || down) || !usable(corner)) return false;
      for (int a = 0; a < 3; ++a) u0[a] = r.o[a] + lo * r.d[a] - cell[a];
      double tau = HUGE_VAL, tu;
      int to = band;
      if (up && cellFirstRoot(corner, p.isoExact[band], u0, r.d, hi - lo, false, tu)) {
        tau = tu;
        to = band + 1;
      }
      if (down && cellFirstRoot(corner, p.isoExact[band - 1], u0, r.d, hi - lo, true, tu) &&
          tu < tau) {
        tau = tu;
        to = band - 1;
      }
      if (to == band) return false;
      tHit = lo + tau;
      bandOut = to;
      return true;
    }
  }
};

/// Exact mode for one ray, resumable past each crossing: min-max skipping
/// (levels non-null) or every cell.
template <class T, class Smp, bool Multi = true>
struct ExactRay {
  const Smp& S;
  const Ray& r;
  const LevelStack<T>* levels;
  const TraceParams& p;
  int band;
  double a;           // where the search goes on
  double tMin;        // cells are examined from here on
  double tFrom;       // no walk starts before: the search's start
  int level;
  double blocked[kMaxMinMaxLevels + 1] = {};
  bool hit = false;
  Crossing crossing{};
  CellWalk<Multi, std::decay_t<decltype(S.g)>> walk;

  ExactRay(const Smp& s, const Ray& ray, const LevelStack<T>* l,
           const TraceParams& tp) noexcept
      : S(s), r(ray), levels(l && l->count > 0 ? l : nullptr), p(tp),
        // The ray's level at its entry, for every method alike (a search
        // that starts later, behind a bounding surface, is in the same
        // level there unless it skipped a crossing). Integer voxels, search
        // from the entry, min-max skipping: left to the first node tested
        // (entryBand), whose range decides it if the node is skipped.
        band(std::is_integral_v<T> && levels && ray.tStart == ray.tEnter ? -1 : entryBand()),
        a(ray.tStart), tMin(-HUGE_VAL), tFrom(ray.tStart),
        level(levels ? searchStartLevel(*levels, ray) : 0), walk(s.g, s.cellMax, ray, tp) {
    // A start from a bounding surface at another level than the entry fell
    // inside a solid, past a crossing: search from the entry (SkipRay).
    if (ray.nearSurface && ray.tStart > ray.tEnter && levelAt(ray.tStart) != band) {
      a = tFrom = ray.tEnter;
      level = levels ? levels->top : 0;
    }
  }

  /// Finds the next crossing (true, crossing.t and levels) or ends.
  bool next(TraceCounters& c) noexcept {
    hit = false;
    double tHit, tDone = a;
    int to;
    if (!levels) {
      if (a < r.tStop) {
        walk.start(a);
        if (walk.run(band, r.tStop, tMin, c, tHit, to, tDone)) return found(tHit, to);
      }
      a = r.tStop;
      return false;
    }
    const int climbTop = levels->climbTop;
    const float df[3] = {float(r.d[0]), float(r.d[1]), float(r.d[2])};
    const float of[3] = {float(r.o[0]), float(r.o[1]), float(r.o[2])};
    const RayLanes lanes(of, df);
    while (a < r.tStop) {
      if (level > 0) {
        const LevelView<T>& lv = levels->level[level - 1];
        const double tm = a + 0.5 * lv.s;
        // In float, as the node's apron allows (the ray's origin is its box
        // entry, so o + t d in float is within 1e-4 voxel).
        const v4f pm = lanes.o + lanes.d * float(tm);
        v4i n;
        const MinMaxRange<T> node = nodeAt(lv, pm, n);
        if (excludes<T, Multi ? 0 : 1>(node, p)) {
          // The first skip is at the entry, and the node's range holds the
          // field there (its apron covers [a, a + s]): its level is the ray's.
          if (band < 0) band = rangeLevel(node, p);
          const double tx = tm + exitDistance(lv, lanes, pm, n) - 1.0 / 64.0;
          a = forward(a, std::max(a + lv.s, tx));
          ++c.skipped;
          if (level < climbTop && a >= blocked[level + 1]) ++level;
        } else {
          blocked[level] = a + lv.s;
          --level;
          ++c.descended;
        }
        continue;
      }
      // Start a hair early: rounding must not drop a sliver of the segment.
      // Where the previous leaf's walk stopped, it goes on instead: a walk
      // restarted there begins in the cell it stopped in (or, rounding, one
      // before, which it examined already), so only the start-up is spared.
      if (band < 0) band = entryBand();
      if (!(a == walk.stoppedAt)) walk.start(std::max(tFrom, a - 1e-4));
      if (walk.run(band, std::min(a + levels->level[0].s, r.tStop), tMin, c, tHit, to, tDone))
        return found(tHit, to);
      a = forward(a, std::max(tDone, a + levels->level[0].s));
      level = 1;
    }
    return false;
  }

  /// Continues past the crossing next() found. Roots closer than 1e-7
  /// voxel to it are the same crossing seen through rounding.
  void resume() noexcept {
    band = crossing.to;
    tMin = crossing.t + 1e-7 * std::max(1.0, std::fabs(crossing.t));
    a = std::max(a, tMin);
    level = 0;
  }

 private:
  int entryBand() const noexcept {
    return p.levelOfExact(fieldAt(S.g, S.cellMax, r, r.tEnter));
  }

  /// The ray's level at t: the range's of the finest node there if it
  /// excludes the isovalues (the nodes' apron covers o + t d in float, as
  /// in next()), else the field's.
  int levelAt(double t) const noexcept {
    if (levels) {
      const v4f pt = {float(r.o[0] + t * r.d[0]), float(r.o[1] + t * r.d[1]),
                      float(r.o[2] + t * r.d[2]), 0.0f};
      v4i n;
      const MinMaxRange<T> node = nodeAt(levels->level[0], pt, n);
      if (excludes<T, Multi ? 0 : 1>(node, p)) return rangeLevel(node, p);
    }
    return p.levelOfExact(fieldAt(S.g, S.cellMax, r, t));
  }

  /// to, or the next double past from where from + step rounds to from
  /// itself (t of 1e17 on a ray from 1e17 voxels away): the search always
  /// moves on, so it ends.
  static double forward(double from, double to) noexcept {
    return to > from ? to : std::nextafter(from, HUGE_VAL);
  }

  bool found(double t, int to) noexcept {
    crossing = {0.0f, 0.0f, 0.0f, 0.0f, t, band, to};
    a = t;
    hit = true;
    return true;
  }
};

/// Exact mode, first crossing only.
template <class T, class Smp>
bool traceExact(const Smp& S, const Ray& r, const LevelStack<T>* levels,
                const TraceParams& p, TraceCounters& c,
                double& tHit) noexcept {
  ExactRay<T, Smp> x(S, r, levels, p);
  if (!x.next(c)) return false;
  tHit = x.crossing.t;
  return true;
}

}  // namespace isc
