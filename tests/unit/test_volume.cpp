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

/// 3 x 2 x 2 int16 voxels, 100 i + 10 j + k, at byte strides (sx, sy, sz)
/// in a buffer of 64 values, the others -1.
int16_t stridedValue(int i, int j, int k) { return int16_t(100 * i + 10 * j + k); }

std::vector<int16_t> stridedVoxels(const int64_t s[3]) {
  std::vector<int16_t> buf(64, -1);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k)
        buf[size_t((i * s[0] + j * s[1] + k * s[2]) / 2)] = stridedValue(i, j, k);
  return buf;
}

isc_volume_desc stridedDesc(const std::vector<int16_t>& buf, const int64_t s[3], uint32_t flags) {
  isc_volume_desc d = desc(buf.data(), 3, 2, 2);
  for (int a = 0; a < 3; ++a) d.strides[a] = s[a];
  d.data_bytes = buf.size() * 2;
  d.flags = flags;
  return d;
}

void expectStridedVoxels(const Volume& v) {
  const VoxelGrid<int16_t> g = v.grid<int16_t>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) EXPECT_EQ(g.at(i, j, k), stridedValue(i, j, k));
  EXPECT_EQ(v.minStored(), 0.0f);
  EXPECT_EQ(v.maxStored(), 211.0f);
}

TEST(Volume, PaddedRowsAndPermutedAxesAddressTheRightVoxels) {
  // Stored z fastest, rows padded.
  const int64_t strides[3] = {40, 8, 2};  // bytes
  const std::vector<int16_t> buf = stridedVoxels(strides);
  for (uint32_t flags : {0u, uint32_t(ISC_VOLUME_COPY)}) {
    const auto v = Volume::create(stridedDesc(buf, strides, flags));
    expectStridedVoxels(*v);
    if (flags) {
      EXPECT_GE(v->memoryBytes(), 24u);  // the packed copy counts
    }
  }
}

TEST(Volume, PaddedRowsOfPackedVoxelsAreCopiedRowByRow) {
  // x packed, rows and planes padded: ISC_VOLUME_COPY copies whole rows
  // here, and must leave the padding behind.
  const int64_t strides[3] = {2, 10, 26};  // bytes
  std::vector<int16_t> buf = stridedVoxels(strides);
  const auto v = Volume::create(stridedDesc(buf, strides, ISC_VOLUME_COPY));
  std::fill(buf.begin(), buf.end(), int16_t(-7));  // the copy no longer reads it
  expectStridedVoxels(*v);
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
