/// \file bricked.cpp
/// \brief Building the bricked copy from the volume's strided voxels.
#include "volume/bricked.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <new>

#include "common/error.h"
#include "common/huge_pages.h"
#include "common/parallel_for.h"
#include "volume/volume.h"

namespace isc {

namespace {
BrickSpec gDefaultSpec;  // see docs/bricking.md for the choice
}  // namespace

BrickSpec defaultBrickSpec() noexcept { return gDefaultSpec; }
void setDefaultBrickSpecForBench(const BrickSpec& spec) noexcept {
  gDefaultSpec = spec;
}

uint64_t BrickedVolume::memoryBytes() const noexcept {
  uint64_t n = sizeof(*this) + mStorageBytes;
  for (int a = 0; a < 3; ++a)
    n += (mOff[a].capacity() + mOffNext[a].capacity()) * sizeof(int64_t);
  return n;
}

std::unique_ptr<BrickedVolume> BrickedVolume::build(const Volume& v,
                                                    const BrickSpec& spec,
                                                    int threads) {
  if (spec.size < 1 || spec.size > 256)
    fail(ISC_ERROR_INVALID_ARGUMENT, "brick size %d is outside [1, 256]",
         spec.size);
  std::unique_ptr<BrickedVolume> b(new BrickedVolume());
  b->mSpec = spec;
  const int B = spec.size;
  const int64_t esize = int64_t(voxelSize(v.type()));
  for (int a = 0; a < 3; ++a) {
    const int n = v.dim(a);
    b->mExtent[a] = std::min(B, n);
    b->mBricks[a] = (n + B - 1) / B;
  }
  const int64_t inStride[3] = {esize, esize * b->mExtent[0],
                               esize * b->mExtent[0] * b->mExtent[1]};
  const int64_t brickBytes = inStride[2] * b->mExtent[2];
  const int64_t brickStride[3] = {
      brickBytes, brickBytes * b->mBricks[0],
      brickBytes * b->mBricks[0] * b->mBricks[1]};
  const uint64_t total = uint64_t(brickStride[2]) * uint64_t(b->mBricks[2]);
  if (total > uint64_t(std::numeric_limits<int64_t>::max() / 2) ||
      total > size_t(-1) - 64)
    throw std::bad_alloc();
  for (int a = 0; a < 3; ++a) {
    const int n = v.dim(a);
    b->mOff[a].resize(size_t(n));
    b->mOffNext[a].resize(size_t(n));
    for (int i = 0; i < n; ++i) {
      const int br = i / B;
      b->mOff[a][size_t(i)] = br * brickStride[a] + (i - br * B) * inStride[a];
    }
    for (int i = 0; i < n; ++i)
      b->mOffNext[a][size_t(i)] = b->mOff[a][size_t(std::min(i + 1, n - 1))];
  }
  b->mBrickBytes = total;
  b->mStorageBytes = size_t(total) + 63;
  b->mStorage.reset(new unsigned char[b->mStorageBytes]);  // may throw: nothing held yet
  adviseHugePages(b->mStorage.get(), b->mStorageBytes);
  const uintptr_t p = reinterpret_cast<uintptr_t>(b->mStorage.get());
  b->mData = b->mStorage.get() + ((64 - p % 64) % 64);
  switch (v.type()) {
    case ISC_VOXEL_UINT8: b->fill<uint8_t>(v, threads); break;
    case ISC_VOXEL_INT16: b->fill<int16_t>(v, threads); break;
    case ISC_VOXEL_UINT16: b->fill<uint16_t>(v, threads); break;
    case ISC_VOXEL_FLOAT32: b->fill<float>(v, threads); break;
  }
  return b;
}

/// Copies brick by brick, in storage order; voxels past the volume's upper
/// faces (partial last bricks) repeat the last voxel, so no byte is left
/// uninitialized (they are never read).
template <class T>
void BrickedVolume::fill(const Volume& v, int threads) {
  const unsigned char* src = v.data();
  const int64_t s[3] = {v.stride(0), v.stride(1), v.stride(2)};
  const int n[3] = {v.dim(0), v.dim(1), v.dim(2)};
  const int B = mSpec.size;
  const int e0 = mExtent[0], e1 = mExtent[1], e2 = mExtent[2];
  const size_t brickBytes = size_t(e0) * e1 * e2 * sizeof(T);
  const int rows = mBricks[1] * mBricks[2];  // one task per row of bricks
  const size_t rowBytes = size_t(e0) * sizeof(T);
  // Bricks whose rows lie inside packed source rows: copied a brick row at
  // a time (rowBytes of one brick = one copy); the rest voxel by voxel,
  // clamped at the volume's far faces.
  const bool packed = s[0] == int64_t(sizeof(T));
  const int copyable = packed ? std::max(0, (n[0] - e0) / B + 1) : 0;  // bx < copyable
  auto body = [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r) {
      const int by = r % mBricks[1], bz = r / mBricks[1];
      unsigned char* rowOfBricks = const_cast<unsigned char*>(mData) +
                                   size_t(r) * mBricks[0] * brickBytes;
      for (int lz = 0; lz < e2; ++lz) {
        const int k = std::min(bz * B + lz, n[2] - 1);
        for (int ly = 0; ly < e1; ++ly) {
          const int j = std::min(by * B + ly, n[1] - 1);
          const unsigned char* row = src + j * s[1] + k * s[2];
          unsigned char* dst = rowOfBricks + (size_t(lz) * e1 + ly) * rowBytes;
          int bx = 0;
          const int last = std::min(copyable, mBricks[0]);
          if (rowBytes == 16) {  // uint8 in 16^3 bricks: a copy of constant size
            for (; bx < last; ++bx, dst += brickBytes)
              std::memcpy(dst, row + size_t(bx) * B * sizeof(T), 16);
          } else if (rowBytes == 32) {  // 16-bit voxels
            for (; bx < last; ++bx, dst += brickBytes)
              std::memcpy(dst, row + size_t(bx) * B * sizeof(T), 32);
          }
          for (; bx < last; ++bx, dst += brickBytes)
            std::memcpy(dst, row + size_t(bx) * B * sizeof(T), rowBytes);
          for (; bx < mBricks[0]; ++bx, dst += brickBytes)
            for (int lx = 0; lx < e0; ++lx) {
              const int i = std::min(bx * B + lx, n[0] - 1);
              std::memcpy(dst + size_t(lx) * sizeof(T), row + i * s[0], sizeof(T));
            }
        }
      }
    }
  };
  parallelFor(rows, threads, body);
}

}  // namespace isc
