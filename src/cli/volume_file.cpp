#include "volume_file.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <memory>

#include <zlib.h>

#include "error.h"
#include "input_file.h"

namespace iscli {
namespace {

std::string bytes_text(uint64_t n) { return std::to_string(n) + " bytes"; }

void check_allocatable(uint64_t bytes) {
  if (bytes > uint64_t(SIZE_MAX) || bytes > std::vector<uint8_t>().max_size())
    throw Error("volume of " + bytes_text(bytes) + " does not fit in memory");
}

// vector::resize to exactly `bytes` of capacity where it grows (reserve
// first: resize alone may double it), reporting allocation failure as an
// Error naming `what` (a quoted path, or "gzip data").
void resize_buffer(std::vector<uint8_t> &buf, uint64_t bytes, const std::string &what) {
  check_allocatable(bytes);
  try {
    buf.reserve(size_t(bytes));
    buf.resize(size_t(bytes));
  } catch (const std::bad_alloc &) {
    throw Error("out of memory reading " + what + " (" + bytes_text(bytes) + ")");
  }
}

}  // namespace

VoxelType parse_voxel_type(const std::string &name) {
  if (name == "uint8" || name == "u8") return VoxelType::UInt8;
  if (name == "int16" || name == "i16") return VoxelType::Int16;
  if (name == "uint16" || name == "u16") return VoxelType::UInt16;
  if (name == "float32" || name == "f32" || name == "float") return VoxelType::Float32;
  throw Error("unknown voxel type '" + printable(name) + "' (expected uint8, int16, uint16 or float32)");
}

const char *voxel_type_name(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8: return "uint8";
    case VoxelType::Int16: return "int16";
    case VoxelType::UInt16: return "uint16";
    case VoxelType::Float32: return "float32";
  }
  return "?";
}

size_t voxel_type_size(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8: return 1;
    case VoxelType::Int16:
    case VoxelType::UInt16: return 2;
    case VoxelType::Float32: return 4;
  }
  return 1;
}

uint64_t volume_byte_size(const uint64_t dims[3], VoxelType type, uint64_t max_bytes) {
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1 || dims[a] > kMaxVolumeDim)
      throw Error("bad dims " + std::to_string(dims[0]) + " " + std::to_string(dims[1]) + " " +
                  std::to_string(dims[2]) + ": each must be in [1, " +
                  std::to_string(kMaxVolumeDim) + "]");
  }
  // Each dim <= 2^16, so the product (<= 2^48) and times 4 (<= 2^50) cannot
  // overflow 64 bits; check the cap explicitly anyway.
  uint64_t bytes = voxel_type_size(type);
  for (int a = 0; a < 3; ++a) {
    if (bytes > UINT64_MAX / dims[a]) throw Error("volume dims overflow");
    bytes *= dims[a];
  }
  if (bytes > max_bytes)
    throw Error("volume of " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                std::to_string(dims[2]) + " " + voxel_type_name(type) + " needs " +
                bytes_text(bytes) + ", more than the limit of " + bytes_text(max_bytes));
  return bytes;
}

bool is_gzip_path(const std::string &path) {
  return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0;
}

std::vector<uint8_t> read_exact_raw_file(const std::string &path, uint64_t expected) {
  uint64_t size;
  InputFile f = open_input(path, &size);
  if (size != UINT64_MAX && size != expected) {
    throw Error(quoted(path) + " holds " + bytes_text(size) + " but dims and type need " +
                bytes_text(expected) + (size < expected ? " (file too short)" : " (file too long)"));
  }
  std::vector<uint8_t> buf;
  resize_buffer(buf, expected, quoted(path));
  size_t got = expected ? std::fread(buf.data(), 1, buf.size(), f.get()) : 0;
  if (std::ferror(f.get())) throw Error("cannot read " + quoted(path) + ": " + std::strerror(errno));
  if (got != expected)
    throw Error(quoted(path) + " holds " + bytes_text(got) + " but dims and type need " +
                bytes_text(expected) + " (file too short)");
  unsigned char extra;
  if (std::fread(&extra, 1, 1, f.get()) == 1)
    throw Error(quoted(path) + " holds more than the " + bytes_text(expected) +
                " dims and type need (file too long)");
  return buf;
}

namespace {

// Compressed bytes in pieces: next() points at the following piece and
// returns its size, 0 at the end (it throws on a read error).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual size_t next(const uint8_t **piece) = 0;
};

class MemorySource : public ByteSource {
 public:
  MemorySource(const void *data, size_t size)
      : mData(static_cast<const uint8_t *>(data)), mLeft(size) {}
  size_t next(const uint8_t **piece) override {
    size_t n = std::min<size_t>(mLeft, 1u << 30);  // z_stream counts in uInt
    *piece = mData;
    mData += n;
    mLeft -= n;
    return n;
  }

 private:
  const uint8_t *mData;
  size_t mLeft;
};

class FileSource : public ByteSource {
 public:
  FileSource(std::FILE *f, const std::string &path) : mFile(f), mPath(path), mBuf(1u << 18) {}
  size_t next(const uint8_t **piece) override {
    size_t n = std::fread(mBuf.data(), 1, mBuf.size(), mFile);
    if (n == 0 && std::ferror(mFile))
      throw Error("cannot read " + quoted(mPath) + ": " + std::strerror(errno));
    *piece = mBuf.data();
    return n;
  }

 private:
  std::FILE *mFile;
  const std::string &mPath;
  std::vector<uint8_t> mBuf;
};

struct InflateEnder {
  void operator()(z_stream *zs) const { inflateEnd(zs); }
};

// Inflates the gzip members that `source` holds, one after another as RFC
// 1952 allows, into exactly `expected` bytes. Zero bytes may follow the last
// member (tape padding, which gzip also accepts); anything else there is an
// error, as is a stream that does not start as gzip. The output grows with
// the data that actually arrives, so a tiny input declaring a huge size
// fails without allocating it. `name` and `need` word the messages.
std::vector<uint8_t> inflate_gzip(ByteSource &source, uint64_t expected, const std::string &name,
                                  const std::string &need) {
  check_allocatable(expected);
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (inflateInit2(&zs, 15 + 16) != Z_OK) throw Error("out of memory starting zlib");
  std::unique_ptr<z_stream, InflateEnder> ender(&zs);
  auto refill = [&]() {
    const uint8_t *piece = nullptr;
    size_t n = source.next(&piece);
    zs.next_in = const_cast<Bytef *>(piece);
    zs.avail_in = uInt(n);
    return n > 0;
  };
  auto zlib_why = [&]() { return std::string(zs.msg ? zs.msg : "unknown zlib error"); };
  if (!refill() || zs.next_in[0] != 0x1f)
    throw Error("cannot read " + name + ": not gzip data");

  const uint64_t kChunk = uint64_t(1) << 26;
  std::vector<uint8_t> out;
  uint64_t produced = 0;
  unsigned char extra;
  for (;;) {
    const bool at_end = zs.avail_in == 0 && !refill();
    if (produced < expected) {
      // Doubling, so a small input declaring a huge size allocates at
      // most twice what it inflated to, and the last step ends at expected.
      if (out.size() == produced)
        resize_buffer(out, std::min(expected, std::max(kChunk, 2 * produced)), name);
      zs.next_out = out.data() + produced;
      zs.avail_out = uInt(std::min<uint64_t>(out.size() - produced, 1u << 30));
    } else {
      zs.next_out = &extra;
      zs.avail_out = 1;
    }
    const uInt room = zs.avail_out;
    const int ret = inflate(&zs, Z_NO_FLUSH);
    const uInt wrote = room - zs.avail_out;
    if (produced >= expected && wrote > 0)
      throw Error(name + " decompresses to more than the " + bytes_text(expected) + " " + need +
                  " (too long)");
    produced += wrote;
    if (ret == Z_STREAM_END) {
      // Another member, zero padding to the end, or garbage.
      bool zeros = false;
      for (;;) {
        if (zs.avail_in == 0 && !refill()) break;
        if (!zeros && zs.next_in[0] == 0x1f) break;
        const uint8_t *p = zs.next_in, *end = p + zs.avail_in;
        while (p < end && *p == 0) ++p;
        if (p < end)
          throw Error("cannot read " + name + ": bytes after the gzip data that are not gzip");
        zeros = true;
        zs.avail_in = 0;
      }
      if (zs.avail_in == 0) break;  // the end of the input
      inflateReset(&zs);
      continue;
    }
    if (ret == Z_BUF_ERROR && at_end)  // no progress, and no more input
      throw Error("cannot read " + name + ": truncated gzip data (it ends after " +
                  std::to_string(produced) + " of the " + bytes_text(expected) + " " + need + ")");
    if (ret == Z_MEM_ERROR) throw Error("out of memory inflating " + name);
    if (ret != Z_OK && ret != Z_BUF_ERROR)
      throw Error("cannot read " + name + ": corrupt gzip data (" + zlib_why() + ")");
  }
  if (produced != expected)
    throw Error(name + " decompresses to " + bytes_text(produced) + " but " + need + " " +
                bytes_text(expected) + " (too short)");
  return out;
}

}  // namespace

std::vector<uint8_t> read_exact_gzip_file(const std::string &path, uint64_t expected) {
  InputFile f = open_input(path);
  FileSource source(f.get(), path);
  return inflate_gzip(source, expected, quoted(path), "dims and type need");
}

std::vector<uint8_t> read_exact_file(const std::string &path, uint64_t expected) {
  return is_gzip_path(path) ? read_exact_gzip_file(path, expected)
                            : read_exact_raw_file(path, expected);
}

std::vector<uint8_t> gunzip_exact(const void *data, size_t size, uint64_t expected) {
  MemorySource source(data, size);
  return inflate_gzip(source, expected, "gzip data", "the caller expects");
}

void little_endian_to_host(std::vector<uint8_t> &voxels, VoxelType type) {
  const uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  if (first == 1) return;  // little-endian host
  size_t size = voxel_type_size(type);
  if (size == 1) return;
  for (size_t i = 0; i + size <= voxels.size(); i += size) std::reverse(&voxels[i], &voxels[i] + size);
}

VolumeData read_volume_file(const std::string &path, const uint64_t dims[3], VoxelType type,
                            uint64_t max_bytes) {
  VolumeData v;
  uint64_t bytes = volume_byte_size(dims, type, max_bytes);
  v.voxels = read_exact_file(path, bytes);
  for (int a = 0; a < 3; ++a) v.dims[a] = dims[a];
  v.type = type;
  little_endian_to_host(v.voxels, type);
  return v;
}

}  // namespace iscli
