// Readers for headerless raw volume files, plain (NAME.raw) or
// gzip-compressed (NAME.raw.gz, read through zlib). Voxels are stored x
// fastest, then y, then z, little-endian, with no header.
//
// A file must hold exactly dims[0]*dims[1]*dims[2]*voxel_size bytes (after
// decompression): shorter or longer is an error. Every failure throws
// iscli::Error with a one-line message naming the file.
#ifndef ISOCAST_CLI_VOLUME_FILE_H
#define ISOCAST_CLI_VOLUME_FILE_H

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace iscli {

enum class VoxelType { UInt8, Int16, UInt16, Float32 };

// "uint8", "int16", "uint16", "float32" (also "u8", "i16", "u16", "f32",
// "float"); throws iscli::Error on anything else.
VoxelType parse_voxel_type(const std::string &name);
const char *voxel_type_name(VoxelType type);
size_t voxel_type_size(VoxelType type);

// Largest axis the readers accept (same as the library's ISC_MAX_DIM).
constexpr uint64_t kMaxVolumeDim = 65536;
// Largest volume the readers load into memory: 16 GiB.
constexpr uint64_t kMaxVolumeBytes = uint64_t(1) << 34;

// dims product times the voxel size, checking each dim is in
// [1, kMaxVolumeDim], that nothing overflows and that the total is at most
// max_bytes. Throws iscli::Error otherwise.
uint64_t volume_byte_size(const uint64_t dims[3], VoxelType type,
                          uint64_t max_bytes = kMaxVolumeBytes);

// True if path ends in ".gz".
bool is_gzip_path(const std::string &path);

// Reads a whole file that must hold exactly expected_bytes bytes: inflated
// when path ends in ".gz" (one or more gzip members, then nothing but zero
// bytes), plainly otherwise.
std::vector<uint8_t> read_exact_file(const std::string &path, uint64_t expected_bytes);
std::vector<uint8_t> read_exact_gzip_file(const std::string &path, uint64_t expected_bytes);
std::vector<uint8_t> read_exact_raw_file(const std::string &path, uint64_t expected_bytes);

// Decompresses a gzip stream held in memory by the same rules (one or more
// members, then nothing but zero bytes) that must inflate to exactly
// expected_bytes bytes. For fuzzing and tests.
std::vector<uint8_t> gunzip_exact(const void *data, size_t size, uint64_t expected_bytes);

// A volume read from a file: voxels in host byte order, packed.
struct VolumeData {
  std::vector<uint8_t> voxels;
  uint64_t dims[3] = {0, 0, 0};
  VoxelType type = VoxelType::UInt8;
  uint64_t voxel_count() const { return dims[0] * dims[1] * dims[2]; }
};

// Reads a raw or .raw.gz volume with the given dims and type, checking its
// size, and converts little-endian voxels to host order.
VolumeData read_volume_file(const std::string &path, const uint64_t dims[3], VoxelType type,
                            uint64_t max_bytes = kMaxVolumeBytes);

// Swaps each voxel's bytes if the host is big-endian (no-op otherwise).
void little_endian_to_host(std::vector<uint8_t> &voxels, VoxelType type);

}  // namespace iscli

#endif
