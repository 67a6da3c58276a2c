/// \file unit_util.h
/// \brief Small helpers for the unit tests: random volumes as isc::Volume,
/// the API's column-major matrices as GLM ones.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "isocast.h"
#include "volume/volume.h"

namespace isc::test {

/// A column-major 4x4 (isc_camera's view and projection) as a GLM matrix.
inline glm::dmat4 mat(const double* m) {
  glm::dmat4 r;
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row) r[c][row] = m[c * 4 + row];
  return r;
}

/// A smooth random field plus noise, as uint8 voxels.
inline std::vector<uint8_t> randomVoxels(std::mt19937& rng, int nx, int ny,
                                         int nz) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const float fx = 0.1f + u(rng), fy = 0.1f + u(rng), fz = 0.1f + u(rng);
  const float px = 6.28f * u(rng), py = 6.28f * u(rng);
  std::vector<uint8_t> v(size_t(nx) * ny * nz);
  size_t n = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const float s = std::sin(fx * i + px) * std::cos(fy * j + py) *
                        std::sin(fz * k);
        v[n++] = uint8_t(std::min(255.0f, 128.0f + 100.0f * s + 20.0f * u(rng)));
      }
  return v;
}

inline std::unique_ptr<Volume> makeVolume(const void* data, isc_voxel_type type,
                                          int nx, int ny, int nz) {
  isc_volume_desc d;
  initVolumeDesc(d);
  d.type = type;
  d.data = data;
  d.dims[0] = uint64_t(nx);
  d.dims[1] = uint64_t(ny);
  d.dims[2] = uint64_t(nz);
  return Volume::create(d);
}

}  // namespace isc::test
