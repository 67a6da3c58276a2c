#include "study_volumes.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "bench_common.h"
#include "error.h"

namespace iscli {
namespace {

constexpr double kPi = 3.14159265358979323846;

VolumeData float_volume(uint64_t n) {
  VolumeData v;
  v.dims[0] = v.dims[1] = v.dims[2] = n;
  v.type = VoxelType::Float32;
  v.voxels.resize(n * n * n * sizeof(float));
  return v;
}

float *floats(VolumeData &v) { return reinterpret_cast<float *>(v.voxels.data()); }

struct SharedVolume {
  const char *name;
  uint64_t dims[3];
  VoxelType type;
};
// The sidecars' dims and types (../shared/data/NAME.txt); spacing 1 mm.
constexpr SharedVolume kShared[] = {
    {"vhm_hip_ct8", {512, 512, 400}, VoxelType::UInt8},
    {"vhf_head_ct", {256, 256, 234}, VoxelType::Int16},
};

template <class T>
void resample_typed(const VolumeData &in, VolumeData &out) {
  const T *src = reinterpret_cast<const T *>(in.voxels.data());
  T *dst = reinterpret_cast<T *>(out.voxels.data());
  const uint64_t nx = in.dims[0], ny = in.dims[1], nz = in.dims[2];
  double scale[3];
  for (int a = 0; a < 3; ++a) scale[a] = double(in.dims[a] - 1) / double(out.dims[a] - 1);
  auto at = [&](uint64_t x, uint64_t y, uint64_t z) { return double(src[(z * ny + y) * nx + x]); };
  size_t k = 0;
  for (uint64_t z = 0; z < out.dims[2]; ++z) {
    double fz = std::min(double(z) * scale[2], double(nz - 1));
    uint64_t z0 = std::min(uint64_t(fz), nz - 2);
    double wz = fz - double(z0);
    for (uint64_t y = 0; y < out.dims[1]; ++y) {
      double fy = std::min(double(y) * scale[1], double(ny - 1));
      uint64_t y0 = std::min(uint64_t(fy), ny - 2);
      double wy = fy - double(y0);
      for (uint64_t x = 0; x < out.dims[0]; ++x, ++k) {
        double fx = std::min(double(x) * scale[0], double(nx - 1));
        uint64_t x0 = std::min(uint64_t(fx), nx - 2);
        double wx = fx - double(x0);
        double c00 = at(x0, y0, z0) * (1 - wx) + at(x0 + 1, y0, z0) * wx;
        double c10 = at(x0, y0 + 1, z0) * (1 - wx) + at(x0 + 1, y0 + 1, z0) * wx;
        double c01 = at(x0, y0, z0 + 1) * (1 - wx) + at(x0 + 1, y0, z0 + 1) * wx;
        double c11 = at(x0, y0 + 1, z0 + 1) * (1 - wx) + at(x0 + 1, y0 + 1, z0 + 1) * wx;
        double c = (c00 * (1 - wy) + c10 * wy) * (1 - wz) + (c01 * (1 - wy) + c11 * wy) * wz;
        // Integer types round to nearest; the value stays inside the corners' range.
        dst[k] = std::is_floating_point<T>::value ? T(c) : T(std::lround(c));
      }
    }
  }
}

}  // namespace

double StudyVolume::voxel_size() const {
  return std::min(spacing[0], std::min(spacing[1], spacing[2]));
}

VolumeData marschner_lobb(uint64_t n) {
  VolumeData v = float_volume(n);
  float *f = floats(v);
  const double fm = 6, alpha = 0.25;
  size_t k = 0;
  for (uint64_t z = 0; z < n; ++z)
    for (uint64_t y = 0; y < n; ++y)
      for (uint64_t x = 0; x < n; ++x, ++k) {
        double px = -1 + 2 * double(x) / double(n - 1);
        double py = -1 + 2 * double(y) / double(n - 1);
        double pz = -1 + 2 * double(z) / double(n - 1);
        double r = std::sqrt(px * px + py * py);
        double rho_r = std::cos(2 * kPi * fm * std::cos(kPi * r / 2));
        f[k] = float((1 - std::sin(kPi * pz / 2) + alpha * (1 + rho_r)) / (2 * (1 + alpha)));
      }
  return v;
}

VolumeData thin_shell(uint64_t n) {
  VolumeData v = float_volume(n);
  float *f = floats(v);
  const double c = 0.5 * double(n - 1), radius = 0.35 * double(n);
  size_t k = 0;
  for (uint64_t z = 0; z < n; ++z)
    for (uint64_t y = 0; y < n; ++y)
      for (uint64_t x = 0; x < n; ++x, ++k) {
        double dx = double(x) - c, dy = double(y) - c, dz = double(z) - c;
        double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        f[k] = float(1 - std::fabs(r - radius));
      }
  return v;
}

VolumeData resample(const VolumeData &v, const uint64_t dims[3]) {
  for (int a = 0; a < 3; ++a)
    if (dims[a] < 2 || v.dims[a] < 2) throw Error("resample: every axis needs at least 2 voxels");
  VolumeData out;
  out.type = v.type;
  for (int a = 0; a < 3; ++a) out.dims[a] = dims[a];
  out.voxels.resize(out.voxel_count() * voxel_type_size(v.type));
  switch (v.type) {
    case VoxelType::UInt8: resample_typed<uint8_t>(v, out); break;
    case VoxelType::Int16: resample_typed<int16_t>(v, out); break;
    case VoxelType::UInt16: resample_typed<uint16_t>(v, out); break;
    case VoxelType::Float32: resample_typed<float>(v, out); break;
  }
  return out;
}

VolumePtr create_volume_handle(const StudyVolume &v, uint32_t flags) {
  isc_volume_desc vd;
  isc_volume_desc_init(&vd);
  vd.type = to_isc(v.data.type);
  vd.data = v.data.voxels.data();
  vd.data_bytes = v.data.voxels.size();
  for (int a = 0; a < 3; ++a) {
    vd.dims[a] = v.data.dims[a];
    vd.spacing[a] = v.spacing[a];
  }
  vd.flags = flags;
  VolumePtr handle(isc_volume_create(&vd));
  if (!handle)
    check(isc_last_status() == ISC_OK ? ISC_ERROR_UNKNOWN : isc_last_status(),
          "cannot create the volume " + v.name, isc_last_error_message());
  return handle;
}

void create_study_volume(StudyVolume &out) {
  out.handle = create_volume_handle(out, 0);
  for (int a = 0; a < 3; ++a) {
    out.box.lo[a] = 0;
    out.box.hi[a] = double(out.data.dims[a] - 1) * out.spacing[a];
  }
}

std::vector<isc_camera> study_turntable(const WorldBox &box, double rotation, int frames,
                                        double aspect) {
  std::vector<isc_camera> cams;
  CameraSetup cs = orbit_camera(box, 30, 20, 30, aspect, false);
  for (int f = 0; f <= frames; ++f) {
    if (f > 0) {
      rotate_view_xy(cs, rotation);
      fit_clip_to_box(cs, box, aspect);
    }
    isc_camera cam;
    check(make_camera(cs, aspect, &cam), "cannot build the camera");
    cams.push_back(cam);
  }
  return cams;
}

bool load_study_volume(const std::string &name, StudyVolume &out, std::string &why) {
  auto t0 = std::chrono::steady_clock::now();
  out.name = name;
  for (int a = 0; a < 3; ++a) out.spacing[a] = 1;
  bool found = false;
  for (const SharedVolume &s : kShared) {
    if (name != s.name) continue;
    std::vector<std::string> tried;
    std::string path = find_shared_file(name + ".raw.gz", tried);
    if (path.empty()) {
      why = name + ".raw.gz not found (looked at";
      for (const std::string &t : tried) why += " " + t;
      why += ")";
      return false;
    }
    out.data = read_volume_file(path, s.dims, s.type);
    out.source = path;
    found = true;
  }
  if (!found) {
    if (name == "ml64" || name == "ml256") {
      uint64_t n = name == "ml64" ? 64 : 256;
      out.data = marschner_lobb(n);
      out.source = "generated: Marschner-Lobb " + std::to_string(n) + "^3 float32 on [-1,1]^3";
    } else if (name == "shell128") {
      out.data = thin_shell(128);
      out.source = "generated: spherical shell one voxel thick, 128^3 float32, R = 44.8";
    } else {
      throw Error("unknown study volume '" + name +
                  "' (expected vhm_hip_ct8, vhf_head_ct, ml64, ml256 or shell128)");
    }
  }
  create_study_volume(out);
  out.load_ms = ms_since(t0);
  return true;
}

}  // namespace iscli
