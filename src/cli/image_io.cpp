#include "image_io.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include <png.h>

#include "atomic_file.h"
#include "error.h"
#include "input_file.h"

namespace iscli {
namespace {

bool host_is_little_endian() {
  const uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

void check_dims(uint32_t width, uint32_t height, const std::string &path) {
  if (width == 0 || height == 0)
    throw Error("cannot write " + quoted(path) + ": empty image " + std::to_string(width) + "x" +
                std::to_string(height));
}

// Finishes a simplified-API read that began with png_image_begin_read_*.
RgbaImage finish_png_read(png_image &image, const std::string &what) {
  RgbaImage out;
  if (uint64_t(image.width) * image.height > kMaxImagePixels) {
    png_image_free(&image);
    throw Error("PNG " + what + " is too large (" + std::to_string(image.width) + "x" +
                std::to_string(image.height) + ")");
  }
  image.format = PNG_FORMAT_RGBA;
  try {
    out.pixels.resize(PNG_IMAGE_SIZE(image));
  } catch (const std::bad_alloc &) {
    png_image_free(&image);
    throw Error("out of memory reading PNG " + what);
  }
  if (!png_image_finish_read(&image, nullptr, out.pixels.data(), 0, nullptr)) {
    std::string msg = image.message;
    png_image_free(&image);
    throw Error("cannot read PNG " + what + ": " + msg);
  }
  out.width = image.width;
  out.height = image.height;
  png_image_free(&image);
  return out;
}

}  // namespace

void write_png_rgba(const std::string &path, uint32_t width, uint32_t height,
                    const uint8_t *rgba, size_t pitch) {
  AtomicFile file(path);
  write_png_rgba(file, width, height, rgba, pitch);
  file.commit();
}

void write_png_rgba(AtomicFile &file, uint32_t width, uint32_t height, const uint8_t *rgba,
                    size_t pitch) {
  const std::string &path = file.path();
  check_dims(width, height, path);
  if (!rgba || pitch < size_t(width) * 4 || pitch > size_t(INT32_MAX))
    throw Error("cannot write " + quoted(path) + ": bad pixel buffer");
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = width;
  image.height = height;
  image.format = PNG_FORMAT_RGBA;
  errno = 0;
  if (!png_image_write_to_stdio(&image, file.stream(), 0, rgba, png_int_32(pitch), nullptr)) {
    std::string msg = image.message;
    if (errno) msg += std::string(" (") + std::strerror(errno) + ")";
    png_image_free(&image);
    throw Error("cannot write " + quoted(path) + ": " + msg);
  }
  png_image_free(&image);
  if (std::ferror(file.stream())) throw Error("cannot write " + quoted(path) + ": " + std::strerror(errno));
}

RgbaImage read_png_rgba(const std::string &path) {
  // Open it ourselves for a plain errno message.
  InputFile f = open_input(path);
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_stdio(&image, f.get())) {
    std::string msg = image.message;
    png_image_free(&image);
    throw Error("cannot read PNG " + quoted(path) + ": " + msg);
  }
  return finish_png_read(image, quoted(path));
}

RgbaImage decode_png_rgba(const void *data, size_t size) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!data || !png_image_begin_read_from_memory(&image, data, size)) {
    std::string msg = data ? image.message : "no data";
    png_image_free(&image);
    throw Error("cannot decode PNG: " + msg);
  }
  return finish_png_read(image, "data");
}

void write_pfm(const std::string &path, uint32_t width, uint32_t height, const float *depth,
               size_t pitch) {
  AtomicFile file(path);
  write_pfm(file, width, height, depth, pitch);
  file.commit();
}

void write_pfm(AtomicFile &file, uint32_t width, uint32_t height, const float *depth,
               size_t pitch) {
  const std::string &path = file.path();
  check_dims(width, height, path);
  if (!depth || pitch < size_t(width) * 4)
    throw Error("cannot write " + quoted(path) + ": bad depth buffer");
  std::string header = "Pf\n" + std::to_string(width) + " " + std::to_string(height) + "\n-1.0\n";
  file.write(header.data(), header.size());
  std::vector<uint8_t> row(size_t(width) * 4);
  const bool little = host_is_little_endian();
  for (uint32_t y = height; y-- > 0;) {  // PFM rows go bottom-to-top
    const uint8_t *src = reinterpret_cast<const uint8_t *>(depth) + size_t(y) * pitch;
    std::memcpy(row.data(), src, row.size());
    if (!little)
      for (size_t i = 0; i < row.size(); i += 4) {
        std::swap(row[i], row[i + 3]);
        std::swap(row[i + 1], row[i + 2]);
      }
    file.write(row.data(), row.size());
  }
}

FloatImage read_pfm(const std::string &path) {
  InputFile f = open_input(path);
  // Header: three whitespace-separated tokens after "Pf", then exactly one
  // whitespace byte.
  char magic[3] = {0, 0, 0};
  if (std::fread(magic, 1, 2, f.get()) != 2 || std::strcmp(magic, "Pf") != 0)
    throw Error(quoted(path) + " is not a grey PFM file (no \"Pf\" header)");
  unsigned long w = 0, h = 0;
  double scale = 0;
  if (std::fscanf(f.get(), "%lu %lu %lf", &w, &h, &scale) != 3 || w == 0 || h == 0 ||
      !std::isfinite(scale) || scale == 0)
    throw Error(quoted(path) + " has a bad PFM header");
  // Each side first: the product of two unsigned longs can wrap (and
  // fscanf's %lu reads "-1" as ULONG_MAX).
  if (w > kMaxImagePixels || h > kMaxImagePixels || uint64_t(w) * uint64_t(h) > kMaxImagePixels)
    throw Error(quoted(path) + " is too large (" + std::to_string(w) + "x" + std::to_string(h) + ")");
  int sep = std::fgetc(f.get());
  if (sep != '\n' && sep != ' ' && sep != '\r' && sep != '\t')
    throw Error(quoted(path) + " has a bad PFM header");
  // Check the size the header declares against the file before allocating
  // (a 20-byte header may declare a gigabyte).
  const long dataStart = std::ftell(f.get());
  if (dataStart >= 0 && std::fseek(f.get(), 0, SEEK_END) == 0) {
    const long end = std::ftell(f.get());
    const uint64_t need = uint64_t(w) * h * 4, have = end >= dataStart ? uint64_t(end - dataStart) : 0;
    if (end >= 0 && have != need)
      throw Error(quoted(path) + (have < need ? " is shorter" : " is longer") +
                  " than its PFM header says (" + std::to_string(have) + " data bytes, " +
                  std::to_string(w) + "x" + std::to_string(h) + " floats need " +
                  std::to_string(need) + ")");
    std::fseek(f.get(), dataStart, SEEK_SET);
  }
  FloatImage img;
  img.width = uint32_t(w);
  img.height = uint32_t(h);
  img.values.resize(size_t(w) * h);
  const bool file_little = scale < 0;
  const bool swap = file_little != host_is_little_endian();
  std::vector<uint8_t> row(size_t(w) * 4);
  for (size_t y = h; y-- > 0;) {
    if (std::fread(row.data(), 1, row.size(), f.get()) != row.size())
      throw Error(quoted(path) + " is shorter than its PFM header says");
    if (swap)
      for (size_t i = 0; i < row.size(); i += 4) {
        std::swap(row[i], row[i + 3]);
        std::swap(row[i + 1], row[i + 2]);
      }
    std::memcpy(&img.values[y * w], row.data(), row.size());
  }
  if (std::fgetc(f.get()) != EOF) throw Error(quoted(path) + " is longer than its PFM header says");
  return img;
}

}  // namespace iscli
