/**
 * \file fuzz_volume.h
 * \brief Volumes and cameras chosen by the fuzz input, shared by the C API
 *        and the differential targets.
 *
 * A volume is small (at most kMaxFuzzVoxels voxels, so a render stays
 * cheap), but everything else about it comes from the input: type, dims,
 * strides (packed, padded, permuted axes, or raw), spacing or a full
 * matrix, rescale, flags, max_voxels, and the voxel bytes themselves
 * (raw, so float volumes get NaN, Inf and denormals) or a smooth field
 * with noise (so surfaces exist and rays hit them).
 */
#ifndef ISC_FUZZ_VOLUME_H
#define ISC_FUZZ_VOLUME_H

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "fuzz_data.h"
#include "isocast.h"

namespace iscfuzz {

constexpr uint64_t kMaxFuzzVoxels = 4096;
constexpr size_t kMaxFuzzBuffer = size_t(1) << 20;

inline size_t voxelBytes(int type) {
  switch (type) {
    case ISC_VOXEL_UINT8:
      return 1;
    case ISC_VOXEL_INT16:
    case ISC_VOXEL_UINT16:
      return 2;
    case ISC_VOXEL_FLOAT32:
      return 4;
  }
  return 1;
}

/** The voxel buffer and the descriptor that points into it. */
struct FuzzVolume {
  std::vector<uint8_t> buffer;
  isc_volume_desc desc;
  /** True when the descriptor was built to be valid (a create that fails
   *  is then a finding, unless max_voxels was lowered). */
  bool expectValid = true;
  bool limitLowered = false;
  double lo = 0, hi = 0;  ///< stored-value range of the smooth field
};

/** Whether the linear part of a column-major index_to_world is clearly
 *  invertible: |det| above 1e-9 of the product of its column lengths
 *  (the library refuses 1e-12 and below). */
inline bool invertible3(const double *m) {
  const double *a = m, *b = m + 4, *c = m + 8;
  const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1]) +
                     c[0] * (a[1] * b[2] - a[2] * b[1]);
  auto len = [](const double *v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
  return std::fabs(det) > 1e-9 * len(a) * len(b) * len(c);
}

/** Writes value v (already in the type's range) as voxel at p. */
inline void storeVoxel(uint8_t *p, int type, double v) {
  switch (type) {
    case ISC_VOXEL_UINT8: {
      uint8_t x = uint8_t(std::min(255.0, std::max(0.0, std::round(v))));
      std::memcpy(p, &x, 1);
      break;
    }
    case ISC_VOXEL_INT16: {
      int16_t x = int16_t(std::min(32767.0, std::max(-32768.0, std::round(v))));
      std::memcpy(p, &x, 2);
      break;
    }
    case ISC_VOXEL_UINT16: {
      uint16_t x = uint16_t(std::min(65535.0, std::max(0.0, std::round(v))));
      std::memcpy(p, &x, 2);
      break;
    }
    case ISC_VOXEL_FLOAT32: {
      float x = float(v);
      std::memcpy(p, &x, 4);
      break;
    }
    default:
      *p = uint8_t(std::min(255.0, std::max(0.0, v)));
      break;  // unknown type: 1 byte
  }
}

/**
 * Builds a volume description from the input. When `hostile` is false the
 * description is always valid (for the differential target); otherwise
 * the input may also pick invalid types, dims, strides, matrices, rescales
 * and flags.
 */
inline void makeVolume(Data &in, bool hostile, FuzzVolume *out) {
  FuzzVolume &v = *out;
  isc_volume_desc &d = v.desc;
  isc_volume_desc_init(&d);
  const uint8_t mode = in.u8();
  const bool bad = hostile && (mode & 0x80);  // this one may be invalid
  int type = int(in.range(ISC_VOXEL_UINT8, ISC_VOXEL_FLOAT32));
  if (bad && in.range(0, 7) == 0)
    type = int(in.range(0, 7));  // maybe unknown (C++ range)
  d.type = static_cast<isc_voxel_type>(type);
  const size_t es = voxelBytes(type);

  // Dims: small, with 1 and 2 common; product capped.
  uint64_t dims[3];
  for (int a = 0; a < 3; ++a) {
    const uint8_t b = in.u8();
    dims[a] = (b & 3) == 0 ? 1 + (b >> 2) % 2 : 1 + (b >> 2) % 16;
  }
  while (dims[0] * dims[1] * dims[2] > kMaxFuzzVoxels) {
    const int a = int(std::max_element(dims, dims + 3) - dims);
    dims[a] = (dims[a] + 1) / 2;
  }
  for (int a = 0; a < 3; ++a) d.dims[a] = dims[a];
  bool hugeDims = false;  // then the buffer stays small (and declared)
  if (bad && in.range(0, 5) == 0) {  // out of range or huge dims
    const uint64_t pick[] = {0,          ISC_MAX_DIM,       ISC_MAX_DIM + 1,
                             UINT64_MAX, uint64_t(1) << 40, in.u64()};
    d.dims[in.range(0, 2)] = pick[in.range(0, 5)];
    hugeDims = true;
  }

  // Strides.
  int64_t strides[3] = {0, 0, 0};
  const int strideMode = int(in.range(0, bad ? 4 : 2));
  if (strideMode == 1) {  // padded rows and slices, maybe unaligned
    const int64_t sx = int64_t(es) + in.range(0, 3);
    const int64_t sy = sx * int64_t(dims[0]) + in.range(0, 7);
    const int64_t sz = sy * int64_t(dims[1]) + in.range(0, 7);
    strides[0] = sx;
    strides[1] = sy;
    strides[2] = sz;
  } else if (strideMode == 2) {  // axes permuted in memory
    int order[3] = {0, 1, 2};
    const int perm = int(in.range(0, 5));
    for (int i = 0; i < perm; ++i) std::swap(order[i % 3], order[(i + 1) % 3]);
    int64_t s = int64_t(es);
    for (int n = 0; n < 3; ++n) {
      strides[order[n]] = s;
      s *= int64_t(dims[order[n]]);
    }
  } else if (strideMode == 3) {  // raw: overlapping, negative, overflowing
    for (int a = 0; a < 3; ++a)
      strides[a] = int64_t(in.u64() >> in.range(0, 63));
    if (in.flag()) strides[in.range(0, 2)] = 0;
  } else if (strideMode == 4) {  // overlapping on purpose
    strides[0] = int64_t(es);
    strides[1] = int64_t(es) * int64_t(std::max<uint64_t>(1, dims[0] - 1));
    strides[2] = strides[1] * int64_t(dims[1]);
  }
  for (int a = 0; a < 3; ++a) d.strides[a] = strides[a];

  // The buffer holds the extent the strides address, when that is small;
  // otherwise a small buffer whose size is declared, so create must refuse.
  uint64_t extent = es;
  bool extentOk = true;
  for (int a = 0; a < 3; ++a) {
    if (hugeDims) {
      extentOk = false;
      break;
    }
    const int64_t s =
        strides[0] || strides[1] || strides[2]
            ? strides[a]
            : (a == 0 ? int64_t(es)
                      : (a == 1 ? int64_t(es * dims[0])
                                : int64_t(es * dims[0] * dims[1])));
    if (s < 0) {
      extentOk = false;
      break;
    }
    uint64_t span;
    if (__builtin_mul_overflow(uint64_t(s), d.dims[a] - 1, &span) ||
        __builtin_add_overflow(extent, span, &extent)) {
      extentOk = false;
      break;
    }
  }
  const size_t size =
      extentOk && extent <= kMaxFuzzBuffer ? size_t(extent) : 64;
  v.buffer.assign(size, 0);
  d.data = v.buffer.data();
  d.data_bytes = size;
  if (extentOk && extent <= kMaxFuzzBuffer && in.flag())
    d.data_bytes = 0;  // unknown size

  // Voxel values.
  const int fill = int(in.range(0, 3));
  const double cx = in.unit(-2, double(dims[0]) + 1),
               cy = in.unit(-2, double(dims[1]) + 1),
               cz = in.unit(-2, double(dims[2]) + 1);
  const double radius = in.unit(0.5, 12);
  const double noise = in.unit(0, 0.5);
  double lo, hi;
  switch (type) {
    case ISC_VOXEL_UINT8:
      lo = 0, hi = 255;
      break;
    case ISC_VOXEL_INT16:
      lo = -1024, hi = 3000;
      break;
    case ISC_VOXEL_UINT16:
      lo = 0, hi = 4095;
      break;
    default:
      lo = -1, hi = 1;
      break;
  }
  v.lo = lo;
  v.hi = hi;
  size_t rawLen = 0;
  const uint8_t *raw = nullptr;
  uint8_t rawBuf[256];
  if (fill == 0 || fill == 3)
    rawLen = in.bytes(rawBuf, sizeof rawBuf), raw = rawBuf;
  if (extentOk && extent <= kMaxFuzzBuffer && d.dims[0] <= 16 &&
      d.dims[1] <= 16 && d.dims[2] <= 16) {
    const int64_t sx = strides[0] ? strides[0] : int64_t(es);
    const int64_t sy = strides[0] ? strides[1] : int64_t(es * dims[0]);
    const int64_t sz =
        strides[0] ? strides[2] : int64_t(es * dims[0] * dims[1]);
    size_t r = 0;
    for (uint64_t k = 0; k < d.dims[2]; ++k)
      for (uint64_t j = 0; j < d.dims[1]; ++j)
        for (uint64_t i = 0; i < d.dims[0]; ++i) {
          const int64_t off =
              int64_t(i) * sx + int64_t(j) * sy + int64_t(k) * sz;
          if (off < 0 || uint64_t(off) + es > v.buffer.size()) continue;
          uint8_t *p = v.buffer.data() + off;
          if (fill == 0 && rawLen) {  // raw bytes, cycled
            for (size_t b = 0; b < es; ++b, ++r) p[b] = raw[r % rawLen];
            continue;
          }
          const double dx = double(i) - cx, dy = double(j) - cy,
                       dz = double(k) - cz;
          double f =
              1.0 - std::sqrt(dx * dx + dy * dy + dz * dz) / radius;  // ball
          if (fill == 2) f = std::floor(f * 4.0) / 4.0;  // plateaus
          if (rawLen && fill == 3)
            f += noise * (raw[r++ % rawLen] / 127.5 - 1.0);
          storeVoxel(
              p, type,
              lo + (hi - lo) * std::min(1.0, std::max(0.0, 0.5 + 0.5 * f)));
        }
  }

  // Geometry.
  if (in.flag()) {
    d.flags |= ISC_VOLUME_MATRIX;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r)
        d.index_to_world[c * 4 + r] =
            (c == r ? in.unit(0.25, 3) : in.unit(-1, 1));
    for (int r = 0; r < 3; ++r) d.index_to_world[12 + r] = in.unit(-20, 20);
    if (in.flag()) d.index_to_world[0] = -d.index_to_world[0];  // mirrored
    // Off-diagonal terms of up to 1 against a diagonal of 0.25 can make
    // the matrix singular (seed 149 drew columns (-0.43, -0.87, -0.87),
    // (1, 3, 1), (1, 1, 3)): a valid volume keeps only its diagonal then.
    if (!invertible3(d.index_to_world))
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
          if (c != r) d.index_to_world[c * 4 + r] = 0.0;
    if (bad && in.flag()) d.index_to_world[in.range(0, 15)] = in.number(-4, 4);
  } else {
    for (int a = 0; a < 3; ++a) d.spacing[a] = in.unit(0.1, 4);
    for (int a = 0; a < 3; ++a) d.origin[a] = in.unit(-20, 20);
    if (bad && in.flag()) d.spacing[in.range(0, 2)] = in.number(-1, 1);
    if (bad && in.flag()) d.origin[in.range(0, 2)] = in.number(-1, 1);
  }
  if (in.flag()) {
    d.rescale_slope = in.unit(0.01, 4);
    d.rescale_intercept = in.unit(-1000, 1000);
    if (bad && in.flag()) d.rescale_slope = in.number(-1, 1);
    if (bad && in.flag()) d.rescale_intercept = in.number(-1, 1);
  }
  d.flags |= uint32_t(in.range(0, 3));  // COPY, PREBUILD
  if (bad && in.range(0, 7) == 0) d.flags |= uint32_t(1) << in.range(3, 31);
  if (hostile && in.range(0, 7) == 0) {
    d.max_voxels = in.range(0, 3) == 0 ? 0 : uint64_t(in.range(1, 4096));
    v.limitLowered = d.max_voxels != 0;
  }
  if (bad && in.range(0, 15) == 0) d.struct_size = uint32_t(in.range(0, 400));
  if (bad && in.range(0, 15) == 0) d.data = nullptr;
  v.expectValid = !bad;
}

/** A camera looking at the volume's world centre from an orbit position. */
struct Orbit {
  double azimuth = 30, elevation = 20, distance = 3, fovy = 30;
  bool ortho = false;
  double nearFactor = 0.5, farFactor = 2;
};

inline void worldBox(const isc_volume_desc &d, double lo[3], double hi[3]) {
  for (int a = 0; a < 3; ++a) lo[a] = HUGE_VAL, hi[a] = -HUGE_VAL;
  for (int c = 0; c < 8; ++c) {
    const double p[3] = {(c & 1) ? double(d.dims[0] - 1) : 0.0,
                         (c & 2) ? double(d.dims[1] - 1) : 0.0,
                         (c & 4) ? double(d.dims[2] - 1) : 0.0};
    for (int r = 0; r < 3; ++r) {
      double w;
      if (d.flags & ISC_VOLUME_MATRIX)
        w = d.index_to_world[r] * p[0] + d.index_to_world[4 + r] * p[1] +
            d.index_to_world[8 + r] * p[2] + d.index_to_world[12 + r];
      else
        w = d.spacing[r] * p[r] + d.origin[r];
      lo[r] = std::min(lo[r], w);
      hi[r] = std::max(hi[r], w);
    }
  }
}

/** The orbit camera as matrices; false when isc_camera_* refuses it. */
inline bool orbitCamera(const isc_volume_desc &d, const Orbit &o, double aspect,
                        isc_camera *cam) {
  double lo[3], hi[3];
  worldBox(d, lo, hi);
  double c[3], radius = 0;
  for (int a = 0; a < 3; ++a) {
    c[a] = 0.5 * (lo[a] + hi[a]);
    radius += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  }
  radius = std::max(0.5, 0.5 * std::sqrt(radius));
  const double az = o.azimuth * M_PI / 180, el = o.elevation * M_PI / 180;
  const double dir[3] = {std::sin(az) * std::cos(el),
                         -std::cos(az) * std::cos(el), std::sin(el)};
  const double dist = o.distance * radius;
  const double eye[3] = {c[0] + dir[0] * dist, c[1] + dir[1] * dist,
                         c[2] + dir[2] * dist};
  double up[3] = {0, 0, 1};
  if (std::fabs(dir[2]) > 0.999) up[2] = 0, up[1] = 1;
  const double zn = std::max(1e-3 * dist, o.nearFactor * (dist - radius));
  const double zf = dist + o.farFactor * radius;
  if (o.ortho)
    return isc_camera_ortho(cam, eye, c, up, 1.1 * radius, aspect, zn, zf) ==
           ISC_OK;
  const double fov = std::min(
      170.0, std::max(o.fovy, 2.2 * std::asin(std::min(0.99, radius / dist)) *
                                  180 / M_PI));
  return isc_camera_look_at(cam, eye, c, up, fov, aspect, zn, zf) == ISC_OK;
}

/** A camera from isc_camera_* projects with perspective (w from z). */
inline bool isPerspective(const isc_camera &cam) {
  return cam.projection[11] != 0.0;
}

/** The near and far eye depths of a camera built by isc_camera_* (0 and
 *  10 when its projection is not one). */
inline void nearFar(const isc_camera &cam, double *zn, double *zf) {
  const double a = cam.projection[10], b = cam.projection[14];
  if (isPerspective(cam)) {
    *zn = b / (a - 1.0);
    *zf = b / (a + 1.0);
  } else {
    *zn = (b + 1.0) / a;
    *zf = (b - 1.0) / a;
  }
  if (!(std::isfinite(*zn) && std::isfinite(*zf) && *zn < *zf)) *zn = 0.0, *zf = 10.0;
}

inline Orbit makeOrbit(Data &in) {
  Orbit o;
  // Axis-aligned views are common (rays exactly along the axes).
  const uint8_t k = in.u8();
  if (k % 4 == 0) {
    o.azimuth = 90.0 * in.range(0, 3);
    o.elevation = in.flag() ? 0.0 : (in.flag() ? 90.0 : -90.0);
  } else {
    o.azimuth = in.unit(-180, 180);
    o.elevation = in.unit(-89, 89);
  }
  o.distance = in.range(0, 7) == 0 ? in.unit(0.05, 1.0)
                                   : in.unit(1.2, 6);  // inside, or out
  o.fovy = in.unit(5, 120);
  o.ortho = (k & 0x10) != 0;
  o.nearFactor = in.unit(0, 1);
  o.farFactor = in.unit(0.5, 3);
  return o;
}

}  // namespace iscfuzz

#endif
