/**
 * \file reference_tracer.cpp
 * \brief The oracle: see reference_tracer.h. Simple and obviously correct
 *        before fast.
 */
#include "reference_tracer.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace isct {

namespace {
const double kInf = std::numeric_limits<double>::infinity();

int clampCell(double coord, int n) {
  int hi = std::max(n - 2, 0);
  double f = std::floor(coord);
  if (!(f >= 0)) return 0;  // also NaN
  if (f > hi) return hi;
  return static_cast<int>(f);
}
}  // namespace

void RefVolume::fill(const std::function<double(int, int, int)> &f) {
  values.assign(static_cast<size_t>(dims[0]) * dims[1] * dims[2], 0.0);
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
        values[static_cast<size_t>(i) +
               static_cast<size_t>(dims[0]) * (j + static_cast<size_t>(dims[1]) * k)] =
            f(i, j, k);
}

ReferenceTracer::ReferenceTracer(RefVolume volume, int substeps)
    : mVol(std::move(volume)), mSubsteps(std::max(substeps, 2)) {
  if (!invert(mVol.index_to_world, &mWorldToIndex)) mWorldToIndex = Mat4::identity();
}

void ReferenceTracer::loadCell(int ci, int cj, int ck, Cell *cell) const {
  const int *n = mVol.dims;
  cell->base[0] = ci;
  cell->base[1] = cj;
  cell->base[2] = ck;
  cell->vmin = kInf;
  cell->vmax = -kInf;
  for (int b = 0; b < 8; ++b) {
    int i = std::min(ci + (b & 1), n[0] - 1);
    int j = std::min(cj + ((b >> 1) & 1), n[1] - 1);
    int k = std::min(ck + ((b >> 2) & 1), n[2] - 1);
    double v = mVol.at(i, j, k);
    cell->c[b] = v;
    cell->vmin = std::min(cell->vmin, v);
    cell->vmax = std::max(cell->vmax, v);
  }
}

double ReferenceTracer::evalCell(const Cell &cell, Vec3 p, Vec3 *grad) {
  double u = p.x - cell.base[0], v = p.y - cell.base[1], w = p.z - cell.base[2];
  const double *c = cell.c;
  // Along x first, then y, then z.
  double c00 = c[0] + u * (c[1] - c[0]);
  double c10 = c[2] + u * (c[3] - c[2]);
  double c01 = c[4] + u * (c[5] - c[4]);
  double c11 = c[6] + u * (c[7] - c[6]);
  double c0 = c00 + v * (c10 - c00);
  double c1 = c01 + v * (c11 - c01);
  if (grad) {
    double dx00 = c[1] - c[0], dx10 = c[3] - c[2], dx01 = c[5] - c[4], dx11 = c[7] - c[6];
    double dx0 = dx00 + v * (dx10 - dx00), dx1 = dx01 + v * (dx11 - dx01);
    grad->x = dx0 + w * (dx1 - dx0);
    double dy0 = c10 - c00, dy1 = c11 - c01;
    grad->y = dy0 + w * (dy1 - dy0);
    grad->z = c1 - c0;
  }
  return c0 + w * (c1 - c0);
}

double ReferenceTracer::field(Vec3 p) const {
  Cell cell;
  loadCell(clampCell(p.x, mVol.dims[0]), clampCell(p.y, mVol.dims[1]),
           clampCell(p.z, mVol.dims[2]), &cell);
  return evalCell(cell, p, nullptr);
}

Vec3 ReferenceTracer::gradient(Vec3 p) const {
  Cell cell;
  loadCell(clampCell(p.x, mVol.dims[0]), clampCell(p.y, mVol.dims[1]),
           clampCell(p.z, mVol.dims[2]), &cell);
  Vec3 g;
  evalCell(cell, p, &g);
  return g;
}

double ReferenceTracer::eyeDepth(const RefCamera &cam, Vec3 p_index) const {
  Vec3 w = transformPoint(mVol.index_to_world, p_index);
  Vec3 e = transformPoint(cam.view, w);
  return -e.z;
}

RefRay ReferenceTracer::windowRay(const RefCamera &cam, double wx, double wy) const {
  RefRay ray;
  Mat4 inv;
  if (!invert(cam.proj * cam.view, &inv)) return ray;
  double nx = 2.0 * wx / cam.width - 1.0, ny = 2.0 * wy / cam.height - 1.0;
  Vec3 pn = transformPoint(inv, {nx, ny, -1.0});
  Vec3 pf = transformPoint(inv, {nx, ny, +1.0});
  Vec3 qn = transformPoint(mWorldToIndex, pn);
  Vec3 qf = transformPoint(mWorldToIndex, pf);
  Vec3 d = qf - qn;
  double len = length(d);
  if (!(len > 0)) return ray;
  ray.o = qn;
  ray.d = d * (1.0 / len);
  ray.t_near_far = len;
  // Slab clipping against [0, n-1]^3 (closed) and the near..far segment.
  double t0 = 0, t1 = len;
  for (int a = 0; a < 3; ++a) {
    double lo = 0, hi = mVol.dims[a] - 1;
    if (ray.d[a] == 0) {
      if (ray.o[a] < lo || ray.o[a] > hi) return ray;
      continue;
    }
    double ta = (lo - ray.o[a]) / ray.d[a], tb = (hi - ray.o[a]) / ray.d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1)) return ray;
  ray.box_hit = true;
  ray.t_enter = t0;
  ray.t_exit = t1;
  return ray;
}

RefRay ReferenceTracer::pixelRay(const RefCamera &cam, int x, int row,
                                 bool bottom_up) const {
  int wy = bottom_up ? row : cam.height - 1 - row;
  return windowRay(cam, x + 0.5, wy + 0.5);
}

RefHit ReferenceTracer::trace(const RefCamera &cam, const RefRay &ray, double iso) const {
  RefHit h;
  h.box_hit = ray.box_hit;
  if (!ray.box_hit) return h;
  {
    Mat4 vm = cam.view * mVol.index_to_world;
    Vec3 dd = transformDir(vm, ray.d);
    h.ddepth_dt = -dd.z;
  }
  const Vec3 o = ray.o, d = ray.d;
  // Every cell boundary crossing, sorted: consecutive ones bound the pieces
  // of the ray that lie in a single cell.
  std::vector<double> ts;
  ts.reserve(256);
  ts.push_back(ray.t_enter);
  ts.push_back(ray.t_exit);
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0) continue;
    for (int c = 1; c <= mVol.dims[a] - 2; ++c) {
      double t = (c - o[a]) / d[a];
      if (t > ray.t_enter && t < ray.t_exit) ts.push_back(t);
    }
  }
  std::sort(ts.begin(), ts.end());

  std::vector<double> crossings;
  std::vector<std::pair<double, double>> extrema;  // (t, clearance)
  struct Sample {
    double t, g, gradLen;
  };
  Sample run[2];
  int runLen = 0;
  bool state = false;
  bool first = true;
  Cell cell;

  auto pushSample = [&](Sample s) {
    if (runLen == 2) {
      const Sample &a = run[0], &b = run[1];
      double d1 = b.g - a.g, d2 = s.g - b.g;
      if (d1 * d2 <= 0) {
        // Local extremum at b: refine with the parabola through a, b, s.
        double value = b.g;
        double f01 = d1 / (b.t - a.t), f12 = d2 / (s.t - b.t);
        double f012 = (f12 - f01) / (s.t - a.t);
        if (f012 != 0 && std::isfinite(f012)) {
          double tv = 0.5 * (a.t + b.t) - f01 / (2 * f012);
          if (tv >= a.t && tv <= s.t) value = a.g + f01 * (tv - a.t) + f012 * (tv - a.t) * (tv - b.t);
        }
        double cl = std::fabs(value) / std::max(b.gradLen, 1e-300);
        extrema.emplace_back(b.t, cl);
      }
      run[0] = run[1];
      run[1] = s;
    } else {
      run[runLen++] = s;
    }
  };

  std::vector<double> at;  // one piece's sample points
  at.reserve(size_t(mSubsteps) + 3);
  for (size_t p = 0; p + 1 < ts.size(); ++p) {
    double ta = ts[p], tb = ts[p + 1];
    if (!(tb > ta) && !(first && ts.size() == 2)) continue;
    Vec3 mid = o + d * (0.5 * (ta + tb));
    loadCell(clampCell(mid.x, mVol.dims[0]), clampCell(mid.y, mVol.dims[1]),
             clampCell(mid.z, mVol.dims[2]), &cell);
    if (first) {
      h.g_entry = evalCell(cell, o + d * ta, nullptr) - iso;
      state = h.g_entry >= 0;
      h.starts_inside = state;
      first = false;
    }
    double margin = 0.01 * (cell.vmax - cell.vmin);
    bool allOut = cell.vmax < iso - margin;
    bool allIn = cell.vmin >= iso + margin;
    if (allOut || allIn) {
      // The interpolant stays within [vmin, vmax]: one state, no crossing.
      if (allIn != state) {
        crossings.push_back(ta);
        state = allIn;
      }
      runLen = 0;
      continue;
    }
    auto inside = [&](double t) { return evalCell(cell, o + d * t, nullptr) - iso >= 0; };
    // Within one cell the field along the ray is a cubic in t (each corner's
    // weight is a product of three linear factors). Its extrema are sampled
    // too, so that between samples it is monotone and a crossing, however
    // thin (a bump over the isovalue narrower than a substep), shows as a
    // change of state. The cubic from four equally spaced values: Newton's
    // forward differences in x = 3 (t - ta) / (tb - ta).
    at.clear();
    for (int s = 0; s <= mSubsteps; ++s)
      at.push_back(s == mSubsteps ? tb : ta + (tb - ta) * s / mSubsteps);
    if (tb > ta) {
      double f[4];
      for (int k = 0; k < 4; ++k)
        f[k] = evalCell(cell, o + d * (k == 3 ? tb : ta + (tb - ta) * k / 3.0), nullptr);
      const double d1 = f[1] - f[0], d2 = f[2] - 2 * f[1] + f[0],
                   d3 = f[3] - 3 * f[2] + 3 * f[1] - f[0];
      // p'(x) = (d3 / 2) x^2 + (d2 - d3) x + (d1 - d2 / 2 + d3 / 3)
      const double qa = 0.5 * d3, qb = d2 - d3, qc = d1 - 0.5 * d2 + d3 / 3.0;
      // The roots without cancellation (q of the larger magnitude): along
      // a nearly flat-curved piece qa is tiny, and (-qb + sq) / (2 qa)
      // would lose the root near the piece's start.
      double roots[2];
      int nr = 0;
      const double disc = qb * qb - 4 * qa * qc;
      if (disc >= 0) {
        const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
        if (qa != 0) roots[nr++] = q / qa;
        if (q != 0) roots[nr++] = qc / q;
      }
      for (int k = 0; k < nr; ++k)
        if (roots[k] > 0 && roots[k] < 3) at.push_back(ta + (tb - ta) * roots[k] / 3.0);
      std::sort(at.begin(), at.end());
    }
    double tPrev = ta;
    for (size_t s = 0; s < at.size(); ++s) {
      const double t = at[s];
      Vec3 grad;
      double g = evalCell(cell, o + d * t, &grad) - iso;
      bool st = g >= 0;
      if (st != state) {
        double tc;
        if (s == 0) {
          tc = ta;
        } else {
          double lo = tPrev, hi = t;
          for (int it = 0; it < 200 && hi - lo > 1e-9; ++it) {
            double m = 0.5 * (lo + hi);
            if (inside(m) == state) lo = m; else hi = m;
          }
          tc = 0.5 * (lo + hi);
        }
        crossings.push_back(tc);
        state = st;
      }
      bool duplicate = (s == 0 && runLen > 0 && run[runLen - 1].t == t);
      if (!duplicate) {
        // Directional derivative is not what we want: the distance to the
        // level set is |g| / |grad|.
        pushSample({t, g, length(grad)});
      }
      tPrev = t;
    }
  }

  if (!crossings.empty()) {
    h.hit = true;
    h.t = crossings[0];
    if (crossings.size() > 1) h.t_next = crossings[1];
    h.p_index = o + d * h.t;
    h.p_world = transformPoint(mVol.index_to_world, h.p_index);
    h.depth = eyeDepth(cam, h.p_index);
  }
  {
    const Vec3 pe = o + d * ray.t_exit;
    loadCell(clampCell(pe.x, mVol.dims[0]), clampCell(pe.y, mVol.dims[1]),
             clampCell(pe.z, mVol.dims[2]), &cell);
    h.g_exit = evalCell(cell, pe, nullptr) - iso;
  }
  double limit = h.hit ? h.t + 1.0 : kInf;
  for (const auto &e : extrema)
    if (e.first <= limit) h.clearance = std::min(h.clearance, e.second);
  return h;
}

std::vector<RefHit> ReferenceTracer::render(const RefCamera &cam, double iso) const {
  std::vector<RefHit> out(static_cast<size_t>(cam.width) * cam.height);
  for (int row = 0; row < cam.height; ++row)
    for (int x = 0; x < cam.width; ++x)
      out[static_cast<size_t>(row) * cam.width + x] = trace(cam, pixelRay(cam, x, row), iso);
  return out;
}

}  // namespace isct
