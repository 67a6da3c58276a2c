/// \file test_volume.cpp
/// \brief Volume validation, strided access and copies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include "common/error.h"
#include "volume/volume.h"

namespace isc {
namespace {

isc_volume_desc desc(const void* data, int nx, int ny, int nz,
                     isc_voxel_type type = ISC_VOXEL_INT16) {
  isc_volume_desc d;
  initVolumeDesc(d);
  d.type = type;
  d.data = data;
  d.dims[0] = uint64_t(nx);
  d.dims[1] = uint64_t(ny);
  d.dims[2] = uint64_t(nz);
  return d;
}

isc_status statusOf(const isc_volume_desc& d) {
  try {
    Volume::create(d);
    return ISC_OK;
  } catch (const Error& e) {
    return e.status();
  }
}

TEST(Volume, PaddedRowsAndPermutedAxesAddressTheRightVoxels) {
  // 3 x 2 x 2 int16, stored z fastest, rows padded.
  std::vector<int16_t> buf(64, -1);
  auto at = [](int i, int j, int k) { return int16_t(100 * i + 10 * j + k); };
  const int64_t sz = 2, sy = 8, sx = 40;  // bytes
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        buf[size_t((i * sx + j * sy + k * sz) / 2)] = at(i, j, k);
  isc_volume_desc d = desc(buf.data(), 3, 2, 2);
  d.strides[0] = sx;
  d.strides[1] = sy;
  d.strides[2] = sz;
  d.data_bytes = buf.size() * 2;
  for (uint32_t flags : {0u, uint32_t(ISC_VOLUME_COPY)}) {
    d.flags = flags;
    const auto v = Volume::create(d);
    const VoxelGrid<int16_t> g = v->grid<int16_t>();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) EXPECT_EQ(g.at(i, j, k), at(i, j, k));
    EXPECT_EQ(v->minStored(), 0.0f);
    EXPECT_EQ(v->maxStored(), 211.0f);
    if (flags) {
      EXPECT_GE(v->memoryBytes(), 24u);  // the packed copy counts
    }
  }
}

TEST(Volume, PaddedRowsOfPackedVoxelsAreCopiedRowByRow) {
  // 3 x 2 x 2 int16, x packed, rows and planes padded: ISC_VOLUME_COPY
  // copies whole rows here, and must leave the padding behind.
  std::vector<int16_t> buf(64, -1);
  auto at = [](int i, int j, int k) { return int16_t(100 * i + 10 * j + k); };
  const int64_t sx = 2, sy = 10, sz = 26;  // bytes
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) buf[size_t((i * sx + j * sy + k * sz) / 2)] = at(i, j, k);
  isc_volume_desc d = desc(buf.data(), 3, 2, 2);
  d.strides[0] = sx;
  d.strides[1] = sy;
  d.strides[2] = sz;
  d.data_bytes = buf.size() * 2;
  d.flags = ISC_VOLUME_COPY;
  const auto v = Volume::create(d);
  std::fill(buf.begin(), buf.end(), int16_t(-7));  // the copy no longer reads it
  const VoxelGrid<int16_t> g = v->grid<int16_t>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) EXPECT_EQ(g.at(i, j, k), at(i, j, k));
  EXPECT_EQ(v->minStored(), 0.0f);
  EXPECT_EQ(v->maxStored(), 211.0f);
}

TEST(Volume, RejectsOverlapsAndShortBuffers) {
  std::vector<int16_t> buf(1000);
  isc_volume_desc d = desc(buf.data(), 10, 10, 10);
  d.strides[0] = 2;
  d.strides[1] = 18;  // rows overlap (needs >= 20)
  d.strides[2] = 200;
  EXPECT_EQ(statusOf(d), ISC_ERROR_INVALID_ARGUMENT);
  d.strides[1] = 20;
  EXPECT_EQ(statusOf(d), ISC_OK);
  d.strides[2] = 0;  // mixing 0 and non-zero
  EXPECT_EQ(statusOf(d), ISC_ERROR_INVALID_ARGUMENT);
  d = desc(buf.data(), 10, 10, 10);
  d.data_bytes = 1999;
  EXPECT_EQ(statusOf(d), ISC_ERROR_INVALID_ARGUMENT);
  d.data_bytes = 2000;
  EXPECT_EQ(statusOf(d), ISC_OK);
  d.max_voxels = 999;
  EXPECT_EQ(statusOf(d), ISC_ERROR_LIMIT);
}

TEST(Volume, MatrixChecks) {
  std::vector<uint8_t> buf(8);
  isc_volume_desc d = desc(buf.data(), 2, 2, 2, ISC_VOXEL_UINT8);
  d.flags = ISC_VOLUME_MATRIX;
  EXPECT_EQ(statusOf(d), ISC_OK);  // identity from _init
  d.index_to_world[4] = 0.5;       // shear: still fine
  EXPECT_EQ(statusOf(d), ISC_OK);
  d.index_to_world[0] = -1.0;      // mirrored: fine
  EXPECT_EQ(statusOf(d), ISC_OK);
  d.index_to_world[5] = 0.0;
  d.index_to_world[4] = 0.0;
  d.index_to_world[1] = 0.0;       // column 1 all zero: singular
  EXPECT_EQ(statusOf(d), ISC_ERROR_INVALID_ARGUMENT);
  d = desc(buf.data(), 2, 2, 2, ISC_VOXEL_UINT8);
  d.spacing[2] = 1e-6;  // tiny but valid
  EXPECT_EQ(statusOf(d), ISC_OK);
  const auto v = Volume::create(d);
  const glm::dvec4 p = v->indexToWorld() * glm::dvec4(1, 1, 1, 1);
  EXPECT_DOUBLE_EQ(p.z, 1e-6);
  d.spacing[2] = 0.0;
  EXPECT_EQ(statusOf(d), ISC_ERROR_INVALID_ARGUMENT);
}

TEST(Volume, FloatRangeIgnoresNaN) {
  std::vector<float> buf = {1.0f, NAN, -3.0f, 7.0f};
  const auto v = Volume::create(desc(buf.data(), 4, 1, 1, ISC_VOXEL_FLOAT32));
  EXPECT_EQ(v->minStored(), -3.0f);
  EXPECT_EQ(v->maxStored(), 7.0f);
}

}  // namespace
}  // namespace isc
