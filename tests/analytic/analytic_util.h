/**
 * \file analytic_util.h
 * \brief Comparing a library frame with the reference tracer, pixel by pixel.
 *
 * Depth differences are converted to voxels travelled along the pixel's ray
 * (index space): (depth_lib - depth_ref) / (d depth / d t). A mask mismatch
 * (one hits, the other does not, or both hit at clearly different depths) is
 * excused only when it is explained by a measured property of the reference
 * ray:
 *  - grazing: the ray passes within `graze_eps` voxel of touching the
 *    isosurface tangentially (RefHit::clearance), where a perturbation of
 *    that size (float rounding) flips the answer;
 *  - short chord (sampled modes only): the ray is inside the surface for
 *    less than `min_chord` voxels, which equally spaced samples may step
 *    over.
 * Rays whose box entry is already inside the surface are counted apart
 * (the header does not say whether the entry counts as a hit).
 */
#ifndef ISC_TEST_ANALYTIC_UTIL_H
#define ISC_TEST_ANALYTIC_UTIL_H

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "capi_util.h"
#include "reference_tracer.h"

namespace isct {

struct CompareOptions {
  double depth_tol = 1e-3;   ///< voxels along the ray, for pixels both hit
  double graze_eps = 1e-3;   ///< voxels
  double min_chord = 0;      ///< sampled modes: step (+ a little)
  /** When >= 0: only pixels whose ray meets the surface at
   *  |cos(angle to the normal)| >= this are held to depth_tol (sampled
   *  modes near silhouettes); the others are only measured. */
  double min_cos = -1;
  bool skip_starts_inside = true;
  int max_report = 8;
};

struct CompareResult {
  int pixels = 0, ref_hits = 0, lib_hits = 0, both = 0;
  int starts_inside = 0;
  int mask_mismatch = 0, mask_excused = 0;
  int depth_violations = 0, depth_excused = 0;
  int held = 0;           ///< pixels held to depth_tol
  double max_err = 0;     ///< over held pixels, |voxels|
  double sum_err = 0;
  double max_err_all = 0; ///< over all both-hit pixels
  double sum_err_all = 0;
  std::vector<std::string> reports;

  double meanErr() const { return held ? sum_err / held : 0; }
  double meanErrAll() const { return both ? sum_err_all / both : 0; }
  int violations() const { return mask_mismatch + depth_violations; }
  std::string summary() const {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "pixels %d, ref hits %d, lib hits %d, both %d, starts-inside %d | "
                  "mask mismatches %d (+%d excused) | depth: held %d, max %.3g mean %.3g "
                  "voxel; all both-hit max %.3g mean %.3g; violations %d (+%d excused)",
                  pixels, ref_hits, lib_hits, both, starts_inside, mask_mismatch,
                  mask_excused, held, max_err, meanErr(), max_err_all, meanErrAll(),
                  depth_violations, depth_excused);
    return buf;
  }
};

/** `frame` must be an ISC_DEPTH_EYE render, rows top-down. */
inline CompareResult compareWithReference(const ReferenceTracer &tracer, const RefCamera &cam,
                                          double iso, const Frame &frame,
                                          const CompareOptions &opt) {
  CompareResult r;
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x) {
      RefRay ray = tracer.pixelRay(cam, x, row);
      RefHit ref = tracer.trace(cam, ray, iso);
      float d = frame.depthAt(x, row);
      bool lib = std::isfinite(d);
      ++r.pixels;
      if (ref.box_hit && ref.starts_inside && opt.skip_starts_inside) {
        ++r.starts_inside;
        continue;
      }
      r.ref_hits += ref.hit;
      r.lib_hits += lib;
      bool grazing = ref.clearance < opt.graze_eps;
      auto report = [&](const char *what, double err) {
        if (static_cast<int>(r.reports.size()) >= opt.max_report) return;
        std::ostringstream s;
        s.precision(9);
        s << what << " at pixel (" << x << "," << row << "): lib depth " << d << ", ref depth "
          << ref.depth << " (hit " << ref.hit << ", t " << ref.t << ", next " << ref.t_next
          << ", clearance " << ref.clearance << ", p_index " << ref.p_index.x << ","
          << ref.p_index.y << "," << ref.p_index.z << ")";
        if (std::isfinite(err)) s << ", error " << err << " voxel";
        r.reports.push_back(s.str());
      };
      if (lib != ref.hit) {
        bool shortChord = ref.hit && !lib && (ref.t_next - ref.t) < opt.min_chord;
        if (grazing || shortChord) {
          ++r.mask_excused;
        } else {
          ++r.mask_mismatch;
          report(lib ? "library hit, reference miss" : "library miss, reference hit", NAN);
        }
        continue;
      }
      if (!lib) continue;
      ++r.both;
      double err = (static_cast<double>(d) - ref.depth) / ref.ddepth_dt;
      double a = std::fabs(err);
      r.max_err_all = std::max(r.max_err_all, a);
      r.sum_err_all += a;
      bool held = true;
      if (opt.min_cos >= 0) {
        Vec3 g = tracer.gradient(ref.p_index);
        double gl = length(g);
        double c = gl > 0 ? std::fabs(dot(g, ray.d)) / gl : 0;
        held = c >= opt.min_cos;
      }
      if (!held) continue;
      ++r.held;
      r.max_err = std::max(r.max_err, a);
      r.sum_err += a;
      if (a > opt.depth_tol) {
        if (grazing) {
          ++r.depth_excused;
        } else {
          ++r.depth_violations;
          report("depth differs", err);
        }
      }
    }
  return r;
}

/** Frame statistics that must hold for any frame. */
inline void expectConsistentStats(const Frame &f) {
  uint64_t hits = 0;
  for (float d : f.depth) hits += std::isfinite(d) ? 1 : 0;
  EXPECT_EQ(f.stats.rays_cast + f.stats.rays_ruled_out, uint64_t(f.width) * f.height)
      << "rays_cast + rays_ruled_out must cover the viewport";
  EXPECT_EQ(f.stats.rays_hit, hits) << "rays_hit must count the pixels with a finite depth";
}

}  // namespace isct

#endif
