/// \file minmax_map.cpp
/// \brief Building the LF min-max map: separable windowed min/max passes,
/// z then y then x, so each voxel is read about (m + 2a + 1) / m times.
#include "accel/minmax_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "common/error.h"
#include "common/parallel_for.h"
#include "volume/volume.h"

namespace isc {

bool MinMaxKey::operator==(const MinMaxKey& o) const noexcept {
  if (node != o.node || levels != o.levels) return false;
  for (int l = 0; l < levels; ++l)
    if (apron[l] != o.apron[l]) return false;
  return true;
}

MinMaxKey MinMaxKey::forTraversal(int node, float beta, float step,
                                  const int dims[3]) {
  MinMaxKey key;
  key.node = node;
  // The apron must at least cover half a sampling step plus rounding slack,
  // or a level's test step could not be made conservative (docs/minmax.md).
  const int minApron = int(std::ceil(double(step) / 2.0 + 1.0 / 64.0));
  const double beta1 = beta > 0.0f ? double(beta) : node / 2.0;
  int size = node;
  for (int l = 0; l < kMaxMinMaxLevels; ++l, size *= kMinMaxLevelFactor) {
    int maxCount = 0;
    for (int a = 0; a < 3; ++a)
      maxCount = std::max(maxCount, nodeCount(dims[a], size));
    if (l > 0 && maxCount < 2) break;  // a single node never skips anything
    const double scaled = beta1 * double(size) / double(node);
    key.apron[l] = std::max(minApron, int(std::ceil(scaled - 1e-9)));
    key.levels = l + 1;
  }
  return key;
}

template <class T>
uint64_t MinMaxMapT<T>::memoryBytes() const noexcept {
  uint64_t bytes = sizeof(*this);
  for (int l = 0; l < mKey.levels; ++l)
    bytes += mNodes[l].capacity() * sizeof(MinMaxRange<T>);
  return bytes + mPacked.capacity();
}

namespace {

struct Window {
  int first, last;  // inclusive input indices
};

template <class T>
MinMaxRange<T> emptyRange() {
  if constexpr (std::numeric_limits<T>::has_infinity)
    return {std::numeric_limits<T>::infinity(),
            -std::numeric_limits<T>::infinity()};
  else
    return {std::numeric_limits<T>::max(), std::numeric_limits<T>::lowest()};
}

template <class T>
inline void widen(MinMaxRange<T>& r, T v) {
  if (v != v) {
    // NaN: the sampled modes treat a NaN sample as outside the surface (the
    // inside test v >= iso fails), so a node holding one may hold a
    // crossing for any isovalue and must never be skipped.
    if constexpr (std::numeric_limits<T>::has_infinity) {
      r.lo = -std::numeric_limits<T>::infinity();
      r.hi = std::numeric_limits<T>::infinity();
    }
    return;
  }
  if (v < r.lo) r.lo = v;
  if (v > r.hi) r.hi = v;
}

/// Ranges kept as two planes (lo, hi) while the passes combine whole rows:
/// element-wise min/max over contiguous arrays, which the compiler
/// vectorizes (an array of {lo, hi} pairs it does not; __restrict below,
/// since uint8 pointers may alias anything).
template <class T>
struct RangePlanes {
  std::vector<T> lo, hi;
  explicit RangePlanes(size_t n) : lo(n, emptyRange<T>().lo), hi(n, emptyRange<T>().hi) {}
};

/// lo/hi[x] widened by voxel x of a row (byte stride) for x < n. NaN (only
/// in floats) makes the range everything, as widen() does.
template <class T>
inline void widenRow(T* __restrict lo, T* __restrict hi, const unsigned char* __restrict src,
                     int64_t stride, int n) {
  for (int x = 0; x < n; ++x) {
    T v;
    std::memcpy(&v, src + x * stride, sizeof(T));
    if constexpr (std::is_integral_v<T>) {
      lo[x] = std::min(lo[x], v);
      hi[x] = std::max(hi[x], v);
    } else {
      MinMaxRange<T> r{lo[x], hi[x]};
      widen(r, v);
      lo[x] = r.lo;
      hi[x] = r.hi;
    }
  }
}

/// lo/hi[x] widened by the ranges inLo/inHi[x] for x < n.
template <class T>
inline void widenRow(T* __restrict lo, T* __restrict hi, const T* __restrict inLo,
                     const T* __restrict inHi, int n) {
  for (int x = 0; x < n; ++x) {
    lo[x] = std::min(lo[x], inLo[x]);
    hi[x] = std::max(hi[x], inHi[x]);
  }
}

/// Windows of voxels for nodes of `size` with `apron` along an axis.
std::vector<Window> voxelWindows(int dim, int size, int apron) {
  std::vector<Window> w(size_t(nodeCount(dim, size)));
  for (size_t n = 0; n < w.size(); ++n) {
    const int64_t lo = int64_t(n) * size - apron;
    const int64_t hi = int64_t(n + 1) * size + apron;
    w[n] = {int(std::max<int64_t>(0, lo)),
            int(std::min<int64_t>(dim - 1, hi))};
  }
  return w;
}

/// Windows of finest-level nodes covering a coarse level's widened boxes.
std::vector<Window> nodeWindows(int dim, int fine, int fineCount, int size,
                                int apron) {
  std::vector<Window> w(size_t(nodeCount(dim, size)));
  for (size_t n = 0; n < w.size(); ++n) {
    const int64_t lo = int64_t(n) * size - apron;
    const int64_t hi = int64_t(n + 1) * size + apron;
    const int64_t first = lo < 0 ? 0 : lo / fine;
    w[n] = {int(first), int(std::min<int64_t>(fineCount - 1, hi / fine))};
  }
  return w;
}

/// One plane of nx x ny ranges (x fastest) reduced along y with windows
/// w into outLo/outHi (nx x w.size(), already empty), whole rows of x at
/// a time.
template <class T>
void reducePlaneY(const T* inLo, const T* inHi, int nx, const std::vector<Window>& w,
                  T* outLo, T* outHi) {
  for (size_t yn = 0; yn < w.size(); ++yn)
    for (int y = w[yn].first; y <= w[yn].last; ++y)
      widenRow(outLo + nx * yn, outHi + nx * yn, inLo + size_t(nx) * y, inHi + size_t(nx) * y,
               nx);
}

/// One row of ranges reduced along x with windows w into out[w.size()].
template <class T>
void reduceRowX(const T* lo, const T* hi, const std::vector<Window>& w, MinMaxRange<T>* out) {
  for (size_t n = 0; n < w.size(); ++n) {
    MinMaxRange<T> r = emptyRange<T>();
    for (int x = w[n].first; x <= w[n].last; ++x) {
      r.lo = std::min(r.lo, lo[x]);
      r.hi = std::max(r.hi, hi[x]);
    }
    out[n] = r;
  }
}

/// in has dims d (x fastest); reduces along y with windows w.
template <class T>
RangePlanes<T> reduceRows(const RangePlanes<T>& in, const int d[3],
                          const std::vector<Window>& w, int threads) {
  const int nx = d[0], ny = d[1], nz = d[2], oy = int(w.size());
  RangePlanes<T> out(size_t(nx) * oy * nz);
  parallelFor(nz, threads, [&](int zb, int ze) {
    for (int z = zb; z < ze; ++z) {
      const size_t i = size_t(nx) * ny * z, o = size_t(nx) * oy * z;
      reducePlaneY(&in.lo[i], &in.hi[i], nx, w, &out.lo[o], &out.hi[o]);
    }
  });
  return out;
}

/// in has dims d (x fastest); reduces along z with windows w, whole planes
/// of x and y at a time.
template <class T>
RangePlanes<T> reduceZ(const RangePlanes<T>& in, const int d[3], const std::vector<Window>& w,
                       int threads) {
  const size_t plane = size_t(d[0]) * d[1];
  const int oz = int(w.size());
  RangePlanes<T> out(plane * oz);
  parallelFor(oz, threads, [&](int zb, int ze) {
    for (int zn = zb; zn < ze; ++zn)
      for (int z = w[size_t(zn)].first; z <= w[size_t(zn)].last; ++z)
        widenRow(&out.lo[plane * zn], &out.hi[plane * zn], &in.lo[plane * z], &in.hi[plane * z],
                 int(plane));
  });
  return out;
}

/// in has dims d; the x pass into ranges, with windows w.
template <class T>
std::vector<MinMaxRange<T>> reduceX(const RangePlanes<T>& in, const int d[3],
                                    const std::vector<Window>& w, int threads) {
  const int nx = d[0], rows = d[1] * d[2], ox = int(w.size());
  std::vector<MinMaxRange<T>> out(size_t(ox) * rows);
  parallelFor(rows, threads, [&](int rb, int re) {
    for (int row = rb; row < re; ++row)
      reduceRowX(&in.lo[size_t(nx) * row], &in.hi[size_t(nx) * row], w, &out[size_t(ox) * row]);
  });
  return out;
}

}  // namespace

namespace detail {
template <class T>
std::unique_ptr<MinMaxMap> buildMinMax(const Volume& vol, const MinMaxKey& key,
                                       int threads) {
  auto map = std::make_unique<MinMaxMapT<T>>();
  const VoxelGrid<T> g = vol.grid<T>();
  const int* dims = vol.dims();

  // The finest level in three separable passes, z and y first: their
  // windows combine whole rows of x, an element-wise min/max over
  // contiguous memory that the compiler vectorizes; the x pass then runs on
  // a sixteenth of the voxels. (x first cost about 13 instructions a voxel.)
  // One z slab of nodes at a time, through two planes of scratch per
  // thread, so no pass's output spans the volume: for the hip CT those
  // outputs were 65 MB, and faulting their pages in took most of a first
  // frame.
  const int m = key.node, a = key.apron[0];
  const std::vector<Window> wz = voxelWindows(dims[2], m, a);
  const std::vector<Window> wy = voxelWindows(dims[1], m, a);
  const std::vector<Window> wx = voxelWindows(dims[0], m, a);
  const int nx = dims[0], ny = dims[1], oy = int(wy.size()), ox = int(wx.size());
  const int slabs = int(wz.size());
  const bool packed = g.sx == int64_t(sizeof(T));
  struct Scratch {
    RangePlanes<T> z, zy;  // a slab's z pass (nx * ny), then its y pass (nx * oy)
  };
  const int parts = parallelParts(slabs, threads);
  std::vector<Scratch> scratch;
  scratch.reserve(size_t(parts));
  for (int t = 0; t < parts; ++t)
    scratch.push_back({RangePlanes<T>(size_t(nx) * ny), RangePlanes<T>(size_t(nx) * oy)});
  std::vector<MinMaxRange<T>> fine(size_t(ox) * oy * slabs);
  parallelForParts(slabs, threads, [&](int part, int kb, int ke) {
    Scratch& sc = scratch[size_t(part)];
    const MinMaxRange<T> none = emptyRange<T>();
    for (int kn = kb; kn < ke; ++kn) {
      std::fill(sc.z.lo.begin(), sc.z.lo.end(), none.lo);
      std::fill(sc.z.hi.begin(), sc.z.hi.end(), none.hi);
      for (int y = 0; y < ny; ++y) {
        const size_t o = size_t(nx) * y;
        for (int z = wz[size_t(kn)].first; z <= wz[size_t(kn)].last; ++z) {
          const unsigned char* src = g.base + y * g.sy + z * g.sz;
          if (packed)
            widenRow(&sc.z.lo[o], &sc.z.hi[o], src, int64_t(sizeof(T)), nx);
          else
            widenRow(&sc.z.lo[o], &sc.z.hi[o], src, g.sx, nx);
        }
      }
      std::fill(sc.zy.lo.begin(), sc.zy.lo.end(), none.lo);
      std::fill(sc.zy.hi.begin(), sc.zy.hi.end(), none.hi);
      reducePlaneY(sc.z.lo.data(), sc.z.hi.data(), nx, wy, sc.zy.lo.data(), sc.zy.hi.data());
      for (int yn = 0; yn < oy; ++yn)
        reduceRowX(&sc.zy.lo[size_t(nx) * yn], &sc.zy.hi[size_t(nx) * yn], wx,
                   &fine[size_t(ox) * (yn + size_t(oy) * kn)]);
    }
  });
  scratch.clear();
  const int fineCount[3] = {ox, oy, slabs};

  auto setLevel = [&](int l, int size, int apron) {
    MinMaxLevel& lv = map->mLevels[l];
    lv.size = size;
    lv.apron = apron;
    for (int ax = 0; ax < 3; ++ax) lv.count[ax] = nodeCount(dims[ax], size);
    lv.strideY = lv.count[0];
    lv.strideZ = int64_t(lv.count[0]) * lv.count[1];
  };
  setLevel(0, m, a);

  // Coarser levels: unions of finest-level nodes (conservative: each
  // finest node's range covers its own box, so the union covers the box).
  RangePlanes<T> finePlanes(key.levels > 1 ? fine.size() : 0);
  for (size_t i = 0; i < finePlanes.lo.size(); ++i) {
    finePlanes.lo[i] = fine[i].lo;
    finePlanes.hi[i] = fine[i].hi;
  }
  int size = m;
  for (int l = 1; l < key.levels; ++l) {
    size *= kMinMaxLevelFactor;
    const int ap = key.apron[l];
    setLevel(l, size, ap);
    // z, y, then x, as for the finest level (planes, element-wise).
    int cd[3] = {fineCount[0], fineCount[1], fineCount[2]};
    RangePlanes<T> zc = reduceZ(finePlanes, cd,
                                nodeWindows(dims[2], m, fineCount[2], size, ap), threads);
    cd[2] = nodeCount(dims[2], size);
    const RangePlanes<T> yc =
        reduceRows(zc, cd, nodeWindows(dims[1], m, fineCount[1], size, ap), threads);
    zc = RangePlanes<T>(0);
    cd[1] = nodeCount(dims[1], size);
    map->mNodes[l] =
        reduceX(yc, cd, nodeWindows(dims[0], m, fineCount[0], size, ap), threads);
  }
  if constexpr (MinMaxMapT<T>::kPacksFinest) {
    std::vector<uint8_t> packed(fine.size() + 1, 0);
    for (size_t i = 0; i < fine.size(); ++i)
      packed[i] = packRange(fine[i].lo, fine[i].hi);
    map->mPacked = std::move(packed);
  } else {
    fine.shrink_to_fit();
    map->mNodes[0] = std::move(fine);
  }
  map->mKey = key;
  return map;
}
}  // namespace detail

std::unique_ptr<MinMaxMap> MinMaxMap::build(const Volume& volume,
                                            const MinMaxKey& key,
                                            int threads) {
  if (key.levels < 1 || key.node < 2)
    fail(ISC_ERROR_INVALID_ARGUMENT, "min-max map: bad node size %d", key.node);
  switch (volume.type()) {
    case ISC_VOXEL_UINT8: return detail::buildMinMax<uint8_t>(volume, key, threads);
    case ISC_VOXEL_INT16: return detail::buildMinMax<int16_t>(volume, key, threads);
    case ISC_VOXEL_UINT16: return detail::buildMinMax<uint16_t>(volume, key, threads);
    case ISC_VOXEL_FLOAT32: return detail::buildMinMax<float>(volume, key, threads);
  }
  fail(ISC_ERROR_UNKNOWN, "min-max map: unknown voxel type");
}

uint64_t MinMaxMap::buildBytes(const Volume& volume, const MinMaxKey& key,
                               int threads) noexcept {
  // Counts of ranges, in doubles (no overflow for any accepted dims): the
  // finest level's scratch planes (a z pass and a y pass per thread) and
  // the level itself; its planes, copied once for the coarser levels; each
  // coarser level's z and y passes and the level; the passes' windows;
  // and per part its Scratch, thread and pool slot (parts * 128). Summing
  // all of them bounds the peak.
  const int* n = volume.dims();
  const int m = key.node;
  const double fx = nodeCount(n[0], m), fy = nodeCount(n[1], m),
               fz = nodeCount(n[2], m);
  const double parts = parallelParts(int(fz), threads);
  double ranges = parts * (double(n[0]) * n[1] + double(n[0]) * fy) + fx * fy * fz;
  if (key.levels > 1) ranges += fx * fy * fz;
  ranges += 0.5 * fx * fy * fz + 1.0;  // a uint8 map's packed finest level
  double windows = fx + fy + fz;
  int size = m;
  for (int l = 1; l < key.levels; ++l) {
    size *= kMinMaxLevelFactor;
    const double cx = nodeCount(n[0], size), cy = nodeCount(n[1], size),
                 cz = nodeCount(n[2], size);
    ranges += fx * fy * cz + fx * cy * cz + cx * cy * cz;
    windows += cx + cy + cz;
  }
  const double bytes = ranges * 2.0 * double(voxelSize(volume.type())) +
                       windows * double(sizeof(Window)) + parts * 128.0 +
                       double(sizeof(MinMaxMapT<float>)) + 4096.0;
  return bytes >= 1.8e19 ? UINT64_MAX : uint64_t(bytes);
}

template class MinMaxMapT<uint8_t>;
template class MinMaxMapT<int16_t>;
template class MinMaxMapT<uint16_t>;
template class MinMaxMapT<float>;

}  // namespace isc
