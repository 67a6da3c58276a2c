/// \file test_minmax.cpp
/// \brief The LF min-max map is conservative: every node's range holds every
/// voxel of its widened box, at every level, and a level's test step keeps
/// whole segments inside the widened box of the node holding their midpoint.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

#include "accel/minmax_map.h"
#include "trace/traverse.h"
#include "unit_util.h"

namespace isc {
namespace {

TEST(MinMaxKey, AprondsCoverHalfAStep) {
  const int dims[3] = {200, 200, 200};
  for (float step : {0.25f, 1.0f, 2.0f, 5.0f, 16.0f})
    for (int node : {2, 4, 8, 16}) {
      const MinMaxKey key = MinMaxKey::forTraversal(node, 0.0f, step, dims);
      ASSERT_GE(key.levels, 1);
      for (int l = 0; l < key.levels; ++l)
        EXPECT_GE(key.apron[l], step / 2.0f + 1.0f / 64.0f)
            << "node " << node << " step " << step << " level " << l;
      EXPECT_GE(key.apron[0], node / 2);
    }
}

TEST(MinMaxKey, LevelsStopBeforeASingleNode) {
  const int dims[3] = {512, 512, 400};
  const MinMaxKey key = MinMaxKey::forTraversal(8, 0.0f, 1.0f, dims);
  // 8, 16, ..., 256; 512 would be one node per axis and never skip.
  EXPECT_EQ(key.levels, 6);
  const int dims2[3] = {100, 20, 20};
  const MinMaxKey small = MinMaxKey::forTraversal(8, 0.0f, 1.0f, dims2);
  EXPECT_EQ(small.levels, 4);  // 8, 16, 32, 64 (two nodes along x)
}

TEST(MinMaxMap, EveryNodeHoldsItsWidenedBox) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    std::uniform_int_distribution<int> dim(1, 40);
    const int nx = dim(rng), ny = dim(rng), nz = dim(rng);
    const std::vector<uint8_t> vox = test::randomVoxels(rng, nx, ny, nz);
    const auto vol = test::makeVolume(vox.data(), ISC_VOXEL_UINT8, nx, ny, nz);
    const int node = 2 + int(rng() % 7);
    const float beta = (rng() % 2) ? 0.0f : 0.5f + float(rng() % 6);
    const MinMaxKey key = MinMaxKey::forTraversal(node, beta, 1.0f, vol->dims());
    const auto& map =
        static_cast<const MinMaxMapT<uint8_t>&>(vol->minMaxMap(key));
    for (int l = 0; l < map.levelCount(); ++l) {
      const MinMaxLevel& lv = map.level(l);
      for (int k = 0; k < lv.count[2]; ++k)
        for (int j = 0; j < lv.count[1]; ++j)
          for (int i = 0; i < lv.count[0]; ++i) {
            const auto r = map.range(l, size_t(i + j * lv.strideY + k * lv.strideZ));
            const int n[3] = {i, j, k};
            int lo[3], hi[3];
            for (int a = 0; a < 3; ++a) {
              lo[a] = std::max(0, n[a] * lv.size - lv.apron);
              hi[a] = std::min(vol->dim(a) - 1, (n[a] + 1) * lv.size + lv.apron);
            }
            int mn = 255, mx = 0;
            for (int z = lo[2]; z <= hi[2]; ++z)
              for (int y = lo[1]; y <= hi[1]; ++y)
                for (int x = lo[0]; x <= hi[0]; ++x) {
                  const uint8_t v = vox[size_t(x + nx * (y + ny * z))];
                  ASSERT_LE(r.lo, v) << "level " << l << " node " << i << ","
                                     << j << "," << k;
                  ASSERT_GE(r.hi, v);
                  mn = std::min(mn, int(v));
                  mx = std::max(mx, int(v));
                }
            // The finest level is tight: its widened box's range, rounded
            // out to multiples of 16 (the packed uint8 level).
            if (l == 0) {
              ASSERT_EQ(int(r.lo), mn & 0xF0) << "node " << i << "," << j << "," << k;
              ASSERT_EQ(int(r.hi), mx | 0x0F) << "node " << i << "," << j << "," << k;
            }
          }
    }
  }
}

/// The finest level of an int16 or float map (not packed) is exactly its
/// widened box's range, whatever the build's thread count: the build's
/// slabs of nodes each go through their thread's own scratch planes.
template <class T>
void expectExactFinestLevel(std::mt19937& rng, isc_voxel_type type, int threads) {
  std::uniform_int_distribution<int> dim(1, 30);
  const int nx = dim(rng), ny = dim(rng), nz = dim(rng);
  const std::vector<uint8_t> bytes = test::randomVoxels(rng, nx, ny, nz);
  std::vector<T> vox(bytes.size());
  for (size_t i = 0; i < vox.size(); ++i) vox[i] = T(37 * int(bytes[i]) - 4000);
  if constexpr (std::is_floating_point_v<T>)
    if (!vox.empty()) vox[rng() % vox.size()] = std::numeric_limits<T>::quiet_NaN();
  const auto vol = test::makeVolume(vox.data(), type, nx, ny, nz);
  const int node = 2 + int(rng() % 7);
  const MinMaxKey key = MinMaxKey::forTraversal(node, 0.0f, 1.0f, vol->dims());
  const auto& map = static_cast<const MinMaxMapT<T>&>(vol->minMaxMap(key, threads));
  const MinMaxLevel& lv = map.level(0);
  for (int k = 0; k < lv.count[2]; ++k)
    for (int j = 0; j < lv.count[1]; ++j)
      for (int i = 0; i < lv.count[0]; ++i) {
        const int n[3] = {i, j, k};
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::max(0, n[a] * lv.size - lv.apron);
          hi[a] = std::min(vol->dim(a) - 1, (n[a] + 1) * lv.size + lv.apron);
        }
        T mn = std::numeric_limits<T>::max(), mx = std::numeric_limits<T>::lowest();
        bool nan = false;
        for (int z = lo[2]; z <= hi[2]; ++z)
          for (int y = lo[1]; y <= hi[1]; ++y)
            for (int x = lo[0]; x <= hi[0]; ++x) {
              const T v = vox[size_t(x + nx * (y + ny * z))];
              nan |= v != v;
              if (v == v) mn = std::min(mn, v), mx = std::max(mx, v);
            }
        const auto r = map.range(0, size_t(i + j * lv.strideY + k * lv.strideZ));
        if (nan) {  // a NaN makes the range everything
          ASSERT_EQ(r.lo, -std::numeric_limits<T>::infinity());
          ASSERT_EQ(r.hi, std::numeric_limits<T>::infinity());
        } else {
          ASSERT_EQ(r.lo, mn) << "threads " << threads << " node " << i << "," << j << "," << k;
          ASSERT_EQ(r.hi, mx) << "threads " << threads << " node " << i << "," << j << "," << k;
        }
      }
}

TEST(MinMaxMap, FinestLevelIsExactForAnyThreadCount) {
  std::mt19937 rng(19);
  for (int trial = 0; trial < 8; ++trial)
    for (int threads : {1, 2, 3, 7}) {
      expectExactFinestLevel<int16_t>(rng, ISC_VOXEL_INT16, threads);
      expectExactFinestLevel<float>(rng, ISC_VOXEL_FLOAT32, threads);
    }
}

TEST(MinMaxMap, SegmentsStayInsideTheWidenedBox) {
  // The geometric half of the derivation in docs/minmax.md: a segment of
  // length s <= 2a - 1/32 around a midpoint in node n's core box lies in
  // the widened box, for any unit direction.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int node : {2, 4, 8, 16})
    for (int apron : {1, 2, 4, 8}) {
      const float s = std::floor((2.0f * apron - 1.0f / 32.0f) / 1.0f);
      for (int trial = 0; trial < 2000; ++trial) {
        float d[3] = {u(rng), u(rng), u(rng)};
        if (trial % 7 == 0) d[trial % 3] = 0.0f, d[(trial + 1) % 3] = 0.0f;
        const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (len == 0.0f) continue;
        for (float& c : d) c /= len;
        for (int a = 0; a < 3; ++a) {
          const float m = node * 3.0f + node * 0.5f * (u(rng) + 1.0f);
          const float lo = node * 3.0f - apron, hi = node * 4.0f + apron;
          for (float t : {-0.5f * s, 0.5f * s}) {
            const float x = m + t * d[a];
            ASSERT_GE(x, lo + 1.0f / 64.0f - 1e-6f);
            ASSERT_LE(x, hi - 1.0f / 64.0f + 1e-6f);
          }
        }
      }
    }
}

// activeBounds: every cell whose corners lie on both sides of the isovalue
// lies inside the box (so nothing outside it can be crossed), the box cuts
// these sparse volumes, the chunks may be handed out in any order, and an
// isovalue no voxel reaches has no box at all.
TEST(MinMaxMap, ActiveBoundsHoldEveryStraddlingCell) {
  std::mt19937 rng(11);
  int cut = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const int n[3] = {20 + int(rng() % 50), 20 + int(rng() % 50), 20 + int(rng() % 50)};
    int b0[3], b1[3];  // a random box of noise in a zero background
    for (int a = 0; a < 3; ++a) {
      b0[a] = int(rng() % uint32_t(n[a] - 4));
      b1[a] = b0[a] + 1 + int(rng() % uint32_t(std::min(12, n[a] - b0[a] - 1)));
    }
    std::vector<uint8_t> vox(size_t(n[0]) * n[1] * n[2], 0);
    auto at = [&](int i, int j, int k) -> uint8_t& {
      return vox[(size_t(k) * n[1] + j) * n[0] + i];
    };
    for (int k = b0[2]; k <= b1[2]; ++k)
      for (int j = b0[1]; j <= b1[1]; ++j)
        for (int i = b0[0]; i <= b1[0]; ++i) at(i, j, k) = uint8_t(rng() % 256);
    const auto vol = test::makeVolume(vox.data(), ISC_VOXEL_UINT8, n[0], n[1], n[2]);
    const int node = 2 + int(rng() % 7);
    const MinMaxMap& map =
        vol->minMaxMap(MinMaxKey::forTraversal(node, 0.0f, 1.0f, vol->dims()));
    const LevelStack<uint8_t> levels = makeLevelStack<uint8_t>(map, 1.0f);
    TraceParams p;
    const float iso = float(20 + rng() % 200);
    p.setIsovalues(&iso, 1, 0.0f);
    double lo[3], hi[3], lo2[3], hi2[3];
    const bool any = activeBounds(levels, p, lo, hi, [](int c, auto&& f) { f(0, c); });
    const bool any2 = activeBounds(levels, p, lo2, hi2, [](int c, auto&& f) {
      for (int i = c - 1; i >= 0; --i) f(i, i + 1);
    });
    ASSERT_EQ(any, any2);
    int straddling = 0;
    for (int k = 0; k + 1 < n[2]; ++k)
      for (int j = 0; j + 1 < n[1]; ++j)
        for (int i = 0; i + 1 < n[0]; ++i) {
          int above = 0;
          for (int q = 0; q < 8; ++q)
            above += at(i + (q & 1), j + (q >> 1 & 1), k + (q >> 2)) >= iso;
          if (above == 0 || above == 8) continue;
          ++straddling;
          ASSERT_TRUE(any) << "trial " << trial;
          const int c[3] = {i, j, k};
          for (int a = 0; a < 3; ++a) {
            ASSERT_LE(lo[a], c[a] - 1.0) << "trial " << trial << " axis " << a;
            ASSERT_GE(hi[a], c[a] + 2.0) << "trial " << trial << " axis " << a;
          }
        }
    if (!any) continue;
    bool cuts = false;
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(lo[a], lo2[a]);
      EXPECT_EQ(hi[a], hi2[a]);
      cuts |= lo[a] > 0.0 || hi[a] < n[a] - 1.0;
    }
    cut += cuts && straddling > 0;
  }
  EXPECT_GE(cut, 15) << "the box should cut most of these volumes";
  // No voxel reaches 255.5: no node holds it, so no box.
  const std::vector<uint8_t> flat(16 * 16 * 16, 200);
  const auto vol = test::makeVolume(flat.data(), ISC_VOXEL_UINT8, 16, 16, 16);
  const MinMaxMap& map = vol->minMaxMap(MinMaxKey::forTraversal(4, 0.0f, 1.0f, vol->dims()));
  const LevelStack<uint8_t> levels = makeLevelStack<uint8_t>(map, 1.0f);
  TraceParams p;
  const float iso = 255.5f;
  p.setIsovalues(&iso, 1, 0.0f);
  double lo[3], hi[3];
  EXPECT_FALSE(activeBounds(levels, p, lo, hi, [](int c, auto&& f) { f(0, c); }));
}

TEST(MinMaxMap, MemoryIsCountedByTheVolume) {
  std::mt19937 rng(3);
  const std::vector<uint8_t> vox = test::randomVoxels(rng, 64, 64, 64);
  const auto vol = test::makeVolume(vox.data(), ISC_VOXEL_UINT8, 64, 64, 64);
  const uint64_t before = vol->memoryBytes();
  const MinMaxMap& map =
      vol->minMaxMap(MinMaxKey::forTraversal(8, 0.0f, 1.0f, vol->dims()));
  EXPECT_EQ(vol->memoryBytes(), before + map.memoryBytes());
  // Asking again returns the same map without building another.
  const MinMaxMap& again =
      vol->minMaxMap(MinMaxKey::forTraversal(8, 0.0f, 1.0f, vol->dims()));
  EXPECT_EQ(&map, &again);
  EXPECT_EQ(vol->memoryBytes(), before + map.memoryBytes());
  // uint8 at node 8: 2 bytes per 512 cells, well under 3% of the voxels.
  EXPECT_LT(double(map.memoryBytes()), 0.03 * 64 * 64 * 64 + 1024);
}

}  // namespace
}  // namespace isc
