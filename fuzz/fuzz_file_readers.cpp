/**
 * \file fuzz_file_readers.cpp
 * \brief Fuzz target: every file reader the CLI has (src/cli/volume_file.h,
 *        src/cli/image_io.h), on bytes from the input.
 *
 * Byte 0 picks the reader; the rest is the file:
 *   0  raw volume file (read_volume_file on a .raw path)
 *   1  gzip volume file (read_volume_file on a .raw.gz path)
 *   2  gzip in memory (gunzip_exact)
 *   3  PNG in memory (decode_png_rgba)
 *   4  PNG file (read_png_rgba)
 *   5  PFM file (read_pfm)
 *   6  voxel type names and volume sizes (parse_voxel_type, volume_byte_size)
 *   7  round trips: write_pfm / write_png_rgba then read them back
 * For the volume readers, bytes 1..7 give dims and type. Every failure must
 * be an iscli::Error with a one-line, non-empty message; a success must
 * return exactly what the header promises (sizes, dims). Sizes are capped
 * up front (as stb's fuzzer caps images), so a tiny input cannot ask for
 * gigabytes.
 */
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "error.h"
#include "fuzz_data.h"
#include "image_io.h"
#include "volume_file.h"

using namespace iscfuzz;

namespace {

constexpr uint64_t kMaxBytes = uint64_t(1) << 20;  // per decoded volume
constexpr uint64_t kMaxPngPixels = uint64_t(1) << 18;

void checkMessage(const iscli::Error &e) {
  const std::string m = e.what();
  ISC_FUZZ_CHECK(!m.empty(), "empty error message");
  ISC_FUZZ_CHECK(m.find('\n') == std::string::npos, m.c_str());
}

// The scratch directory's path; a plain array so that it outlives every
// static destructor (removeScratch runs at exit).
char gScratch[4096];

/** Removes the scratch files and directory at exit. */
void removeScratch() {
  for (const char *name :
       {"v.raw", "v.raw.gz", "i.png", "d.pfm", "rt.pfm", "rt.png"})
    std::remove((std::string(gScratch) + "/" + name).c_str());
  rmdir(gScratch);
}

/** A per-process scratch directory for the file readers. */
const char *scratchDirPath() {
  if (!gScratch[0]) {
    const char *tmp = std::getenv("TMPDIR");
    std::snprintf(gScratch, sizeof gScratch, "%s/isc_fuzz_XXXXXX",
                  tmp && *tmp ? tmp : "/tmp");
    if (!mkdtemp(gScratch)) fail("mkdtemp failed");
    std::atexit(removeScratch);
  }
  return gScratch;
}

std::string scratchDir() { return scratchDirPath(); }

std::string writeScratch(const char *name, const uint8_t *data, size_t size) {
  const std::string path = scratchDir() + "/" + name;
  std::FILE *f = std::fopen(path.c_str(), "wb");
  if (!f) fail("cannot write the scratch file");
  if (size && std::fwrite(data, 1, size, f) != size)
    fail("short scratch write");
  std::fclose(f);
  return path;
}

/** The declared width*height of a PNG (0 if there is no IHDR where it
 *  belongs), so oversized images are skipped before decoding. */
uint64_t pngPixels(const uint8_t *p, size_t n) {
  if (n < 24) return 0;
  const uint64_t w = uint64_t(p[16]) << 24 | p[17] << 16 | p[18] << 8 | p[19];
  const uint64_t h = uint64_t(p[20]) << 24 | p[21] << 16 | p[22] << 8 | p[23];
  return w * h;
}

void volumeReader(Data &in, bool gz) {
  uint64_t dims[3];
  for (uint64_t &d : dims)
    d = in.range(0, 15) ? uint64_t(in.range(1, 64)) : in.u32();
  const iscli::VoxelType type = static_cast<iscli::VoxelType>(in.range(0, 3));
  size_t n;
  const uint8_t *file = in.rest(&n);
  const std::string path = writeScratch(gz ? "v.raw.gz" : "v.raw", file, n);
  // A gzip file reads as the same bytes held in memory would (the file
  // arrives in pieces, the memory at once), or fails as they would.
  bool inMemory = false;
  std::vector<uint8_t> memory;
  if (gz) {
    try {
      memory = iscli::gunzip_exact(
          file, n, iscli::volume_byte_size(dims, type, kMaxBytes));
      inMemory = true;
    } catch (const iscli::Error &e) {
      checkMessage(e);
    }
  }
  try {
    iscli::VolumeData v = iscli::read_volume_file(path, dims, type, kMaxBytes);
    const uint64_t want =
        dims[0] * dims[1] * dims[2] * iscli::voxel_type_size(type);
    ISC_FUZZ_CHECK(v.voxels.size() == want, "wrong voxel byte count");
    ISC_FUZZ_CHECK(v.type == type && v.dims[0] == dims[0] &&
                       v.dims[1] == dims[1] && v.dims[2] == dims[2],
                   "wrong dims or type");
    if (!gz)
      ISC_FUZZ_CHECK(n == want && std::memcmp(v.voxels.data(), file, n) == 0,
                     "raw bytes");
    else  // read_volume_file returns voxels in host order
      ISC_FUZZ_CHECK(inMemory && (iscli::little_endian_to_host(memory, type),
                                  memory == v.voxels),
                     "the gzip file and the same bytes in memory differ");
  } catch (const iscli::Error &e) {
    checkMessage(e);
    ISC_FUZZ_CHECK(!gz || !inMemory,
                   "a gzip file failed that reads from memory");
  }
}

void gunzipMemory(Data &in) {
  const uint64_t expected =
      in.range(0, 15) ? uint64_t(in.range(0, 1 << 16)) : in.u64() % kMaxBytes;
  size_t n;
  const uint8_t *p = in.rest(&n);
  try {
    std::vector<uint8_t> out = iscli::gunzip_exact(p, n, expected);
    ISC_FUZZ_CHECK(out.size() == expected, "gunzip_exact: wrong size");
  } catch (const iscli::Error &e) {
    checkMessage(e);
  }
}

void pngReader(Data &in, bool fromFile) {
  size_t n;
  const uint8_t *p = in.rest(&n);
  if (pngPixels(p, n) > kMaxPngPixels) return;
  try {
    iscli::RgbaImage img =
        fromFile ? iscli::read_png_rgba(writeScratch("i.png", p, n))
                 : iscli::decode_png_rgba(p, n);
    ISC_FUZZ_CHECK(img.width > 0 && img.height > 0, "empty PNG accepted");
    ISC_FUZZ_CHECK(img.pixels.size() == size_t(img.width) * img.height * 4,
                   "PNG pixel count");
  } catch (const iscli::Error &e) {
    checkMessage(e);
  }
}

void pfmReader(Data &in) {
  size_t n;
  const uint8_t *p = in.rest(&n);
  try {
    iscli::FloatImage img = iscli::read_pfm(writeScratch("d.pfm", p, n));
    ISC_FUZZ_CHECK(img.width > 0 && img.height > 0, "empty PFM accepted");
    ISC_FUZZ_CHECK(img.values.size() == size_t(img.width) * img.height,
                   "PFM value count");
    // A file must hold its header plus exactly the declared floats.
    ISC_FUZZ_CHECK(n >= img.values.size() * 4 + 6, "PFM shorter than its data");
  } catch (const iscli::Error &e) {
    checkMessage(e);
  }
}

void namesAndSizes(Data &in) {
  char name[16];
  const size_t len = in.bytes(name, in.range(0, 15));
  try {
    iscli::VoxelType t = iscli::parse_voxel_type(std::string(name, len));
    ISC_FUZZ_CHECK(iscli::voxel_type_size(t) >= 1, "voxel size");
  } catch (const iscli::Error &e) {
    checkMessage(e);
  }
  uint64_t dims[3] = {in.u64() >> in.range(0, 63), in.u64() >> in.range(0, 63),
                      in.u64() >> in.range(0, 63)};
  const iscli::VoxelType type = static_cast<iscli::VoxelType>(in.range(0, 3));
  const uint64_t cap = in.u64();
  try {
    const uint64_t bytes = iscli::volume_byte_size(dims, type, cap);
    ISC_FUZZ_CHECK(bytes <= cap, "volume_byte_size: over the cap");
    ISC_FUZZ_CHECK(
        bytes == dims[0] * dims[1] * dims[2] * iscli::voxel_type_size(type),
        "volume_byte_size: wrong product");
  } catch (const iscli::Error &e) {
    checkMessage(e);
  }
}

void roundTrips(Data &in) {
  const uint32_t w = uint32_t(in.range(1, 24)), h = uint32_t(in.range(1, 24));
  const size_t pad = size_t(in.range(0, 3)) * 4;
  std::vector<float> depth((w + pad / 4) * h);
  for (float &d : depth) d = in.rawFloat();
  const std::string pfm = scratchDir() + "/rt.pfm";
  iscli::write_pfm(pfm, w, h, depth.data(), (w + pad / 4) * 4);
  iscli::FloatImage back = iscli::read_pfm(pfm);
  ISC_FUZZ_CHECK(back.width == w && back.height == h, "PFM round trip dims");
  for (uint32_t y = 0; y < h; ++y)
    ISC_FUZZ_CHECK(
        std::memcmp(&back.values[size_t(y) * w],
                    &depth[size_t(y) * (w + pad / 4)], size_t(w) * 4) == 0,
        "PFM round trip values");
  std::vector<uint8_t> rgba((size_t(w) * 4 + pad) * h);
  in.bytes(rgba.data(), rgba.size());
  const std::string png = scratchDir() + "/rt.png";
  iscli::write_png_rgba(png, w, h, rgba.data(), size_t(w) * 4 + pad);
  iscli::RgbaImage img = iscli::read_png_rgba(png);
  ISC_FUZZ_CHECK(img.width == w && img.height == h, "PNG round trip dims");
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const uint8_t *a = &img.pixels[(size_t(y) * w + x) * 4];
      const uint8_t *b = &rgba[y * (size_t(w) * 4 + pad) + x * 4];
      // libpng's simplified API keeps RGB exactly where alpha is 255 and
      // may not where colour is invisible; alpha is always kept.
      ISC_FUZZ_CHECK(a[3] == b[3], "PNG round trip alpha");
      if (b[3] == 255)
        ISC_FUZZ_CHECK(std::memcmp(a, b, 3) == 0, "PNG round trip colour");
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  Data in(data, size);
  switch (in.u8() % 8) {
    case 0:
      volumeReader(in, false);
      break;
    case 1:
      volumeReader(in, true);
      break;
    case 2:
      gunzipMemory(in);
      break;
    case 3:
      pngReader(in, false);
      break;
    case 4:
      pngReader(in, true);
      break;
    case 5:
      pfmReader(in);
      break;
    case 6:
      namesAndSizes(in);
      break;
    default:
      roundTrips(in);
      break;
  }
  return 0;
}
