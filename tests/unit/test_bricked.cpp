/// \file test_bricked.cpp
/// \brief The bricked copies (any brick size) read exactly the voxels and
/// samples the strided source gives: bit for bit, at random points,
/// boundary planes and outside, for odd dims, padded and permuted strides
/// and all four voxel types; traversals on them agree exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "trace/bricked_sampler.h"
#include "trace/ray.h"
#include "trace/traverse.h"
#include "volume/bricked.h"
#include "volume/volume.h"

namespace isc {
namespace {

uint32_t bitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

/// A strided volume of type T: axis order permuted by `perm` (perm[0] is
/// the fastest axis in memory) and every row/slice padded by `pad` voxels.
template <class T>
struct StridedSource {
  std::vector<unsigned char> bytes;
  isc_volume_desc desc;
};

template <class T>
isc_voxel_type typeOf();
template <> isc_voxel_type typeOf<uint8_t>() { return ISC_VOXEL_UINT8; }
template <> isc_voxel_type typeOf<int16_t>() { return ISC_VOXEL_INT16; }
template <> isc_voxel_type typeOf<uint16_t>() { return ISC_VOXEL_UINT16; }
template <> isc_voxel_type typeOf<float>() { return ISC_VOXEL_FLOAT32; }

template <class T>
T randomValue(std::mt19937& rng) {
  if constexpr (std::is_same_v<T, float>) {
    std::uniform_real_distribution<float> u(-3000.0f, 3000.0f);
    return u(rng);
  } else {
    std::uniform_int_distribution<int64_t> u(std::numeric_limits<T>::lowest(),
                                             std::numeric_limits<T>::max());
    return T(u(rng));
  }
}

template <class T>
StridedSource<T> makeSource(std::mt19937& rng, const int n[3],
                            const int perm[3], int pad) {
  StridedSource<T> s;
  int64_t strides[3];
  int64_t step = sizeof(T);
  for (int q = 0; q < 3; ++q) {
    const int a = perm[q];
    strides[a] = step;
    step *= int64_t(n[a] + pad);
  }
  s.bytes.assign(size_t(step), 0xAB);
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const T v = randomValue<T>(rng);
        std::memcpy(&s.bytes[size_t(i * strides[0] + j * strides[1] +
                                    k * strides[2])],
                    &v, sizeof(T));
      }
  initVolumeDesc(s.desc);
  s.desc.type = typeOf<T>();
  s.desc.data = s.bytes.data();
  s.desc.data_bytes = s.bytes.size();
  for (int a = 0; a < 3; ++a) {
    s.desc.dims[a] = uint64_t(n[a]);
    s.desc.strides[a] = strides[a];
  }
  return s;
}

/// Points: uniform over the domain widened by 1.5 voxels, the boundary
/// planes 0 and n-1 exactly, lattice points, and a hair either side.
std::vector<v4f> testPoints(std::mt19937& rng, const int n[3], int count) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<v4f> pts;
  for (int c = 0; c < count; ++c) {
    v4f p = {};
    for (int a = 0; a < 3; ++a) {
      const float hi = float(n[a] - 1);
      switch ((c + a * 7) % 6) {
        case 0: p[a] = 0.0f; break;
        case 1: p[a] = hi; break;
        case 2: p[a] = float(int(u(rng) * float(n[a]))); break;
        case 3: p[a] = std::nextafter(hi, 1e9f) * (u(rng) < 0.5f ? 1.0f : -0.0f); break;
        default: p[a] = -1.5f + u(rng) * (hi + 3.0f); break;
      }
    }
    pts.push_back(p);
  }
  return pts;
}

template <class T, class Smp>
void expectSameAsSampler(const Volume& vol, const Smp& B, std::mt19937& rng,
                         const char* what) {
  const Sampler<T> S(vol);
  const int n[3] = {vol.dim(0), vol.dim(1), vol.dim(2)};
  for (const v4f& p : testPoints(rng, n, 400)) {
    ASSERT_EQ(bitsOf(S.at(p)), bitsOf(B.at(p)))
        << what << " at (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
    ASSERT_EQ(bitsOf(S(p[0], p[1], p[2])), bitsOf(B(p[0], p[1], p[2])));
  }
  // Every voxel through the corner fetch CellWalk uses (per-axis offsets).
  auto fetch = [](const auto& g, int i, int j, int k) {
    return g.atOffset(g.offset(0, i) + g.offset(1, j) + g.offset(2, k));
  };
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        const float a = fetch(S.g, i, j, k);
        const float b = fetch(B.g, i, j, k);
        ASSERT_EQ(bitsOf(a), bitsOf(b)) << what << " voxel " << i << "," << j
                                        << "," << k;
        ASSERT_EQ(bitsOf(b), bitsOf(B.g.at(i, j, k)));
      }
  for (int a = 0; a < 3; ++a) ASSERT_EQ(S.cellMax[a], B.cellMax[a]);
}

template <class T>
void checkType(uint32_t seed) {
  std::mt19937 rng(seed);
  const int dimsList[][3] = {{1, 1, 1},   {2, 1, 1},  {1, 3, 2},  {3, 3, 3},
                             {2, 2, 9},   {5, 1, 7},  {8, 8, 8},  {9, 9, 9},
                             {17, 6, 5},  {16, 17, 15}, {33, 2, 19}, {4, 31, 3}};
  const int perms[][3] = {{0, 1, 2}, {2, 0, 1}, {1, 2, 0}};
  int variant = 0;
  for (const auto& n : dimsList) {
    for (int pv = 0; pv < 2; ++pv, ++variant) {
      const StridedSource<T> src =
          makeSource<T>(rng, n, perms[variant % 3], pv ? 3 : 0);
      const auto vol = Volume::create(src.desc);
      for (int B : {1, 2, 4, 8, 16}) {
        const BrickedVolume& b = vol->bricked(BrickSpec{B});
        SCOPED_TRACE(testing::Message() << "dims " << n[0] << "x" << n[1] << "x"
                                        << n[2] << " B " << B << " pad " << pv);
        expectSameAsSampler<T>(*vol, BrickedSampler<T>(*vol, b), rng, "bricked");
      }
    }
  }
}

TEST(Bricked, Uint8SamplesAndCornersAreBitIdentical) { checkType<uint8_t>(1); }
TEST(Bricked, Int16SamplesAndCornersAreBitIdentical) { checkType<int16_t>(2); }
TEST(Bricked, Uint16SamplesAndCornersAreBitIdentical) { checkType<uint16_t>(3); }
TEST(Bricked, Float32SamplesAndCornersAreBitIdentical) { checkType<float>(4); }

TEST(Bricked, MemoryIsCountedAndLayoutsHaveTheExpectedSize) {
  std::mt19937 rng(9);
  const int n[3] = {37, 20, 11}, perm[3] = {0, 1, 2};
  const StridedSource<int16_t> src = makeSource<int16_t>(rng, n, perm, 0);
  const auto vol = Volume::create(src.desc);
  const uint64_t before = vol->memoryBytes();
  // ceil(n/8) bricks of 8^3 voxels per axis, padded at the upper faces.
  const BrickedVolume& p = vol->bricked(BrickSpec{8});
  EXPECT_EQ(p.bricks(0), 5);
  EXPECT_EQ(p.bricks(1), 3);
  EXPECT_EQ(p.bricks(2), 2);
  EXPECT_EQ(p.brickExtent(2), 8);
  const uint64_t padded = uint64_t(40 * 24 * 16) * 2;
  EXPECT_GE(p.memoryBytes(), padded);
  EXPECT_LT(p.memoryBytes(), padded + 4096);  // + tables and alignment
  EXPECT_EQ(vol->memoryBytes(), before + p.memoryBytes());
  // A second request returns the cached copy and allocates nothing.
  EXPECT_EQ(&vol->bricked(BrickSpec{8}), &p);
  EXPECT_EQ(vol->memoryBytes(), before + p.memoryBytes());
  // A brick larger than an axis shrinks to it.
  const BrickedVolume& q = vol->bricked(BrickSpec{16});
  EXPECT_EQ(q.brickExtent(2), 11);
  EXPECT_EQ(q.bricks(2), 1);
}

/// Whole traversals (sampled with and without skipping, exact) give the
/// same hits and t through the bricked copy as through the source.
template <class Smp>
void expectSameTraces(const Volume& vol, const Smp& B, std::mt19937& rng) {
  const Sampler<uint8_t> S(vol);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const float step = 0.7f;
  const MinMaxMap& map =
      vol.minMaxMap(MinMaxKey::forTraversal(4, 0.0f, step, vol.dims()));
  const LevelStack<uint8_t> levels = makeLevelStack<uint8_t>(map, step);
  int hits = 0;
  for (isc_intersect mode :
       {ISC_INTERSECT_LINEAR, ISC_INTERSECT_SECANT, ISC_INTERSECT_EXACT}) {
    TraceParams p;
    const float iso = 127.5f;
    p.setIsovalues(&iso, 1, 0.0f);
    p.step = step;
    p.secantSteps = 2;
    p.mode = mode;
    for (int n = 0; n < 300; ++n) {
      Ray r;
      double d[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
      if (n % 7 == 0) d[n % 3] = 0.0;
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int a = 0; a < 3; ++a) {
        r.d[a] = d[a] / len;
        r.o[a] = u(rng) * vol.dim(a) - 2.0 * vol.dim(a) * r.d[a];
      }
      if (!clipToBox(r, vol.dims(), 0.0, 1e9)) continue;
      for (const LevelStack<uint8_t>* L : {(const LevelStack<uint8_t>*)nullptr, &levels}) {
        TraceCounters c1, c2;
        double t1 = -1.0, t2 = -1.0;
        bool h1, h2;
        if (mode == ISC_INTERSECT_EXACT) {
          h1 = traceExact<uint8_t>(S, r, L, p, c1, t1);
          h2 = traceExact<uint8_t>(B, r, L, p, c2, t2);
        } else {
          h1 = traceSampled<uint8_t>(S, r, L, p, c1, t1);
          h2 = traceSampled<uint8_t>(B, r, L, p, c2, t2);
        }
        ASSERT_EQ(h1, h2);
        ASSERT_EQ(t1, t2);
        ASSERT_EQ(c1.samples, c2.samples);
        ASSERT_EQ(c1.cells, c2.cells);
        hits += h1;
      }
    }
  }
  EXPECT_GT(hits, 100);
}

TEST(Bricked, TraversalsAgreeExactlyWithTheSource) {
  std::mt19937 rng(11);
  const int n[3] = {29, 18, 23}, perm[3] = {1, 0, 2};
  const StridedSource<uint8_t> src = makeSource<uint8_t>(rng, n, perm, 2);
  const auto vol = Volume::create(src.desc);
  for (int B : {4, 8}) {
    expectSameTraces(*vol, BrickedSampler<uint8_t>(*vol, vol->bricked({B})), rng);
  }
}

}  // namespace
}  // namespace isc
