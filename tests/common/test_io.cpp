/**
 * \file test_io.cpp
 * \brief File helpers for the tests: see test_io.h. Reuses the CLI's readers
 *        and writers (isocast_cli_io).
 */
#include "test_io.h"

#include <sys/stat.h>

#include <exception>

#include "image_io.h"
#include "volume_file.h"

#ifndef ISC_TEST_DATA_DIR
#error "ISC_TEST_DATA_DIR must be defined by the build"
#endif
#ifndef ISC_SHARED_DATA_DIR
#error "ISC_SHARED_DATA_DIR must be defined by the build"
#endif

namespace isct {

bool fileExists(const std::string &path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool readExactFile(const std::string &path, uint64_t bytes, std::vector<uint8_t> *out,
                   std::string *err) {
  if (!fileExists(path)) {
    if (err) *err = "no such file: " + path;
    return false;
  }
  try {
    *out = iscli::read_exact_file(path, bytes);
    return true;
  } catch (const std::exception &e) {
    if (err) *err = e.what();
    return false;
  }
}

bool writePngRgba(const std::string &path, uint32_t width, uint32_t height, const uint8_t *rgba,
                  size_t pitch, std::string *err) {
  try {
    iscli::write_png_rgba(path, width, height, rgba, pitch ? pitch : size_t(width) * 4);
    return true;
  } catch (const std::exception &e) {
    if (err) *err = e.what();
    return false;
  }
}

bool readPngRgba(const std::string &path, uint32_t *width, uint32_t *height,
                 std::vector<uint8_t> *rgba, std::string *err) {
  try {
    iscli::RgbaImage img = iscli::read_png_rgba(path);
    *width = img.width;
    *height = img.height;
    *rgba = std::move(img.pixels);
    return true;
  } catch (const std::exception &e) {
    if (err) *err = e.what();
    return false;
  }
}

std::string testDataDir() { return ISC_TEST_DATA_DIR; }
std::string sharedDataDir() { return ISC_SHARED_DATA_DIR; }

bool loadCtSample(CtSample *out, std::string *err) {
  out->path = testDataDir() + "/vhf_head_ct_half.raw.gz";
  size_t n = size_t(out->dims[0]) * out->dims[1] * out->dims[2];
  std::vector<uint8_t> bytes;
  if (!readExactFile(out->path, n * 2, &bytes, err)) return false;
  out->voxels.resize(n);
  for (size_t i = 0; i < n; ++i)  // little-endian on disk, whatever the host
    out->voxels[i] =
        static_cast<int16_t>(uint16_t(bytes[2 * i]) | (uint16_t(bytes[2 * i + 1]) << 8));
  return true;
}

bool loadSharedRaw(const std::string &name, size_t expected_bytes, std::vector<uint8_t> *out,
                   std::string *err) {
  std::string path = sharedDataDir() + "/" + name + ".raw.gz";
  if (!fileExists(path)) {
    if (err) *err = path + " is absent (the ../shared/data folder beside the checkout)";
    return false;
  }
  return readExactFile(path, expected_bytes, out, err);
}

}  // namespace isct
