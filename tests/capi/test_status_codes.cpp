/**
 * \file test_status_codes.cpp
 * \brief Every status code the header documents, provoked by the input that
 *        must produce it, for every function that documents it.
 *
 * For each failure we check the exact code, that the message is non-empty
 * and names the problem (one of a few keywords, case-insensitive), and that
 * nothing changed: outputs keep a sentinel, a failed setter keeps the old
 * value, a renderer renders the same frame as before the failed call.
 * ISC_ERROR_OUT_OF_MEMORY and ISC_ERROR_UNKNOWN live in test_oom.cpp (they
 * need a replaced operator new). Also: isc_status_string, versions,
 * isc_param_bounds for every parameter, and the layout of the public structs.
 */
#include <sys/mman.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "capi_util.h"
#include "isocast.h"
#include "volumes.h"

using namespace isct;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();
const float kNaNf = std::numeric_limits<float>::quiet_NaN();
const float kInff = std::numeric_limits<float>::infinity();

// --- struct layout: the ABI of v0.1 on LP64 ---------------------------------------
#if defined(__LP64__) || defined(_LP64)
static_assert(sizeof(isc_status) == 4, "enums are int-sized");
static_assert(sizeof(isc_volume_desc) == 280, "isc_volume_desc size");
static_assert(offsetof(isc_volume_desc, struct_size) == 0, "");
static_assert(offsetof(isc_volume_desc, type) == 4, "");
static_assert(offsetof(isc_volume_desc, data) == 8, "");
static_assert(offsetof(isc_volume_desc, data_bytes) == 16, "");
static_assert(offsetof(isc_volume_desc, dims) == 24, "");
static_assert(offsetof(isc_volume_desc, strides) == 48, "");
static_assert(offsetof(isc_volume_desc, spacing) == 72, "");
static_assert(offsetof(isc_volume_desc, origin) == 96, "");
static_assert(offsetof(isc_volume_desc, index_to_world) == 120, "");
static_assert(offsetof(isc_volume_desc, rescale_slope) == 248, "");
static_assert(offsetof(isc_volume_desc, rescale_intercept) == 256, "");
static_assert(offsetof(isc_volume_desc, flags) == 264, "");
static_assert(offsetof(isc_volume_desc, max_voxels) == 272, "");
static_assert(sizeof(isc_camera) == 256, "");
static_assert(offsetof(isc_camera, view) == 0, "");
static_assert(offsetof(isc_camera, projection) == 128, "");
static_assert(sizeof(isc_isosurface) == 20, "");
static_assert(offsetof(isc_isosurface, value) == 0, "");
static_assert(offsetof(isc_isosurface, rgba) == 4, "");
// v0.2's struct ended at 48 bytes (callers built then pass that size).
static_assert(offsetof(isc_frame_buffers, host_depth) == 48, "");
static_assert(offsetof(isc_frame_buffers, host_depth_pitch) == 56, "");
static_assert(offsetof(isc_frame_buffers, host_depth_mode) == 64, "");
static_assert(sizeof(isc_frame_buffers) == 72, "");
static_assert(offsetof(isc_frame_buffers, struct_size) == 0, "");
static_assert(offsetof(isc_frame_buffers, rgba) == 8, "");
static_assert(offsetof(isc_frame_buffers, rgba_pitch) == 16, "");
static_assert(offsetof(isc_frame_buffers, depth) == 24, "");
static_assert(offsetof(isc_frame_buffers, depth_pitch) == 32, "");
static_assert(offsetof(isc_frame_buffers, depth_mode) == 40, "");
static_assert(offsetof(isc_frame_buffers, flags) == 44, "");
static_assert(sizeof(isc_frame_stats) == 112, "");
static_assert(offsetof(isc_frame_stats, ms_surface) == 8, "");
static_assert(offsetof(isc_frame_stats, ms_polygon) == 16, "");
static_assert(offsetof(isc_frame_stats, ms_raycast) == 24, "");
static_assert(offsetof(isc_frame_stats, ms_total) == 32, "");
static_assert(offsetof(isc_frame_stats, rays_cast) == 40, "");
static_assert(offsetof(isc_frame_stats, rays_ruled_out) == 48, "");
static_assert(offsetof(isc_frame_stats, rays_hit) == 56, "");
static_assert(offsetof(isc_frame_stats, samples) == 64, "");
static_assert(offsetof(isc_frame_stats, cells_tested) == 72, "");
static_assert(offsetof(isc_frame_stats, nodes_skipped) == 80, "");
static_assert(offsetof(isc_frame_stats, nodes_descended) == 88, "");
static_assert(offsetof(isc_frame_stats, polygons) == 96, "");
static_assert(offsetof(isc_frame_stats, full_frame) == 104, "");
static_assert(offsetof(isc_frame_stats, threads) == 108, "");
#endif
// Values are part of the ABI too.
static_assert(ISC_OK == 0 && ISC_ERROR_UNKNOWN == 1 && ISC_ERROR_INVALID_ARGUMENT == 2 &&
                  ISC_ERROR_INVALID_OPERATION == 3 && ISC_ERROR_OUT_OF_MEMORY == 4 &&
                  ISC_ERROR_UNSUPPORTED == 5 && ISC_ERROR_LIMIT == 6,
              "status values");
static_assert(ISC_VOXEL_UINT8 == 1 && ISC_VOXEL_INT16 == 2 && ISC_VOXEL_UINT16 == 3 &&
                  ISC_VOXEL_FLOAT32 == 4,
              "voxel types");
static_assert(ISC_METHOD_BRUTE == 0 && ISC_METHOD_MINMAX == 1 && ISC_METHOD_PARC == 2 &&
                  ISC_METHOD_ISBS == 3 && ISC_METHOD_ISBS_FULL == 4,
              "methods");
static_assert(ISC_INTERSECT_SAMPLE == 0 && ISC_INTERSECT_LINEAR == 1 &&
                  ISC_INTERSECT_SECANT == 2 && ISC_INTERSECT_EXACT == 3,
              "intersect modes");
static_assert(ISC_PARAM_METHOD == 100 && ISC_PARAM_THREADS == 106 && ISC_PARAM_AMBIENT == 200 &&
                  ISC_PARAM_SHININESS == 203,
              "params");
static_assert(ISC_DEPTH_WINDOW_Z == 0 && ISC_DEPTH_EYE == 1, "depth modes");
static_assert(ISC_VOLUME_COPY == 1 && ISC_VOLUME_PREBUILD == 2 && ISC_VOLUME_MATRIX == 4, "");
static_assert(ISC_FRAME_BOTTOM_UP == 1, "");

// --- helpers -------------------------------------------------------------------------
std::string lower(std::string s) {
  for (char &c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

::testing::AssertionResult namesProblem(const char *msg, const std::vector<const char *> &words) {
  if (!msg) return ::testing::AssertionFailure() << "message is NULL";
  std::string m = lower(msg);
  if (m.empty()) return ::testing::AssertionFailure() << "message is empty";
  std::string list;
  for (const char *w : words) {
    if (m.find(lower(w)) != std::string::npos) return ::testing::AssertionSuccess();
    list += std::string(list.empty() ? "" : ", ") + "\"" + w + "\"";
  }
  return ::testing::AssertionFailure() << "message \"" << msg << "\" names none of " << list;
}

struct Voxels8 {
  std::vector<uint8_t> v = std::vector<uint8_t>(8 * 8 * 8);
  Voxels8() {
    for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(i * 7 % 251);
  }
};

isc_volume_desc validDesc(const Voxels8 &vox) {
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  d.type = ISC_VOXEL_UINT8;
  d.data = vox.v.data();
  d.data_bytes = vox.v.size();
  d.dims[0] = d.dims[1] = d.dims[2] = 8;
  return d;
}

#define EXPECT_CREATE_FAILS(desc_ptr, code, ...)                                      \
  do {                                                                                \
    isc_volume *v_ = isc_volume_create(desc_ptr);                                     \
    EXPECT_EQ(v_, nullptr) << "create must fail";                                     \
    isc_volume_destroy(v_);                                                           \
    EXPECT_EQ(isc_last_status(), code) << isc_last_error_message();                   \
    EXPECT_TRUE(namesProblem(isc_last_error_message(), {__VA_ARGS__}));               \
  } while (0)

#define EXPECT_CREATE_OK(desc_ptr)                                                    \
  do {                                                                                \
    isc_volume *v_ = isc_volume_create(desc_ptr);                                     \
    EXPECT_NE(v_, nullptr) << isc_last_error_message();                               \
    EXPECT_EQ(isc_last_status(), ISC_OK);                                             \
    EXPECT_STREQ(isc_last_error_message(), "");                                       \
    isc_volume_destroy(v_);                                                           \
  } while (0)

// --- status strings and versions -------------------------------------------------
TEST(StatusString, NamesEveryCode) {
  struct Code {
    isc_status s;
    const char *word;
  };
  const Code codes[] = {{ISC_OK, "ok"},
                        {ISC_ERROR_UNKNOWN, "unknown"},
                        {ISC_ERROR_INVALID_ARGUMENT, "argument"},
                        {ISC_ERROR_INVALID_OPERATION, "operation"},
                        {ISC_ERROR_OUT_OF_MEMORY, "memory"},
                        {ISC_ERROR_UNSUPPORTED, "support"},
                        {ISC_ERROR_LIMIT, "limit"}};
  const char *unknown = isc_status_string(static_cast<isc_status>(999));
  ASSERT_NE(unknown, nullptr);
  EXPECT_STREQ(unknown, "unknown status");
  EXPECT_STREQ(isc_status_string(static_cast<isc_status>(-1)), "unknown status");
  EXPECT_STREQ(isc_status_string(static_cast<isc_status>(7)), "unknown status");
  std::vector<std::string> seen;
  for (const Code &c : codes) {
    const char *s = isc_status_string(c.s);
    ASSERT_NE(s, nullptr);
    EXPECT_TRUE(namesProblem(s, {c.word})) << "code " << c.s;
    EXPECT_STRNE(s, unknown) << "code " << c.s << " is a known code";
    EXPECT_EQ(std::find(seen.begin(), seen.end(), s), seen.end()) << "duplicate string " << s;
    seen.push_back(s);
  }
}

TEST(Version, NumberAndStringMatchTheHeader) {
  EXPECT_EQ(isc_version_number(), unsigned(ISC_VERSION_NUMBER));
  EXPECT_EQ(ISC_VERSION_NUMBER, ISC_VERSION_MAJOR * 10000 + ISC_VERSION_MINOR * 100 + ISC_VERSION_PATCH);
  ASSERT_NE(isc_version_string(), nullptr);
  EXPECT_STREQ(isc_version_string(), ISC_VERSION_STRING);
  std::string expect = std::to_string(ISC_VERSION_MAJOR) + "." + std::to_string(ISC_VERSION_MINOR) +
                       "." + std::to_string(ISC_VERSION_PATCH);
  EXPECT_EQ(expect, ISC_VERSION_STRING);
#ifdef ISC_CMAKE_PROJECT_VERSION
  EXPECT_STREQ(ISC_CMAKE_PROJECT_VERSION, ISC_VERSION_STRING)
      << "CMakeLists.txt's project VERSION and the header's ISC_VERSION_* differ";
#endif
}

TEST(Init, FunctionsFillDefaultsAndAcceptNull) {
  isc_volume_desc d;
  std::memset(&d, 0xAB, sizeof d);
  isc_volume_desc_init(&d);
  EXPECT_EQ(d.struct_size, sizeof d);
  EXPECT_EQ(d.data, nullptr);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(d.strides[k], 0);
    EXPECT_EQ(d.spacing[k], 1.0);
    EXPECT_EQ(d.origin[k], 0.0);
  }
  EXPECT_EQ(d.rescale_slope, 1.0);
  EXPECT_EQ(d.rescale_intercept, 0.0);
  EXPECT_EQ(d.flags, 0u);
  EXPECT_EQ(d.max_voxels, ISC_DEFAULT_MAX_VOXELS);
  isc_frame_buffers fb;
  std::memset(&fb, 0xAB, sizeof fb);
  isc_frame_buffers_init(&fb);
  EXPECT_EQ(fb.struct_size, sizeof fb);
  EXPECT_EQ(fb.rgba, nullptr);
  EXPECT_EQ(fb.depth, nullptr);
  EXPECT_EQ(fb.depth_mode, ISC_DEPTH_WINDOW_Z);
  EXPECT_EQ(fb.flags, 0u);
  isc_frame_stats st;
  std::memset(&st, 0xAB, sizeof st);
  isc_frame_stats_init(&st);
  EXPECT_EQ(st.struct_size, sizeof st);
  EXPECT_EQ(st.rays_cast, 0u);
  EXPECT_EQ(st.ms_total, 0.0);
  isc_volume_desc_init(nullptr);
  isc_frame_buffers_init(nullptr);
  isc_frame_stats_init(nullptr);
  isc_volume_destroy(nullptr);
  isc_renderer_destroy(nullptr);
  EXPECT_EQ(isc_volume_memory_bytes(nullptr), 0u);
  EXPECT_STREQ(isc_volume_error_message(nullptr), "");
  EXPECT_STREQ(isc_renderer_error_message(nullptr), "");
}

// --- isc_volume_create ---------------------------------------------------------------
TEST(VolumeCreate, NullDescAndData) {
  Voxels8 vox;
  EXPECT_CREATE_FAILS(nullptr, ISC_ERROR_INVALID_ARGUMENT, "desc", "null");
  isc_volume_desc d = validDesc(vox);
  d.data = nullptr;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "data", "null");
}

TEST(VolumeCreate, SuccessClearsTheLastError) {
  Voxels8 vox;
  EXPECT_CREATE_FAILS(nullptr, ISC_ERROR_INVALID_ARGUMENT, "desc", "null");
  isc_volume_desc d = validDesc(vox);
  EXPECT_CREATE_OK(&d);
}

TEST(VolumeCreate, BadStructSize) {
  Voxels8 vox;
  for (uint32_t s : {0u, 4u, uint32_t(sizeof(isc_volume_desc) - 8)}) {
    SCOPED_TRACE(s);
    isc_volume_desc d = validDesc(vox);
    d.struct_size = s;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "struct_size", "size", "version");
  }
}

TEST(VolumeCreate, BadType) {
  Voxels8 vox;
  for (int t : {0, 5, 99, -1}) {
    SCOPED_TRACE(t);
    isc_volume_desc d = validDesc(vox);
    d.type = static_cast<isc_voxel_type>(t);
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "type");
  }
}

TEST(VolumeCreate, BadDims) {
  Voxels8 vox;
  for (int axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    isc_volume_desc d = validDesc(vox);
    d.dims[axis] = 0;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "dim");
    d = validDesc(vox);
    d.data_bytes = 0;
    d.dims[axis] = uint64_t(ISC_MAX_DIM) + 1;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "dim");
    d.dims[axis] = uint64_t(1) << 40;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "dim");
  }
  // A product that wraps around to 0 in 64 bits (2^40 cubed = 2^120).
  isc_volume_desc d = validDesc(vox);
  d.data_bytes = 0;
  d.dims[0] = d.dims[1] = d.dims[2] = uint64_t(1) << 40;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "dim", "overflow");
  // ... and one that wraps to a small number: (2^32+1)^2 * 2^...: still > MAX_DIM.
  d.dims[0] = (uint64_t(1) << 32) + 1;
  d.dims[1] = (uint64_t(1) << 32) - 1;
  d.dims[2] = 1;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "dim", "overflow");
  // 1-voxel axes are valid.
  std::vector<uint8_t> one(8, 3);
  d = validDesc(vox);
  d.data = one.data();
  d.data_bytes = one.size();
  d.dims[0] = 8;
  d.dims[1] = 1;
  d.dims[2] = 1;
  EXPECT_CREATE_OK(&d);
}

TEST(VolumeCreate, MaxVoxelsGivesLimit) {
  Voxels8 vox;
  isc_volume_desc d = validDesc(vox);
  d.max_voxels = 511;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_LIMIT, "max_voxels", "limit", "voxels");
  d.max_voxels = 512;
  EXPECT_CREATE_OK(&d);
  // The default cap (2^34) against valid dims of 2^48 voxels: the limit is
  // checked before any voxel is read (data points at 512 bytes only).
  d = validDesc(vox);
  d.data_bytes = 0;
  d.dims[0] = d.dims[1] = d.dims[2] = ISC_MAX_DIM;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_LIMIT, "max_voxels", "limit", "voxels");
}

TEST(VolumeCreate, DataBytesTooSmall) {
  Voxels8 vox;
  isc_volume_desc d = validDesc(vox);
  d.data_bytes = 511;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "data_bytes", "bytes", "small", "buffer");
  d.data_bytes = 512;
  EXPECT_CREATE_OK(&d);
  // int16: 2 bytes per voxel.
  std::vector<int16_t> v16(512, 7);
  d.type = ISC_VOXEL_INT16;
  d.data = v16.data();
  d.data_bytes = 1023;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "data_bytes", "bytes", "small", "buffer");
  d.data_bytes = 1024;
  EXPECT_CREATE_OK(&d);
  // Padded strides: the addressed extent is 7*1 + 7*10 + 7*100 + 1 = 778.
  std::vector<uint8_t> padded(778, 1);
  d = validDesc(vox);
  d.data = padded.data();
  d.strides[0] = 1;
  d.strides[1] = 10;
  d.strides[2] = 100;
  d.data_bytes = 777;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "data_bytes", "bytes", "small", "buffer");
  d.data_bytes = 778;
  EXPECT_CREATE_OK(&d);
}

TEST(VolumeCreate, BadStrides) {
  Voxels8 vox;
  std::vector<uint8_t> big(8 * 8 * 8 * 8, 1);
  struct S {
    isc_voxel_type t;
    int64_t s[3];
    const char *why;
  };
  const S bad[] = {
      {ISC_VOXEL_UINT8, {-1, 8, 64}, "negative"},
      {ISC_VOXEL_UINT8, {1, -8, 64}, "negative"},
      {ISC_VOXEL_INT16, {1, 16, 128}, "smaller than the voxel"},
      {ISC_VOXEL_FLOAT32, {4, 32, 3}, "smaller than the voxel"},
      {ISC_VOXEL_UINT8, {1, 4, 64}, "rows overlap"},
      {ISC_VOXEL_UINT8, {1, 8, 32}, "slices overlap"},
      {ISC_VOXEL_UINT8, {1, 1, 1}, "all equal"},
      {ISC_VOXEL_INT16, {16, 2, 64}, "x overlaps z"},
  };
  for (const S &c : bad) {
    SCOPED_TRACE(c.why);
    isc_volume_desc d = validDesc(vox);
    d.type = c.t;
    d.data = big.data();
    d.data_bytes = big.size();
    for (int k = 0; k < 3; ++k) d.strides[k] = c.s[k];
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "stride", "overlap");
  }
  // Valid: transposed axes (y fastest), padded rows, z fastest.
  const S good[] = {{ISC_VOXEL_UINT8, {8, 1, 64}, "y fastest"},
                    {ISC_VOXEL_UINT8, {1, 9, 80}, "padded"},
                    {ISC_VOXEL_INT16, {16, 128, 2}, "z fastest"},
                    {ISC_VOXEL_FLOAT32, {4, 32, 256}, "packed, explicit"}};
  for (const S &c : good) {
    SCOPED_TRACE(c.why);
    isc_volume_desc d = validDesc(vox);
    d.type = c.t;
    d.data = big.data();
    d.data_bytes = big.size();
    for (int k = 0; k < 3; ++k) d.strides[k] = c.s[k];
    EXPECT_CREATE_OK(&d);
  }
  // Axes must nest (the header's rule): 3 x 2 voxels at strides 2 and 3
  // interleave at bytes 0, 2, 4 and 3, 5, 7 without overlapping, and are
  // refused all the same.
  isc_volume_desc d = validDesc(vox);
  d.data = big.data();
  d.data_bytes = big.size();
  d.dims[0] = 3;
  d.dims[1] = 2;
  d.dims[2] = 1;
  d.strides[0] = 2;
  d.strides[1] = 3;
  d.strides[2] = 64;
  EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "stride", "overlap");
}

TEST(VolumeCreate, BadSpacing) {
  Voxels8 vox;
  for (int axis = 0; axis < 3; ++axis)
    for (double s : {0.0, -1.0, kNaN, kInf, -kInf}) {
      SCOPED_TRACE(std::to_string(axis) + ": " + std::to_string(s));
      isc_volume_desc d = validDesc(vox);
      d.spacing[axis] = s;
      EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "spacing");
    }
  // Spacings far apart in scale are invertible; the test of that must not
  // overflow (1e-200 with 1e100 on the other axes has determinant 1, and
  // was called singular). One whose inverse passes double's range is
  // refused for that.
  const double far[][3] = {{1e-200, 1e100, 1e100}, {1e300, 1e-300, 1.0}, {1e-100, 1e-100, 1e-100}};
  for (const auto &sp : far) {
    isc_volume_desc ok = validDesc(vox);
    for (int a = 0; a < 3; ++a) ok.spacing[a] = sp[a];
    EXPECT_CREATE_OK(&ok);
  }
  isc_volume_desc tiny = validDesc(vox);
  for (double &sp : tiny.spacing) sp = 1e-110;
  EXPECT_CREATE_FAILS(&tiny, ISC_ERROR_INVALID_ARGUMENT, "inverse", "double");
  // With ISC_VOLUME_MATRIX, spacing and origin are ignored.
  isc_volume_desc d = validDesc(vox);
  d.flags = ISC_VOLUME_MATRIX;
  for (int i = 0; i < 16; ++i) d.index_to_world[i] = (i % 5 == 0) ? 1.0 : 0.0;
  d.spacing[0] = 0;
  d.origin[1] = kNaN;
  EXPECT_CREATE_OK(&d);
}

TEST(VolumeCreate, BadOriginAndMatrix) {
  Voxels8 vox;
  for (double o : {kNaN, kInf}) {
    isc_volume_desc d = validDesc(vox);
    d.origin[2] = o;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "origin", "matrix", "finite");
  }
  auto withMatrix = [&](void (*edit)(double *)) {
    isc_volume_desc d = validDesc(vox);
    d.flags = ISC_VOLUME_MATRIX;
    for (int i = 0; i < 16; ++i) d.index_to_world[i] = (i % 5 == 0) ? 2.0 : 0.0;
    d.index_to_world[15] = 1.0;
    d.index_to_world[12] = 5.0;  // a translation
    edit(d.index_to_world);
    return d;
  };
  struct M {
    const char *why;
    void (*edit)(double *);
  };
  const M bad[] = {
      {"NaN entry", [](double *m) { m[5] = std::numeric_limits<double>::quiet_NaN(); }},
      {"inf translation", [](double *m) { m[13] = std::numeric_limits<double>::infinity(); }},
      {"zero column (singular)", [](double *m) { m[0] = m[1] = m[2] = 0; }},
      {"two equal columns (singular)", [](double *m) { m[4] = m[0]; m[5] = m[1]; m[6] = m[2]; }},
      {"projective last row", [](double *m) { m[3] = 0.5; }},
      {"last row w != 1", [](double *m) { m[15] = 2.0; }},
      {"all zero", [](double *m) { for (int i = 0; i < 16; ++i) m[i] = 0; }},
  };
  for (const M &c : bad) {
    SCOPED_TRACE(c.why);
    isc_volume_desc d = withMatrix(c.edit);
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "matrix", "index_to_world");
  }
  isc_volume_desc shear = withMatrix([](double *m) { m[8] = 0.7; m[9] = -0.3; });
  EXPECT_CREATE_OK(&shear);
}

TEST(VolumeCreate, BadRescale) {
  Voxels8 vox;
  for (double s : {0.0, -1.0, kNaN, kInf}) {
    SCOPED_TRACE(s);
    isc_volume_desc d = validDesc(vox);
    d.rescale_slope = s;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "rescale", "slope");
  }
  for (double b : {kNaN, kInf, -kInf}) {
    SCOPED_TRACE(b);
    isc_volume_desc d = validDesc(vox);
    d.rescale_intercept = b;
    EXPECT_CREATE_FAILS(&d, ISC_ERROR_INVALID_ARGUMENT, "rescale", "intercept");
  }
}

// --- volume queries -------------------------------------------------------------------
TEST(Volume, ValueRangeAndMemory) {
  Voxels8 vox;
  isc_volume_desc d = validDesc(vox);
  d.rescale_slope = 2;
  d.rescale_intercept = -10;
  VolumePtr v(isc_volume_create(&d));
  ASSERT_TRUE(v) << isc_last_error_message();
  double lo = 1234, hi = 5678;
  EXPECT_EQ(isc_volume_value_range(v.get(), &lo, &hi), ISC_OK);
  uint8_t mn = *std::min_element(vox.v.begin(), vox.v.end());
  uint8_t mx = *std::max_element(vox.v.begin(), vox.v.end());
  EXPECT_EQ(lo, mn * 2.0 - 10);
  EXPECT_EQ(hi, mx * 2.0 - 10);
  EXPECT_STREQ(isc_volume_error_message(v.get()), "");

  lo = 1234;
  hi = 5678;
  EXPECT_EQ(isc_volume_value_range(nullptr, &lo, &hi), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_volume_value_range(v.get(), nullptr, &hi), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(hi, 5678) << "a failed call writes no output";
  EXPECT_TRUE(namesProblem(isc_volume_error_message(v.get()), {"null", "min", "pointer"}));
  EXPECT_EQ(isc_volume_value_range(v.get(), &lo, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(lo, 1234) << "a failed call writes no output";
  EXPECT_TRUE(namesProblem(isc_volume_error_message(v.get()), {"null", "max", "pointer"}));
  // The volume still works.
  EXPECT_EQ(isc_volume_value_range(v.get(), &lo, &hi), ISC_OK);
  EXPECT_EQ(lo, mn * 2.0 - 10);

  // Zero-copy holds less than the voxels of a large volume; a copy at least them.
  std::vector<uint8_t> big(64 * 64 * 64, 9);
  isc_volume_desc b = validDesc(vox);
  b.data = big.data();
  b.data_bytes = big.size();
  b.dims[0] = b.dims[1] = b.dims[2] = 64;
  VolumePtr zc(isc_volume_create(&b));
  ASSERT_TRUE(zc);
  EXPECT_GT(isc_volume_memory_bytes(zc.get()), 0u);
  EXPECT_LT(isc_volume_memory_bytes(zc.get()), big.size()) << "zero-copy must not count the caller's buffer";
  b.flags = ISC_VOLUME_COPY;
  VolumePtr cp(isc_volume_create(&b));
  ASSERT_TRUE(cp);
  EXPECT_GE(isc_volume_memory_bytes(cp.get()), big.size());
  b.flags = ISC_VOLUME_PREBUILD;
  VolumePtr pb(isc_volume_create(&b));
  ASSERT_TRUE(pb);
  EXPECT_GT(isc_volume_memory_bytes(pb.get()), isc_volume_memory_bytes(zc.get()))
      << "a prebuilt min-max map is held by the volume";
}

TEST(Volume, CopyOutlivesTheCallersBuffer) {
  AnalyticVolume s = sphereField(16, 16, 16, {1, 1, 1}, {7.5, 7.5, 7.5}, 5);
  isc_volume_desc d;
  isc_volume_desc_init(&d);
  std::vector<float> data = s.data;
  d.type = ISC_VOXEL_FLOAT32;
  d.data = data.data();
  d.data_bytes = data.size() * 4;
  d.dims[0] = d.dims[1] = d.dims[2] = 16;
  d.flags = ISC_VOLUME_COPY;
  VolumePtr v(isc_volume_create(&d));
  ASSERT_TRUE(v);
  RendererPtr r(isc_renderer_create(20, 20));
  ASSERT_TRUE(r);
  isc_camera cam = lookAt({7.5, -40, 7.5}, {7.5, 7.5, 7.5}, {0, 0, 1}, 30, 1, 1, 100);
  ASSERT_EQ(isc_renderer_set_camera(r.get(), &cam), ISC_OK);
  ASSERT_EQ(setSurface(r.get(), 0), ISC_OK);
  Frame a = renderFrame(r.get(), v.get(), 20, 20);
  ASSERT_EQ(a.status, ISC_OK);
  std::fill(data.begin(), data.end(), -100.0f);  // the copy must not see this
  Frame b = renderFrame(r.get(), v.get(), 20, 20);
  EXPECT_EQ(a.rgba, b.rgba);
}

// --- camera helpers ----------------------------------------------------------------------
struct CamArgs {
  double eye[3] = {0, -10, 0}, center[3] = {0, 0, 0}, up[3] = {0, 0, 1};
  double fovy = 40, aspect = 1.5, zn = 1, zf = 100, hh = 5;
};

void expectCameraFails(const CamArgs &a, bool orthoCam, const char *why, bool nullCam = false,
                       int nullVec = -1) {
  SCOPED_TRACE(std::string(orthoCam ? "ortho: " : "look_at: ") + why);
  isc_camera cam;
  std::memset(&cam, 0x5A, sizeof cam);
  isc_camera before = cam;
  const double *e = nullVec == 0 ? nullptr : a.eye;
  const double *c = nullVec == 1 ? nullptr : a.center;
  const double *u = nullVec == 2 ? nullptr : a.up;
  isc_status st = orthoCam ? isc_camera_ortho(nullCam ? nullptr : &cam, e, c, u, a.hh, a.aspect, a.zn, a.zf)
                           : isc_camera_look_at(nullCam ? nullptr : &cam, e, c, u, a.fovy, a.aspect, a.zn, a.zf);
  EXPECT_EQ(st, ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(std::memcmp(&cam, &before, sizeof cam), 0) << "*camera must be left unchanged";
}

TEST(Camera, LookAtAndOrthoRejectBadInput) {
  for (bool o : {false, true}) {
    CamArgs ok;
    isc_camera cam;
    EXPECT_EQ(o ? isc_camera_ortho(&cam, ok.eye, ok.center, ok.up, ok.hh, ok.aspect, ok.zn, ok.zf)
                : isc_camera_look_at(&cam, ok.eye, ok.center, ok.up, ok.fovy, ok.aspect, ok.zn, ok.zf),
              ISC_OK);
    expectCameraFails(ok, o, "NULL camera", true);
    expectCameraFails(ok, o, "NULL eye", false, 0);
    expectCameraFails(ok, o, "NULL center", false, 1);
    expectCameraFails(ok, o, "NULL up", false, 2);
    CamArgs a;
    a.eye[0] = kNaN;
    expectCameraFails(a, o, "NaN eye");
    a = CamArgs();
    a.center[2] = kInf;
    expectCameraFails(a, o, "inf center");
    a = CamArgs();
    a.up[1] = kNaN;
    expectCameraFails(a, o, "NaN up");
    a = CamArgs();
    std::memcpy(a.center, a.eye, sizeof a.eye);
    expectCameraFails(a, o, "eye == center");
    a = CamArgs();
    a.up[0] = 0; a.up[1] = 3; a.up[2] = 0;  // along the view direction
    expectCameraFails(a, o, "up parallel to the view direction");
    a = CamArgs();
    a.up[0] = a.up[1] = a.up[2] = 0;
    expectCameraFails(a, o, "zero up");
    for (double asp : {0.0, -1.0, kNaN, kInf}) {
      a = CamArgs();
      a.aspect = asp;
      expectCameraFails(a, o, "bad aspect");
    }
    a = CamArgs();
    a.zn = a.zf = 10;
    expectCameraFails(a, o, "near == far");
    a = CamArgs();
    a.zn = 50;
    a.zf = 10;
    expectCameraFails(a, o, "near > far");
    a = CamArgs();
    a.zf = kInf;
    expectCameraFails(a, o, "infinite far");
    a = CamArgs();
    a.zn = kNaN;
    expectCameraFails(a, o, "NaN near");
  }
  CamArgs a;
  for (double f : {0.0, 180.0, -10.0, 200.0, kNaN}) {
    a = CamArgs();
    a.fovy = f;
    expectCameraFails(a, false, "bad fovy");
  }
  for (double zn : {0.0, -1.0}) {
    a = CamArgs();
    a.zn = zn;
    expectCameraFails(a, false, "perspective near <= 0");
  }
  for (double hh : {0.0, -2.0, kNaN, kInf}) {
    a = CamArgs();
    a.hh = hh;
    expectCameraFails(a, true, "bad half_height");
  }
  // A half width (half_height * aspect) past double's range would scale x
  // by 0: every point on one column of the image.
  a = CamArgs();
  a.hh = 1e300;
  a.aspect = 1e10;
  expectCameraFails(a, true, "half width overflows");
  // Orthographic: z_near may be <= 0.
  a = CamArgs();
  a.zn = -5;
  isc_camera cam;
  EXPECT_EQ(isc_camera_ortho(&cam, a.eye, a.center, a.up, a.hh, a.aspect, a.zn, a.zf), ISC_OK);
}

TEST(Camera, LookAtBuildsGluMatrices) {
  // gluLookAt(0,-10,0, 0,0,0, 0,0,1) + gluPerspective(90, 2, 1, 3).
  isc_camera c;
  double eye[3] = {0, -10, 0}, center[3] = {0, 0, 0}, up[3] = {0, 0, 1};
  ASSERT_EQ(isc_camera_look_at(&c, eye, center, up, 90, 2, 1, 3), ISC_OK);
  // World +y is the view direction (-z eye), +z is up, +x is right.
  const double view[16] = {1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, -10, 1};
  const double proj[16] = {0.5, 0, 0, 0, 0, 1, 0, 0, 0, 0, -2, -1, 0, 0, -3, 0};
  for (int i = 0; i < 16; ++i) {
    EXPECT_NEAR(c.view[i], view[i], 1e-12) << "view[" << i << "]";
    EXPECT_NEAR(c.projection[i], proj[i], 1e-12) << "projection[" << i << "]";
  }
  // glOrtho(-4, 4, -2, 2, 1, 3) with the same look-at.
  ASSERT_EQ(isc_camera_ortho(&c, eye, center, up, 2, 2, 1, 3), ISC_OK);
  const double orth[16] = {0.25, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, -1, 0, 0, 0, -2, 1};
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(c.projection[i], orth[i], 1e-12) << "ortho[" << i << "]";
}

// --- renderer ----------------------------------------------------------------------------
class RendererStatus : public ::testing::Test {
 protected:
  static constexpr uint32_t kW = 24, kH = 20;
  void SetUp() override {
    sphere_ = sphereField(16, 16, 16, {1, 1, 1}, {7.4, 7.6, 7.5}, 5.5);
    vol_ = makeVolume(sphere_);
    ASSERT_TRUE(vol_) << isc_last_error_message();
    r_.reset(isc_renderer_create(kW, kH));
    ASSERT_TRUE(r_) << isc_last_error_message();
    EXPECT_EQ(isc_last_status(), ISC_OK);
    Vec3 lo, hi;
    sphere_.worldBounds(&lo, &hi);
    cam_ = orbitCamera(lo, hi, 30, 20, 30, double(kW) / kH, 3);
    ASSERT_EQ(isc_renderer_set_camera(r_.get(), &cam_), ISC_OK);
    ASSERT_EQ(setSurface(r_.get(), 0.0, 0.9f, 0.5f, 0.3f, 1.0f), ISC_OK);
    ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_THREADS, 1), ISC_OK);
    const float bg[4] = {0.1f, 0.2f, 0.3f, 1.0f};
    ASSERT_EQ(isc_renderer_set_background(r_.get(), bg), ISC_OK);
    before_ = snap();
    ASSERT_EQ(before_.status, ISC_OK) << before_.message;
    int hits = 0;
    for (float d : before_.depth) hits += std::isfinite(d);
    ASSERT_GT(hits, 20) << "the sphere must be in view for the checks to mean anything";
  }
  Frame snap() { return renderFrame(r_.get(), vol_.get(), kW, kH, ISC_DEPTH_EYE); }
  // The renderer must render exactly what it rendered before the failed call.
  void expectUnchanged(const char *after) {
    Frame now = snap();
    ASSERT_EQ(now.status, ISC_OK) << now.message;
    EXPECT_EQ(now.rgba, before_.rgba) << "image changed after " << after;
    EXPECT_EQ(std::memcmp(now.depth.data(), before_.depth.data(), now.depth.size() * 4), 0)
        << "depth changed after " << after;
    EXPECT_EQ(now.stats.rays_cast + now.stats.rays_ruled_out, uint64_t(kW) * kH)
        << "viewport changed after " << after;
  }
  std::string msg() { return isc_renderer_error_message(r_.get()); }

  AnalyticVolume sphere_;
  VolumePtr vol_;
  RendererPtr r_;
  isc_camera cam_;
  Frame before_;
};

TEST(RendererCreate, BadViewport) {
  const uint32_t bad[][2] = {{0, 10}, {10, 0}, {0, 0}, {ISC_MAX_VIEWPORT + 1, 10}, {10, ISC_MAX_VIEWPORT + 1},
                             {0xFFFFFFFFu, 0xFFFFFFFFu}};
  for (const auto &b : bad) {
    SCOPED_TRACE(std::to_string(b[0]) + "x" + std::to_string(b[1]));
    isc_renderer *r = isc_renderer_create(b[0], b[1]);
    EXPECT_EQ(r, nullptr);
    isc_renderer_destroy(r);
    EXPECT_EQ(isc_last_status(), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(isc_last_error_message(), {"viewport", "width", "height", "size"}));
  }
  isc_renderer *r = isc_renderer_create(ISC_MAX_VIEWPORT, 1);
  EXPECT_NE(r, nullptr) << isc_last_error_message();
  EXPECT_EQ(isc_last_status(), ISC_OK);
  EXPECT_STREQ(isc_last_error_message(), "");
  isc_renderer_destroy(r);
}

TEST_F(RendererStatus, SetViewport) {
  EXPECT_EQ(isc_renderer_set_viewport(nullptr, 10, 10), ISC_ERROR_INVALID_ARGUMENT);
  const uint32_t bad[][2] = {{0, 10}, {10, 0}, {ISC_MAX_VIEWPORT + 1, 10}, {10, ISC_MAX_VIEWPORT + 1}};
  for (const auto &b : bad) {
    SCOPED_TRACE(std::to_string(b[0]) + "x" + std::to_string(b[1]));
    EXPECT_EQ(isc_renderer_set_viewport(r_.get(), b[0], b[1]), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"viewport", "width", "height", "size"}));
    expectUnchanged("a failed set_viewport");
  }
  // A valid resize and back gives the same frame.
  ASSERT_EQ(isc_renderer_set_viewport(r_.get(), 50, 7), ISC_OK);
  Frame f = renderFrame(r_.get(), vol_.get(), 50, 7);
  EXPECT_EQ(f.stats.rays_cast + f.stats.rays_ruled_out, 350u);
  ASSERT_EQ(isc_renderer_set_viewport(r_.get(), kW, kH), ISC_OK);
  expectUnchanged("resizing back");
}

TEST_F(RendererStatus, SetCamera) {
  EXPECT_EQ(isc_renderer_set_camera(nullptr, &cam_), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_camera(r_.get(), nullptr), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"camera", "null"}));
  struct C {
    const char *why;
    void (*edit)(isc_camera *);
  };
  const C bad[] = {
      {"NaN in view", [](isc_camera *c) { c->view[5] = std::numeric_limits<double>::quiet_NaN(); }},
      {"inf in projection", [](isc_camera *c) { c->projection[0] = std::numeric_limits<double>::infinity(); }},
      {"zero projection", [](isc_camera *c) { std::memset(c->projection, 0, sizeof c->projection); }},
      {"zero view", [](isc_camera *c) { std::memset(c->view, 0, sizeof c->view); }},
      {"singular product (projection row 2 = row 3)",
       [](isc_camera *c) {
         for (int col = 0; col < 4; ++col) c->projection[col * 4 + 2] = c->projection[col * 4 + 3];
       }},
  };
  for (const C &c : bad) {
    SCOPED_TRACE(c.why);
    isc_camera cam = cam_;
    c.edit(&cam);
    EXPECT_EQ(isc_renderer_set_camera(r_.get(), &cam), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"camera", "matrix", "matrices", "finite", "singular", "invertible"}));
    expectUnchanged(c.why);
  }
}

TEST_F(RendererStatus, SetIsosurfaces) {
  isc_isosurface s[ISC_MAX_ISOSURFACES + 1];
  for (auto &x : s) x = {0.0f, {1, 1, 1, 1}};
  EXPECT_EQ(isc_renderer_set_isosurfaces(nullptr, s, 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_isosurfaces(r_.get(), nullptr, 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"surface", "null"}));
  expectUnchanged("NULL surfaces");
  EXPECT_EQ(isc_renderer_set_isosurfaces(r_.get(), s, ISC_MAX_ISOSURFACES + 1), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"count", "surfaces", "max"}));
  expectUnchanged("too many surfaces");
  // Up to ISC_MAX_ISOSURFACES valid surfaces are accepted since v0.3.
  for (uint32_t n : {2u, 3u, ISC_MAX_ISOSURFACES}) {
    SCOPED_TRACE(n);
    for (uint32_t i = 0; i < n; ++i) s[i].value = -1.0f + 0.5f * i;
    EXPECT_EQ(isc_renderer_set_isosurfaces(r_.get(), s, n), ISC_OK);
  }
  ASSERT_EQ(setSurface(r_.get(), 0.0, 0.9f, 0.5f, 0.3f, 1.0f), ISC_OK);
  expectUnchanged("setting several surfaces, then the first one again");
  struct B {
    const char *why;
    isc_isosurface s;
    std::vector<const char *> words;
  };
  const B bad[] = {
      {"NaN value", {kNaNf, {1, 1, 1, 1}}, {"value", "finite", "iso"}},
      {"inf value", {kInff, {1, 1, 1, 1}}, {"value", "finite", "iso"}},
      {"-inf value", {-kInff, {1, 1, 1, 1}}, {"value", "finite", "iso"}},
      {"negative colour", {0, {-0.1f, 1, 1, 1}}, {"colo", "rgba"}},
      {"colour > 1", {0, {1, 1.5f, 1, 1}}, {"colo", "rgba"}},
      {"NaN alpha", {0, {1, 1, 1, kNaNf}}, {"colo", "rgba", "alpha"}},
      {"alpha > 1", {0, {1, 1, 1, 2.0f}}, {"colo", "rgba", "alpha"}},
  };
  for (const B &b : bad) {
    SCOPED_TRACE(b.why);
    EXPECT_EQ(isc_renderer_set_isosurfaces(r_.get(), &b.s, 1), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), b.words));
    expectUnchanged(b.why);
  }
}

TEST_F(RendererStatus, SetBackground) {
  const float ok[4] = {0, 0, 0, 0};
  EXPECT_EQ(isc_renderer_set_background(nullptr, ok), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_set_background(r_.get(), nullptr), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"background", "null", "rgba"}));
  const float bad[][4] = {{kNaNf, 0, 0, 1}, {0, -0.5f, 0, 1}, {0, 0, 1.5f, 1}, {0, 0, 0, kInff}};
  for (const auto &b : bad) {
    EXPECT_EQ(isc_renderer_set_background(r_.get(), b), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"background", "colo", "rgba"}));
    expectUnchanged("a bad background");
  }
}

// The documented parameters: type, bounds, default.
struct ParamDoc {
  isc_param p;
  const char *name;
  bool is_float;
  double min, max, def;
};
const ParamDoc kParams[] = {
    {ISC_PARAM_METHOD, "METHOD", false, 0, 4, ISC_METHOD_MINMAX},
    {ISC_PARAM_INTERSECT, "INTERSECT", false, 0, 3, ISC_INTERSECT_EXACT},
    {ISC_PARAM_SECANT_STEPS, "SECANT_STEPS", false, 1, 16, 2},
    {ISC_PARAM_STEP, "STEP", true, 1.0 / 64, 16, 1},
    {ISC_PARAM_MINMAX_NODE, "MINMAX_NODE", false, 2, 64, 4},
    {ISC_PARAM_MINMAX_BETA, "MINMAX_BETA", true, 0, 64, 0},
    {ISC_PARAM_THREADS, "THREADS", false, 0, 256, 0},
    {ISC_PARAM_BRICK, "BRICK", false, 0, 2, ISC_BRICK_AUTO},
    {ISC_PARAM_OPACITY_THRESHOLD, "OPACITY_THRESHOLD", true, 0, 1, 0.95},
    {ISC_PARAM_POLY_BACKEND, "POLY_BACKEND", false, 0, 1, ISC_POLY_CPU},
    {ISC_PARAM_BSURF_BLOCK, "BSURF_BLOCK", false, 1, 16, 2},
    {ISC_PARAM_BSURF_MARGIN, "BSURF_MARGIN", true, 0, 1024, 4},
    {ISC_PARAM_BSURF_MAX_ANGLE, "BSURF_MAX_ANGLE", true, 0, 180, 30},
    {ISC_PARAM_PARC_CELL, "PARC_CELL", false, 2, 16, 4},
    {ISC_PARAM_BSURF_CUT_VIEWS, "BSURF_CUT_VIEWS", false, 0, 1, 0},
    {ISC_PARAM_AMBIENT, "AMBIENT", true, 0, 1, 0.15},
    {ISC_PARAM_DIFFUSE, "DIFFUSE", true, 0, 1, 0.75},
    {ISC_PARAM_SPECULAR, "SPECULAR", true, 0, 1, 0.25},
    {ISC_PARAM_SHININESS, "SHININESS", true, 1, 1024, 32},
    {ISC_PARAM_CAP, "CAP", false, 0, 1, 1},
    {ISC_PARAM_CAP_LEVEL, "CAP_LEVEL", true, -1e30, 1e30, 0},
    {ISC_PARAM_CAP_WIDTH, "CAP_WIDTH", true, 0, 1e30, 0},
};
const int kUnknownParams[] = {0, -1, 99, 109, 150, 199, 204, 299, 306, 399, 403, 999, 0x7FFFFFFF};

TEST(ParamBounds, EveryParameterAsDocumented) {
  for (const ParamDoc &d : kParams) {
    SCOPED_TRACE(d.name);
    double mn = -1e300, mx = -1e300, def = -1e300;
    int isf = -7;
    ASSERT_EQ(isc_param_bounds(d.p, &mn, &mx, &def, &isf), ISC_OK);
    EXPECT_EQ(isf != 0, d.is_float);
    if (d.p == ISC_PARAM_METHOD) {
      // The header does not say whether the reserved methods are in bounds.
      EXPECT_EQ(mn, 0);
      EXPECT_GE(mx, 1);
      EXPECT_LE(mx, 4);
    } else {
      EXPECT_NEAR(mn, d.min, 1e-7);
      EXPECT_NEAR(mx, d.max, 1e-7);
    }
    EXPECT_NEAR(def, d.def, 1e-7);
    // Any output may be NULL.
    EXPECT_EQ(isc_param_bounds(d.p, nullptr, nullptr, nullptr, nullptr), ISC_OK);
    EXPECT_EQ(isc_param_bounds(d.p, &mn, nullptr, nullptr, nullptr), ISC_OK);
  }
  for (int p : kUnknownParams) {
    SCOPED_TRACE(p);
    double mn = 42, mx = 43, def = 44;
    int isf = 45;
    EXPECT_EQ(isc_param_bounds(static_cast<isc_param>(p), &mn, &mx, &def, &isf), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mn, 42);
    EXPECT_EQ(mx, 43);
    EXPECT_EQ(def, 44);
    EXPECT_EQ(isf, 45);
  }
}

TEST_F(RendererStatus, ParamDefaultsOnAFreshRenderer) {
  RendererPtr fresh(isc_renderer_create(8, 8));
  ASSERT_TRUE(fresh);
  for (const ParamDoc &d : kParams) {
    SCOPED_TRACE(d.name);
    if (d.is_float) {
      float v = -1;
      ASSERT_EQ(isc_renderer_get_float(fresh.get(), d.p, &v), ISC_OK);
      EXPECT_NEAR(v, d.def, 1e-6);
    } else {
      int32_t v = -1;
      ASSERT_EQ(isc_renderer_get_int(fresh.get(), d.p, &v), ISC_OK);
      EXPECT_EQ(v, int32_t(d.def));
    }
  }
}

TEST_F(RendererStatus, SetIntRejectsAndKeepsTheOldValue) {
  EXPECT_EQ(isc_renderer_set_int(nullptr, ISC_PARAM_THREADS, 1), ISC_ERROR_INVALID_ARGUMENT);
  for (int p : kUnknownParams) {
    SCOPED_TRACE(p);
    EXPECT_EQ(isc_renderer_set_int(r_.get(), static_cast<isc_param>(p), 1), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"param", "unknown"}));
  }
  for (const ParamDoc &d : kParams) {
    SCOPED_TRACE(d.name);
    if (d.is_float) {
      float before = -1, after = -2;
      ASSERT_EQ(isc_renderer_get_float(r_.get(), d.p, &before), ISC_OK);
      EXPECT_EQ(isc_renderer_set_int(r_.get(), d.p, 1), ISC_ERROR_INVALID_ARGUMENT) << "float parameter via set_int";
      EXPECT_TRUE(namesProblem(msg().c_str(), {"float", "type", "param", "int"}));
      ASSERT_EQ(isc_renderer_get_float(r_.get(), d.p, &after), ISC_OK);
      EXPECT_EQ(before, after);
      continue;
    }
    double mn, mx;
    ASSERT_EQ(isc_param_bounds(d.p, &mn, &mx, nullptr, nullptr), ISC_OK);
    std::vector<int64_t> out = {int64_t(mn) - 1, int64_t(mx) + 1, int64_t(INT32_MIN), int64_t(INT32_MAX)};
    if (d.p == ISC_PARAM_METHOD) out = {-1, 5, 100, INT32_MIN};
    for (int64_t v : out) {
      SCOPED_TRACE(v);
      int32_t before = -99, after = -98;
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &before), ISC_OK);
      EXPECT_EQ(isc_renderer_set_int(r_.get(), d.p, int32_t(v)), ISC_ERROR_INVALID_ARGUMENT);
      EXPECT_TRUE(namesProblem(msg().c_str(), {"bound", "range", "invalid", "unknown", d.name}));
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &after), ISC_OK);
      EXPECT_EQ(before, after) << "a failed set_int must keep the old value";
    }
    // The bounds themselves are accepted (the GL backend only with OSMesa).
    if (d.p != ISC_PARAM_POLY_BACKEND || isc_has_feature(ISC_FEATURE_OSMESA)) {
      int32_t before;
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &before), ISC_OK);
      EXPECT_EQ(isc_renderer_set_int(r_.get(), d.p, int32_t(mn)), ISC_OK) << msg();
      EXPECT_EQ(isc_renderer_set_int(r_.get(), d.p, int32_t(mx)), ISC_OK) << msg();
      int32_t v;
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &v), ISC_OK);
      EXPECT_EQ(v, int32_t(mx));
      ASSERT_EQ(isc_renderer_set_int(r_.get(), d.p, before), ISC_OK);
    }
  }
  // Without OSMesa the GL backend is UNSUPPORTED, and the backend stays.
  if (!isc_has_feature(ISC_FEATURE_OSMESA)) {
    EXPECT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_POLY_BACKEND, ISC_POLY_GL), ISC_ERROR_UNSUPPORTED);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"OSMesa", "support"}));
    int32_t v = -1;
    ASSERT_EQ(isc_renderer_get_int(r_.get(), ISC_PARAM_POLY_BACKEND, &v), ISC_OK);
    EXPECT_EQ(v, ISC_POLY_CPU);
  }
  ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_METHOD, ISC_METHOD_MINMAX), ISC_OK);
  ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_THREADS, 1), ISC_OK);
  expectUnchanged("the failed set_int calls");
}

TEST_F(RendererStatus, SetFloatRejectsAndKeepsTheOldValue) {
  EXPECT_EQ(isc_renderer_set_float(nullptr, ISC_PARAM_STEP, 1), ISC_ERROR_INVALID_ARGUMENT);
  for (int p : kUnknownParams) {
    SCOPED_TRACE(p);
    EXPECT_EQ(isc_renderer_set_float(r_.get(), static_cast<isc_param>(p), 1), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"param", "unknown"}));
  }
  for (const ParamDoc &d : kParams) {
    SCOPED_TRACE(d.name);
    if (!d.is_float) {
      int32_t before = -1, after = -2;
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &before), ISC_OK);
      EXPECT_EQ(isc_renderer_set_float(r_.get(), d.p, 1.0f), ISC_ERROR_INVALID_ARGUMENT) << "int parameter via set_float";
      EXPECT_TRUE(namesProblem(msg().c_str(), {"int", "type", "param", "float"}));
      ASSERT_EQ(isc_renderer_get_int(r_.get(), d.p, &after), ISC_OK);
      EXPECT_EQ(before, after);
      continue;
    }
    const float out[] = {float(d.min) - 0.001f - std::fabs(float(d.min)) * 0.01f,
                         float(d.max) * 1.01f + 0.01f, kNaNf, kInff, -kInff};
    for (float v : out) {
      SCOPED_TRACE(v);
      float before = -99, after = -98;
      ASSERT_EQ(isc_renderer_get_float(r_.get(), d.p, &before), ISC_OK);
      EXPECT_EQ(isc_renderer_set_float(r_.get(), d.p, v), ISC_ERROR_INVALID_ARGUMENT);
      EXPECT_TRUE(namesProblem(msg().c_str(), {"bound", "range", "finite", "invalid", d.name}));
      ASSERT_EQ(isc_renderer_get_float(r_.get(), d.p, &after), ISC_OK);
      EXPECT_EQ(before, after) << "a failed set_float must keep the old value";
    }
    float before;
    ASSERT_EQ(isc_renderer_get_float(r_.get(), d.p, &before), ISC_OK);
    EXPECT_EQ(isc_renderer_set_float(r_.get(), d.p, float(d.min)), ISC_OK) << msg();
    EXPECT_EQ(isc_renderer_set_float(r_.get(), d.p, float(d.max)), ISC_OK) << msg();
    ASSERT_EQ(isc_renderer_set_float(r_.get(), d.p, before), ISC_OK);
  }
  expectUnchanged("the failed set_float calls");
}

TEST_F(RendererStatus, GettersRejectAndWriteNothing) {
  int32_t iv = 12345;
  float fv = 6789.0f;
  EXPECT_EQ(isc_renderer_get_int(nullptr, ISC_PARAM_THREADS, &iv), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_get_float(nullptr, ISC_PARAM_STEP, &fv), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_get_int(r_.get(), ISC_PARAM_THREADS, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"null", "value", "pointer"}));
  EXPECT_EQ(isc_renderer_get_float(r_.get(), ISC_PARAM_STEP, nullptr), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"null", "value", "pointer"}));
  for (int p : kUnknownParams) {
    EXPECT_EQ(isc_renderer_get_int(r_.get(), static_cast<isc_param>(p), &iv), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(isc_renderer_get_float(r_.get(), static_cast<isc_param>(p), &fv), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"param", "unknown"}));
  }
  EXPECT_EQ(isc_renderer_get_int(r_.get(), ISC_PARAM_STEP, &iv), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(isc_renderer_get_float(r_.get(), ISC_PARAM_METHOD, &fv), ISC_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(iv, 12345);
  EXPECT_EQ(fv, 6789.0f);
}

// Render failures write no pixel, no depth and no statistics.
struct Sentinel {
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  isc_frame_stats stats;
  isc_frame_buffers fb;
  Sentinel(uint32_t w, uint32_t h) : rgba(size_t(w) * h * 4, 0xA5), depth(size_t(w) * h, -12345.0f) {
    isc_frame_buffers_init(&fb);
    fb.rgba = rgba.data();
    fb.rgba_pitch = size_t(w) * 4;
    fb.depth = depth.data();
    fb.depth_pitch = size_t(w) * 4;
    fb.depth_mode = ISC_DEPTH_EYE;
    std::memset(&stats, 0x77, sizeof stats);
    stats.struct_size = sizeof stats;
  }
  bool untouched() const {
    bool ok = std::all_of(rgba.begin(), rgba.end(), [](uint8_t b) { return b == 0xA5; }) &&
              std::all_of(depth.begin(), depth.end(), [](float d) { return d == -12345.0f; });
    isc_frame_stats ref;
    std::memset(&ref, 0x77, sizeof ref);
    ref.struct_size = sizeof ref;
    return ok && std::memcmp(&ref, &stats, sizeof ref) == 0;
  }
};

TEST_F(RendererStatus, RenderRejectsBadArgumentsAndWritesNothing) {
  struct Case {
    const char *why;
    void (*edit)(isc_frame_buffers *);
    std::vector<const char *> words;
  };
  const Case cases[] = {
      {"struct_size 0", [](isc_frame_buffers *f) { f->struct_size = 0; }, {"struct_size", "size", "version"}},
      {"struct_size too small", [](isc_frame_buffers *f) { f->struct_size = 8; }, {"struct_size", "size", "version"}},
      {"rgba_pitch too small", [](isc_frame_buffers *f) { f->rgba_pitch = 4 * kW - 1; }, {"pitch"}},
      {"rgba_pitch 0", [](isc_frame_buffers *f) { f->rgba_pitch = 0; }, {"pitch"}},
      {"depth_pitch too small", [](isc_frame_buffers *f) { f->depth_pitch = 4 * kW - 4; }, {"pitch"}},
      {"depth mode 2", [](isc_frame_buffers *f) { f->depth_mode = 2; }, {"depth", "mode"}},
      {"depth mode -1", [](isc_frame_buffers *f) { f->depth_mode = -1; }, {"depth", "mode"}},
      {"unknown flag", [](isc_frame_buffers *f) { f->flags = 1u << 5; }, {"flag"}},
  };
  for (const Case &c : cases) {
    SCOPED_TRACE(c.why);
    Sentinel s(kW, kH);
    c.edit(&s.fb);
    EXPECT_EQ(isc_renderer_render(r_.get(), vol_.get(), &s.fb, &s.stats), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), c.words));
    EXPECT_TRUE(s.untouched()) << "a failed render wrote to the caller's buffers";
    expectUnchanged(c.why);
  }
  {
    Sentinel s(kW, kH);
    EXPECT_EQ(isc_renderer_render(nullptr, vol_.get(), &s.fb, &s.stats), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(s.untouched());
    EXPECT_EQ(isc_renderer_render(r_.get(), nullptr, &s.fb, &s.stats), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"volume", "null"}));
    EXPECT_TRUE(s.untouched());
    EXPECT_EQ(isc_renderer_render(r_.get(), vol_.get(), nullptr, &s.stats), ISC_ERROR_INVALID_ARGUMENT);
    EXPECT_TRUE(namesProblem(msg().c_str(), {"buffer", "fb", "null"}));
    EXPECT_TRUE(s.untouched());
  }
  expectUnchanged("the failed renders");
}

// A struct shorter than this version's is refused from its struct_size
// alone: nothing past the size the caller gave is read. Each sits at the
// end of a page followed by one that may not be read.
TEST_F(RendererStatus, ShortStructsAreNotReadPastTheirSize) {
  const size_t page = size_t(sysconf(_SC_PAGESIZE));
  void *map = mmap(nullptr, 2 * page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(map, MAP_FAILED);
  ASSERT_EQ(mprotect(static_cast<uint8_t *>(map) + page, page, PROT_NONE), 0);
  uint8_t *end = static_cast<uint8_t *>(map) + page;
  for (uint32_t size : {8u, 16u}) {  // multiples of the structs' alignment
    SCOPED_TRACE(size);
    isc_frame_buffers fb;
    isc_frame_buffers_init(&fb);
    fb.struct_size = size;
    std::memcpy(end - size, &fb, size);
    EXPECT_EQ(isc_renderer_render(r_.get(), vol_.get(),
                                  reinterpret_cast<const isc_frame_buffers *>(end - size), nullptr),
              ISC_ERROR_INVALID_ARGUMENT);
    isc_clip_box box;
    isc_clip_box_init(&box);
    box.struct_size = size;
    std::memcpy(end - size, &box, size);
    EXPECT_EQ(isc_renderer_set_clip_box(r_.get(), reinterpret_cast<const isc_clip_box *>(end - size)),
              ISC_ERROR_INVALID_ARGUMENT);
  }
  munmap(map, 2 * page);
  expectUnchanged("the short structs");
}

TEST_F(RendererStatus, RenderWithoutIsosurfaceIsInvalidOperation) {
  ASSERT_EQ(isc_renderer_set_isosurfaces(r_.get(), nullptr, 0), ISC_OK) << "count 0 with NULL is allowed";
  Sentinel s(kW, kH);
  EXPECT_EQ(isc_renderer_render(r_.get(), vol_.get(), &s.fb, &s.stats), ISC_ERROR_INVALID_OPERATION);
  EXPECT_TRUE(namesProblem(msg().c_str(), {"isosurface", "surface"}));
  EXPECT_TRUE(s.untouched());
  // A renderer fresh from create has none either.
  RendererPtr fresh(isc_renderer_create(kW, kH));
  ASSERT_TRUE(fresh);
  EXPECT_EQ(isc_renderer_render(fresh.get(), vol_.get(), &s.fb, &s.stats), ISC_ERROR_INVALID_OPERATION);
  EXPECT_TRUE(namesProblem(isc_renderer_error_message(fresh.get()), {"isosurface", "surface"}));
  EXPECT_TRUE(s.untouched());
  ASSERT_EQ(setSurface(r_.get(), 0.0, 0.9f, 0.5f, 0.3f, 1.0f), ISC_OK);
  expectUnchanged("setting the surface again");
}

TEST_F(RendererStatus, StatsWrittenOnlyWithinStructSize) {
  Sentinel s(kW, kH);
  s.stats.struct_size = uint32_t(offsetof(isc_frame_stats, ms_raycast));
  ASSERT_EQ(isc_renderer_render(r_.get(), vol_.get(), &s.fb, &s.stats), ISC_OK);
  isc_frame_stats ref;
  std::memset(&ref, 0x77, sizeof ref);
  const uint8_t *a = reinterpret_cast<const uint8_t *>(&s.stats), *b = reinterpret_cast<const uint8_t *>(&ref);
  EXPECT_EQ(std::memcmp(a + offsetof(isc_frame_stats, ms_raycast), b + offsetof(isc_frame_stats, ms_raycast),
                        sizeof ref - offsetof(isc_frame_stats, ms_raycast)),
            0)
      << "fields beyond struct_size were written";
  // NULL stats is fine.
  ASSERT_EQ(isc_renderer_render(r_.get(), vol_.get(), &s.fb, nullptr), ISC_OK);
}

// Every method and polygon backend renders (the GL one where built).
TEST_F(RendererStatus, EveryMethodRenders) {
  bool saved = false;  // whether the previous frame was an isbs one
  for (int m : {ISC_METHOD_BRUTE, ISC_METHOD_MINMAX, ISC_METHOD_PARC, ISC_METHOD_ISBS, ISC_METHOD_ISBS_FULL})
    for (int b : {ISC_POLY_CPU, ISC_POLY_GL}) {
      SCOPED_TRACE(testing::Message() << "method " << m << " backend " << b);
      if (b == ISC_POLY_GL && !isc_has_feature(ISC_FEATURE_OSMESA)) continue;
      ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_METHOD, m), ISC_OK);
      ASSERT_EQ(isc_renderer_set_int(r_.get(), ISC_PARAM_POLY_BACKEND, b), ISC_OK);
      for (int frame = 0; frame < 2; ++frame) {
        Sentinel s(kW, kH);
        EXPECT_EQ(isc_renderer_render(r_.get(), vol_.get(), &s.fb, &s.stats), ISC_OK) << msg();
        // Only a frame after an isbs or isbs-full frame (same depth, bit
        // for bit) may start from the saved one.
        const bool isbs = m == ISC_METHOD_ISBS || m == ISC_METHOD_ISBS_FULL;
        EXPECT_EQ(s.stats.full_frame, isbs && saved ? 0u : 1u);
        saved = isbs;
      }
    }
}

}  // namespace
