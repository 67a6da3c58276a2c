/// \file test_trace.cpp
/// \brief Box clipping and traversal internals: brute force and min-max
/// skipping agree sample for sample on random volumes and rays.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "trace/ray.h"
#include "trace/traverse.h"
#include "unit_util.h"

namespace isc {
namespace {

TEST(Ray, ClipsAxisAlignedAndDegenerateRays) {
  const int dims[3] = {10, 5, 1};
  Ray r{{-3.0, 2.0, 0.0}, {1.0, 0.0, 0.0}, 0, 0, 0, 0};
  ASSERT_TRUE(clipToBox(r, dims, 0.0, 100.0));
  EXPECT_DOUBLE_EQ(r.tEnter, 3.0);
  EXPECT_DOUBLE_EQ(r.tExit, 12.0);
  Ray off{{-3.0, 2.0, 0.5}, {1.0, 0.0, 0.0}, 0, 0, 0, 0};  // z outside [0,0]
  EXPECT_FALSE(clipToBox(off, dims, 0.0, 100.0));
  Ray edge{{-3.0, 4.0, 0.0}, {1.0, 0.0, 0.0}, 0, 0, 0, 0};  // on the y = 4 face
  EXPECT_TRUE(clipToBox(edge, dims, 0.0, 100.0));
  Ray shortRay{{-3.0, 2.0, 0.0}, {1.0, 0.0, 0.0}, 0, 0, 0, 0};
  EXPECT_FALSE(clipToBox(shortRay, dims, 0.0, 2.0));
}

TEST(Traverse, MinMaxFindsExactlyWhatBruteForceFinds) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int hits = 0, rays = 0, multiLevel = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int nx = 8 + int(rng() % 40), ny = 8 + int(rng() % 40),
              nz = 8 + int(rng() % 40);
    const std::vector<uint8_t> vox = test::randomVoxels(rng, nx, ny, nz);
    const auto vol = test::makeVolume(vox.data(), ISC_VOXEL_UINT8, nx, ny, nz);
    const float step = (trial % 3 == 0) ? 0.5f : (trial % 3 == 1 ? 1.0f : 1.7f);
    const int node = 2 + int(rng() % 10);
    const MinMaxMap& map =
        vol->minMaxMap(MinMaxKey::forTraversal(node, 0.0f, step, vol->dims()));
    LevelStack<uint8_t> levels = makeLevelStack<uint8_t>(map, step);
    const Sampler<uint8_t> S(*vol);
    for (isc_intersect mode : {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR,
                               ISC_INTERSECT_SECANT, ISC_INTERSECT_EXACT}) {
      TraceParams p;
      const float iso = float(60 + rng() % 140);
      p.setIsovalues(&iso, 1, 0.0f);
      p.step = step;
      p.secantSteps = 2;
      p.mode = mode;
      for (int n = 0; n < 200; ++n) {
        Ray r;
        double d[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
        if (n % 9 == 0) d[n % 3] = 0.0;
        if (n % 13 == 0) d[(n + 1) % 3] = 0.0;
        const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (len == 0.0) continue;
        for (int a = 0; a < 3; ++a) {
          r.d[a] = d[a] / len;
          r.o[a] = u(rng) * vol->dim(a) - 2.0 * vol->dim(a) * r.d[a];
        }
        if (!clipToBox(r, vol->dims(), 0.0, 1e9)) continue;
        ++rays;
        TraceCounters c1;
        double t1 = -1.0;
        const bool h1 = mode == ISC_INTERSECT_EXACT
                            ? traceExact<uint8_t>(S, r, nullptr, p, c1, t1)
                            : traceSampled<uint8_t>(S, r, nullptr, p, c1, t1);
        hits += h1 ? 1 : 0;
        // Whatever level a whole ray starts at and climbs to at most
        // (chooseTopLevel's choices).
        for (int top = 1; top <= levels.count; ++top) {
          for (levels.top = top, levels.climbTop = top; levels.climbTop <= levels.count;
               ++levels.climbTop) {
            TraceCounters c2;
            double t2 = -1.0;
            const bool h2 = mode == ISC_INTERSECT_EXACT
                                ? traceExact<uint8_t>(S, r, &levels, p, c2, t2)
                                : traceSampled<uint8_t>(S, r, &levels, p, c2, t2);
            ASSERT_EQ(h1, h2) << "trial " << trial << " mode " << mode << " ray " << n
                              << " top " << levels.top << " climb " << levels.climbTop;
            if (h1) {
              ASSERT_EQ(t1, t2) << "trial " << trial << " mode " << mode;
            }
          }
        }
        multiLevel += levels.count > 1 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(hits, rays / 10);
  EXPECT_GT(multiLevel, rays / 2);  // the start levels were exercised
}

// A search from a bounding surface that starts inside a solid (its first
// lattice point at another level than the entry's) has skipped a crossing:
// it searches again from the entry and finds what a search from there
// finds, with and without min-max skipping, in the sampled modes (levels
// at lattice points) and in exact mode (the field at the start, in double)
// (docs/bsurf.md, "A start inside a solid").
TEST(Traverse, StartInsideASolidSearchesFromTheEntry) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int inside = 0, before = 0;
  TraceCounters c;
  for (int trial = 0; trial < 30; ++trial) {
    const int nx = 8 + int(rng() % 30), ny = 8 + int(rng() % 30), nz = 8 + int(rng() % 30);
    const std::vector<uint8_t> vox = test::randomVoxels(rng, nx, ny, nz);
    const auto vol = test::makeVolume(vox.data(), ISC_VOXEL_UINT8, nx, ny, nz);
    const float step = trial % 2 == 0 ? 0.5f : 1.3f;
    const MinMaxMap& map = vol->minMaxMap(
        MinMaxKey::forTraversal(2 + int(rng() % 6), 0.0f, step, vol->dims()));
    LevelStack<uint8_t> levels = makeLevelStack<uint8_t>(map, step);
    const Sampler<uint8_t> S(*vol);
    TraceParams p;
    const float iso[2] = {float(60 + rng() % 60), float(130 + rng() % 60)};
    p.setIsovalues(iso, 1 + trial % 2, 0.0f);
    p.step = step;
    const isc_intersect modes[3] = {ISC_INTERSECT_SAMPLE, ISC_INTERSECT_LINEAR,
                                    ISC_INTERSECT_EXACT};
    p.mode = modes[trial % 3];
    const bool exact = p.mode == ISC_INTERSECT_EXACT;
    auto trace = [&](const Ray& ray, const LevelStack<uint8_t>* l, double& t) {
      return exact ? traceExact<uint8_t>(S, ray, l, p, c, t)
                   : traceSampled<uint8_t>(S, ray, l, p, c, t);
    };
    for (int n = 0; n < 300; ++n) {
      Ray r;
      double d[3] = {u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (int a = 0; a < 3; ++a) {
        r.d[a] = d[a] / len;
        r.o[a] = u(rng) * vol->dim(a) - 2.0 * vol->dim(a) * r.d[a];
      }
      if (!clipToBox(r, vol->dims(), 0.0, 1e9)) continue;
      double tRef = -1.0;
      if (!trace(r, nullptr, tRef)) continue;
      // A start anywhere on the ray, as a bounding surface may put it.
      Ray s = r;
      s.tStart = r.tEnter + u(rng) * (r.tExit - r.tEnter);
      s.nearSurface = true;
      const Lattice lat(s, step);
      if (lat.kFirst == 0) continue;
      auto levelAt = [&](int32_t k) {
        const float t = lat.tAt(k);
        return p.levelOf(
            S(lat.o[0] + t * lat.d[0], lat.o[1] + t * lat.d[1], lat.o[2] + t * lat.d[2]));
      };
      auto exactLevelAt = [&](double t) {
        return p.levelOfExact(fieldAt(S.g, S.cellMax, s, t));
      };
      const bool startInside = exact ? exactLevelAt(s.tStart) != exactLevelAt(s.tEnter)
                                     : levelAt(lat.kFirst) != levelAt(0);
      // Exact mode's walk examines the start's whole cell: a crossing in
      // it is found from any start there.
      const bool startBefore = exact ? tRef > s.tStart + 1.0
                                     : float(tRef) > lat.tAt(lat.kFirst) + step;
      if (!startInside && !startBefore) continue;  // a crossing skipped unseen: no claim
      (startInside ? inside : before) += 1;
      double tStep = -1.0, tSkip = -1.0;
      ASSERT_TRUE(trace(s, nullptr, tStep))
          << "trial " << trial << " ray " << n;
      EXPECT_EQ(tStep, tRef) << "trial " << trial << " ray " << n;
      for (int top = 1; top <= levels.count; ++top) {
        levels.top = levels.climbTop = top;
        ASSERT_TRUE(trace(s, &levels, tSkip))
            << "trial " << trial << " ray " << n << " top " << top;
        EXPECT_EQ(tSkip, tRef) << "trial " << trial << " ray " << n << " top " << top;
      }
    }
  }
  EXPECT_GT(inside, 200);  // both kinds of start were exercised
  EXPECT_GT(before, 200);
}

}  // namespace
}  // namespace isc
