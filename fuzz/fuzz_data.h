/**
 * \file fuzz_data.h
 * \brief A small data producer for the fuzz targets (after zstd's
 *        fuzz_data_producer): typed values taken from the front of the
 *        input, zeros once it runs out, so every input is a valid program.
 *
 * Independent of clang's FuzzedDataProvider so that the replay driver
 * builds with g++ as well.
 */
#ifndef ISC_FUZZ_DATA_H
#define ISC_FUZZ_DATA_H

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>

namespace iscfuzz {

class Data {
 public:
  Data(const uint8_t *data, size_t size) : mData(data), mSize(size) {}

  size_t remaining() const { return mSize - mPos; }
  bool empty() const { return mPos >= mSize; }

  uint8_t u8() { return mPos < mSize ? mData[mPos++] : 0; }
  uint16_t u16() { return uint16_t(u8() | (uint16_t(u8()) << 8)); }
  uint32_t u32() { return uint32_t(u16()) | (uint32_t(u16()) << 16); }
  uint64_t u64() { return uint64_t(u32()) | (uint64_t(u32()) << 32); }
  bool flag() { return (u8() & 1) != 0; }

  /** An integer in [lo, hi] (inclusive); lo when the input is exhausted. */
  int64_t range(int64_t lo, int64_t hi) {
    const uint64_t span = uint64_t(hi - lo);
    uint64_t v = span <= 0xff ? u8() : (span <= 0xffff ? u16() : u32());
    return lo + int64_t(v % (span + 1));
  }
  /** A double in [lo, hi] with 16 bits of resolution. */
  double unit(double lo, double hi) {
    return lo + (hi - lo) * (u16() / 65535.0);
  }
  /** Any float bit pattern (NaN, Inf, denormals included). */
  float rawFloat() {
    uint32_t b = u32();
    float f;
    std::memcpy(&f, &b, 4);
    return f;
  }
  double rawDouble() {
    uint64_t b = u64();
    double d;
    std::memcpy(&d, &b, 8);
    return d;
  }
  /** Mostly ordinary values in [lo, hi], sometimes an extreme one. */
  double number(double lo, double hi) {
    switch (u8() % 16) {
      case 0:
        return 0.0;
      case 1:
        return std::numeric_limits<double>::quiet_NaN();
      case 2:
        return (u8() & 1) ? HUGE_VAL : -HUGE_VAL;
      case 3:
        return rawDouble();
      case 4:
        return (u8() & 1 ? 1e-300 : 1e300) * (u8() & 1 ? -1 : 1);
      default:
        return unit(lo, hi);
    }
  }
  /** Copies up to n bytes into out; returns how many were available. */
  size_t bytes(void *out, size_t n) {
    const size_t take = n < remaining() ? n : remaining();
    if (take) std::memcpy(out, mData + mPos, take);
    mPos += take;
    return take;
  }
  const uint8_t *rest(size_t *n) {
    *n = remaining();
    const uint8_t *p = mData + mPos;
    mPos = mSize;
    return p;
  }

 private:
  const uint8_t *mData;
  size_t mSize;
  size_t mPos = 0;
};

/** Fails the run: prints why and aborts, so libFuzzer (or the replay
 *  driver under ctest) reports the input. */
[[noreturn]] inline void fail(const char *what, const char *detail = "") {
  std::fprintf(stderr, "isocast fuzz check failed: %s %s\n", what, detail);
  std::fflush(stderr);
  std::abort();
}

#define ISC_FUZZ_CHECK(cond, detail)                                    \
  do {                                                                  \
    if (!(cond)) ::iscfuzz::fail("(" #cond ") at " __FILE__, (detail)); \
  } while (0)

}  // namespace iscfuzz

#endif
