/**
 * \file test_io.h
 * \brief File helpers for the tests: raw/.raw.gz reading, PNG read and write
 *        (both through the CLI's isocast_cli_io: src/cli/volume_file.h and
 *        src/cli/image_io.h), and where the test data lives. Errors come back
 *        as false + a message instead of exceptions.
 *
 * Paths come from compile definitions set by tests/CMakeLists.txt relative
 * to the source tree, never from this machine's layout:
 *  - ISC_TEST_DATA_DIR:   tests/data (shipped samples)
 *  - ISC_SHARED_DATA_DIR: ../shared/data beside the checkout (optional)
 */
#ifndef ISC_TEST_IO_H
#define ISC_TEST_IO_H

#include <cstdint>
#include <string>
#include <vector>

namespace isct {

bool fileExists(const std::string &path);

/** Reads a whole file that must hold exactly `bytes` bytes (after gunzip
 *  when the name ends in .gz). */
bool readExactFile(const std::string &path, uint64_t bytes, std::vector<uint8_t> *out,
                   std::string *err);

/** RGBA8 PNG I/O (straight alpha). pitch 0 means 4*width. */
bool writePngRgba(const std::string &path, uint32_t width, uint32_t height,
                  const uint8_t *rgba, size_t pitch, std::string *err);
bool readPngRgba(const std::string &path, uint32_t *width, uint32_t *height,
                 std::vector<uint8_t> *rgba, std::string *err);

std::string testDataDir();
std::string sharedDataDir();

/** The shipped CT sample tests/data/vhf_head_ct_half.raw.gz: 128x128x117
 *  int16 little-endian HU, spacing 2 2 2, skin -500, bone 400. */
struct CtSample {
  int dims[3] = {128, 128, 117};
  double spacing[3] = {2, 2, 2};
  std::vector<int16_t> voxels;
  std::string path;
};
/** Loads it; false with *err set when missing or of the wrong size. */
bool loadCtSample(CtSample *out, std::string *err);

/** A volume from ../shared/data: NAME.raw.gz with given dims and 2-byte or
 *  1-byte voxels. false with *err when absent. */
bool loadSharedRaw(const std::string &name, size_t expected_bytes, std::vector<uint8_t> *out,
                   std::string *err);

}  // namespace isct

#endif
