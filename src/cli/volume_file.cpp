#include "volume_file.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstring>
#include <memory>

#include <sys/stat.h>
#include <zlib.h>

#include "error.h"

namespace iscli {
namespace {

std::string quoted(const std::string &path) { return "'" + printable(path) + "'"; }

std::string bytes_text(uint64_t n) { return std::to_string(n) + " bytes"; }

void check_allocatable(uint64_t bytes) {
  if (bytes > uint64_t(SIZE_MAX) || bytes > std::vector<uint8_t>().max_size())
    throw Error("volume of " + bytes_text(bytes) + " does not fit in memory");
}

// vector::resize, reporting allocation failure as an Error.
void resize_buffer(std::vector<uint8_t> &buf, uint64_t bytes, const std::string &path) {
  check_allocatable(bytes);
  try {
    buf.resize(size_t(bytes));
  } catch (const std::bad_alloc &) {
    throw Error("out of memory reading " + quoted(path) + " (" + bytes_text(bytes) + ")");
  }
}

struct GzCloser {
  void operator()(gzFile_s *f) const { gzclose(f); }
};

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
  std::unique_ptr<std::FILE, int (*)(std::FILE *)> f(std::fopen(path.c_str(), "rb"),
                                                     &std::fclose);
  if (!f) throw Error("cannot open " + quoted(path) + ": " + std::strerror(errno));
  struct stat st;
  if (fstat(fileno(f.get()), &st) != 0)
    throw Error("cannot stat " + quoted(path) + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw Error("cannot read " + quoted(path) + ": it is a directory");
  if (S_ISREG(st.st_mode) && uint64_t(st.st_size) != expected) {
    throw Error(quoted(path) + " holds " + bytes_text(uint64_t(st.st_size)) + " but dims and type need " +
                bytes_text(expected) + (uint64_t(st.st_size) < expected ? " (file too short)"
                                                                        : " (file too long)"));
  }
  std::vector<uint8_t> buf;
  resize_buffer(buf, expected, path);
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

std::vector<uint8_t> read_exact_gzip_file(const std::string &path, uint64_t expected) {
  // Open the file ourselves first, for a plain errno message.
  {
    std::FILE *probe = std::fopen(path.c_str(), "rb");
    if (!probe) throw Error("cannot open " + quoted(path) + ": " + std::strerror(errno));
    struct stat st;
    bool dir = fstat(fileno(probe), &st) == 0 && S_ISDIR(st.st_mode);
    std::fclose(probe);
    if (dir) throw Error("cannot read " + quoted(path) + ": it is a directory");
  }
  std::unique_ptr<gzFile_s, GzCloser> gz(gzopen(path.c_str(), "rb"));
  if (!gz) throw Error("cannot open " + quoted(path) + ": " + std::strerror(errno));
  gzbuffer(gz.get(), 1u << 18);
  // zlib would copy a file without a gzip header through unchanged; a name
  // ending in .gz promises gzip data, so anything else is an error.
  if (gzdirect(gz.get()) && expected > 0)
    throw Error("cannot read " + quoted(path) + ": not gzip data (the name ends in .gz)");
  // The buffer grows with the data that actually arrives, so a tiny file
  // with huge declared dims fails without first allocating them all.
  check_allocatable(expected);
  std::vector<uint8_t> buf;
  uint64_t got = 0;
  const uint64_t kChunk = uint64_t(1) << 26;  // gzread takes an unsigned int
  while (got < expected) {
    unsigned want = unsigned(std::min(kChunk, expected - got));
    resize_buffer(buf, got + want, path);
    int n = gzread(gz.get(), buf.data() + got, want);
    if (n < 0) {
      int errnum = 0;
      const char *msg = gzerror(gz.get(), &errnum);
      throw Error("cannot read " + quoted(path) + ": corrupt gzip data (" +
                  (msg && *msg ? msg : "unknown zlib error") + ")");
    }
    if (n == 0) break;
    got += uint64_t(n);
  }
  if (got < expected) {
    int errnum = 0;
    const char *msg = gzerror(gz.get(), &errnum);
    std::string why = errnum != Z_OK && msg && *msg ? std::string(", ") + msg : std::string();
    throw Error(quoted(path) + " decompresses to " + bytes_text(got) +
                " but dims and type need " + bytes_text(expected) + " (file too short" + why + ")");
  }
  unsigned char extra;
  int n = gzread(gz.get(), &extra, 1);
  if (n > 0)
    throw Error(quoted(path) + " decompresses to more than the " + bytes_text(expected) +
                " dims and type need (file too long)");
  if (n < 0) {
    int errnum = 0;
    const char *msg = gzerror(gz.get(), &errnum);
    throw Error("cannot read " + quoted(path) + ": corrupt gzip data (" +
                (msg && *msg ? msg : "unknown zlib error") + ")");
  }
  // A stream cut short exactly at a member end of the data but before its
  // CRC trailer shows up as an error here.
  int errnum = 0;
  const char *msg = gzerror(gz.get(), &errnum);
  if (errnum != Z_OK)
    throw Error("cannot read " + quoted(path) + ": corrupt or truncated gzip data (" +
                (msg && *msg ? msg : "unknown zlib error") + ")");
  return buf;
}

std::vector<uint8_t> read_exact_file(const std::string &path, uint64_t expected) {
  return is_gzip_path(path) ? read_exact_gzip_file(path, expected)
                            : read_exact_raw_file(path, expected);
}

std::vector<uint8_t> gunzip_exact(const void *data, size_t size, uint64_t expected) {
  std::vector<uint8_t> out;
  resize_buffer(out, expected, "<memory>");
  z_stream zs;
  std::memset(&zs, 0, sizeof zs);
  if (inflateInit2(&zs, 15 + 16) != Z_OK) throw Error("zlib: inflateInit2 failed");
  const uint8_t *in = static_cast<const uint8_t *>(data);
  size_t in_left = size;
  uint64_t produced = 0;
  unsigned char extra[1];
  bool too_long = false;
  int ret = Z_OK;
  for (;;) {
    if (zs.avail_in == 0 && in_left) {
      uInt take = uInt(std::min<size_t>(in_left, 1u << 30));
      zs.next_in = const_cast<Bytef *>(in);
      zs.avail_in = take;
      in += take;
      in_left -= take;
    }
    if (produced < expected) {
      zs.next_out = out.data() + produced;
      zs.avail_out = uInt(std::min<uint64_t>(expected - produced, 1u << 30));
    } else {
      zs.next_out = extra;
      zs.avail_out = 1;
    }
    uInt before = zs.avail_out;
    ret = inflate(&zs, Z_NO_FLUSH);
    uInt wrote = before - zs.avail_out;
    if (produced >= expected && wrote > 0) {
      too_long = true;
      break;
    }
    produced += wrote;
    if (ret == Z_STREAM_END) {
      // Skip to a following gzip member, if any (ignore trailing zeros).
      while (zs.avail_in == 0 && in_left) {
        uInt take = uInt(std::min<size_t>(in_left, 1u << 30));
        zs.next_in = const_cast<Bytef *>(in);
        zs.avail_in = take;
        in += take;
        in_left -= take;
      }
      if (zs.avail_in >= 2 && zs.next_in[0] == 0x1f && zs.next_in[1] == 0x8b) {
        inflateReset(&zs);
        continue;
      }
      break;
    }
    if (ret != Z_OK) break;
    if (zs.avail_in == 0 && in_left == 0 && wrote == 0) {
      ret = Z_BUF_ERROR;
      break;
    }
  }
  std::string zmsg = zs.msg ? zs.msg : "";
  inflateEnd(&zs);
  if (too_long)
    throw Error("gzip data decompresses to more than the expected " + bytes_text(expected));
  if (ret != Z_STREAM_END)
    throw Error("corrupt or truncated gzip data" + (zmsg.empty() ? "" : " (" + zmsg + ")"));
  if (produced != expected)
    throw Error("gzip data decompresses to " + bytes_text(produced) + ", expected " +
                bytes_text(expected));
  return out;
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
