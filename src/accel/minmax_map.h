/// \file minmax_map.h
/// \brief The hierarchical LF (loose-fitting) min-max map of the paper's
/// section 4, independent of the isovalue.
///
/// Level L (1 = finest) has nodes of m_L^3 cells, m_L = m * 2^(L-1). Node n
/// (per axis) owns the box [m_L*n, m_L*(n+1)] of index space but stores the
/// range of the voxels in the widened box [m_L*n - a_L, m_L*(n+1) + a_L]
/// (a_L = the apron, whole voxels), clamped to the volume:
///
///      a_L     m_L      a_L
///   |<---->|<------->|<---->|     voxels covered by node n (per axis)
///          ^ m_L*n   ^ m_L*(n+1)
///
/// A traversal tests a ray segment of length s_L by looking up the node that
/// holds its midpoint; docs/minmax.md derives why s_L <= 2*a_L - 1/32 makes
/// the test conservative for any ray direction.
#pragma once

#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include "isocast.h"

namespace isc {

class Volume;
class MinMaxMap;
struct MinMaxKey;
namespace detail {
template <class T>
std::unique_ptr<MinMaxMap> buildMinMax(const Volume&, const MinMaxKey&, int);
}

constexpr int kMaxMinMaxLevels = 6;
/// Node size ratio between neighbouring levels.
constexpr int kMinMaxLevelFactor = 2;

/// What a map is built for: the finest node size and each level's apron.
struct MinMaxKey {
  int node = 8;
  int levels = 0;
  int apron[kMaxMinMaxLevels] = {};

  bool operator==(const MinMaxKey& o) const noexcept;
  /// The key a traversal with sampling step `step` and finest-level apron
  /// `beta` (0 = node/2) needs, for a volume of the given dims.
  static MinMaxKey forTraversal(int node, float beta, float step,
                                const int dims[3]);
};

/// Per-level geometry, shared by all voxel types.
struct MinMaxLevel {
  int size = 0;    // m_L, cells per node side
  int apron = 0;   // a_L, voxels
  int count[3] = {0, 0, 0};
  int64_t strideY = 0, strideZ = 0;  // node index strides
};

template <class T>
struct MinMaxRange {
  T lo, hi;
};

class MinMaxMap {
 public:
  virtual ~MinMaxMap() = default;
  const MinMaxKey& key() const noexcept { return mKey; }
  int levelCount() const noexcept { return mKey.levels; }
  const MinMaxLevel& level(int l) const noexcept { return mLevels[l]; }
  virtual uint64_t memoryBytes() const noexcept = 0;

  /// Builds the map for volume (uses up to `threads` threads).
  static std::unique_ptr<MinMaxMap> build(const Volume& volume,
                                          const MinMaxKey& key, int threads);
  /// An upper bound of the bytes build() allocates at its peak with
  /// `threads` threads (the kept levels plus the passes' temporaries), for
  /// ISC_LIMIT_MAX_MEMORY.
  static uint64_t buildBytes(const Volume& volume, const MinMaxKey& key, int threads) noexcept;

 protected:
  template <class T>
  friend std::unique_ptr<MinMaxMap> detail::buildMinMax(const Volume&,
                                                        const MinMaxKey&, int);
  MinMaxKey mKey;
  MinMaxLevel mLevels[kMaxMinMaxLevels];
};

/// The packed uint8 range format (MinMaxMapT below): lo rounded down to 16
/// in the high nibble, hi rounded up to 16 - 1 in the low one. Decoded,
/// lo = b & kPackedLoMask and hi = (b << 4) | kPackedHiOr.
constexpr uint8_t kPackedLoMask = 0xF0, kPackedHiOr = 0x0F;
inline uint8_t packRange(uint8_t lo, uint8_t hi) noexcept {
  return uint8_t((lo & kPackedLoMask) | (hi >> 4));
}
inline MinMaxRange<uint8_t> unpackRange(uint8_t b) noexcept {
  return {uint8_t(b & kPackedLoMask), uint8_t((b << 4) | kPackedHiOr)};
}

/// The typed node storage; level l's nodes in x-fastest order.
///
/// A uint8 map packs its finest level (most of its bytes) into one byte
/// per node: lo rounded down and hi rounded up to a multiple of 16, lo >> 4
/// in the high nibble and hi >> 4 in the low one. The range only widens,
/// so skipping stays conservative; it costs about 2% more node tests and
/// samples on the CT scenes and halves the map (3.6% -> 2.0% of the voxel
/// bytes at node 4). Coarser levels keep exact ranges.
template <class T>
class MinMaxMapT final : public MinMaxMap {
 public:
  static constexpr bool kPacksFinest = std::is_same_v<T, uint8_t>;

  /// Level l's ranges; nullptr for a packed finest level.
  const MinMaxRange<T>* nodes(int l) const noexcept {
    return mNodes[l].empty() ? nullptr : mNodes[l].data();
  }
  /// The packed finest level (count + 1 bytes: a traversal reads two bytes
  /// at a node), or nullptr.
  const uint8_t* packedFinest() const noexcept {
    return mPacked.empty() ? nullptr : mPacked.data();
  }
  /// Node i of level l as a range (unpacked).
  MinMaxRange<T> range(int l, size_t i) const noexcept {
    if constexpr (kPacksFinest)
      if (l == 0) return unpackRange(mPacked[i]);
    return mNodes[l][i];
  }
  uint64_t memoryBytes() const noexcept override;

 private:
  template <class U>
  friend std::unique_ptr<MinMaxMap> detail::buildMinMax(const Volume&,
                                                        const MinMaxKey&, int);
  std::vector<MinMaxRange<T>> mNodes[kMaxMinMaxLevels];
  std::vector<uint8_t> mPacked;
};

/// Number of nodes along an axis of `dim` voxels for node size m.
inline int nodeCount(int dim, int m) noexcept {
  int cells = dim > 1 ? dim - 1 : 1;
  return (cells + m - 1) / m;
}

}  // namespace isc
