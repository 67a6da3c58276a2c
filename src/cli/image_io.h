// Image files: PNG (RGBA8, through libpng's simplified API) and PFM
// (float32 depth). Writers go through AtomicFile, so a failed write leaves
// no file behind. Every failure throws iscli::Error.
#ifndef ISOCAST_CLI_IMAGE_IO_H
#define ISOCAST_CLI_IMAGE_IO_H

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace iscli {

class AtomicFile;

// An RGBA8 image, rows top-down, 4*width bytes per row, straight alpha.
struct RgbaImage {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<uint8_t> pixels;
};

// Largest image the PNG reader decodes (width*height).
constexpr uint64_t kMaxImagePixels = uint64_t(1) << 28;

// Writes width x height RGBA8 pixels, rows top-down pitch bytes apart
// (pitch >= 4*width), as an 8-bit RGBA PNG.
void write_png_rgba(const std::string &path, uint32_t width, uint32_t height,
                    const uint8_t *rgba, size_t pitch);

// The same into an open AtomicFile, which the caller commits (so several
// outputs can be committed together).
void write_png_rgba(AtomicFile &file, uint32_t width, uint32_t height, const uint8_t *rgba,
                    size_t pitch);

// Reads any PNG (grey, palette, RGB, 16-bit, with or without alpha) and
// converts it to RGBA8, rows top-down.
RgbaImage read_png_rgba(const std::string &path);
// The same from a PNG held in memory (for fuzzing and tests).
RgbaImage decode_png_rgba(const void *data, size_t size);

// Writes a little-endian grey PFM: "Pf\n<W> <H>\n-1.0\n" and then float32
// rows bottom-to-top, as the PFM format defines. The input rows are
// top-down, pitch bytes apart (pitch >= 4*width); the writer flips them.
void write_pfm(const std::string &path, uint32_t width, uint32_t height, const float *depth,
               size_t pitch);

// The same into an open AtomicFile, which the caller commits.
void write_pfm(AtomicFile &file, uint32_t width, uint32_t height, const float *depth,
               size_t pitch);

// A PFM image read back: grey ("Pf") only; rows returned top-down.
struct FloatImage {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<float> values;
};
FloatImage read_pfm(const std::string &path);

}  // namespace iscli

#endif
