// The volumes `isocast study` renders: the two CT volumes of ../shared/data
// and test volumes generated in code (Marschner-Lobb, a thin shell), plus
// the resampling the scaling runs use.
#ifndef ISOCAST_CLI_STUDY_VOLUMES_H
#define ISOCAST_CLI_STUDY_VOLUMES_H

#include <isocast.h>

#include <string>
#include <vector>

#include "cli_common.h"
#include "volume_file.h"

namespace iscli {

// A volume held for the study: its voxels (which outlive the handle), the
// library handle and where it came from.
struct StudyVolume {
  std::string name;    // "vhm_hip_ct8", "ml64", ...
  std::string source;  // the file read, or how it was generated
  VolumeData data;
  double spacing[3] = {1, 1, 1};
  VolumePtr handle;
  WorldBox box;
  double load_ms = 0;
  // The smallest spacing: depth errors are reported in these units.
  double voxel_size() const;
};

// The Marschner-Lobb test signal (Marschner and Lobb 1994: f_M = 6,
// alpha = 0.25) sampled on n^3 points spanning [-1,1]^3, float32; its
// isosurface 0.5 is the standard reconstruction test.
VolumeData marschner_lobb(uint64_t n);

// A spherical shell one voxel thick: float32 n^3, value 1 - |r - R| with r
// the distance from the centre in voxels and R = 0.35 n, so the solid above
// 0.5 is the shell |r - R| < 0.5.
VolumeData thin_shell(uint64_t n);

// v resampled trilinearly onto dims (each >= 2), same voxel type; voxel
// centres span the same index range, so spacing scales by
// (old_dims - 1) / (new_dims - 1).
VolumeData resample(const VolumeData &v, const uint64_t dims[3]);

// Hands data to the library (zero-copy) and fills the handle and box.
// Throws iscli::Error.
void create_study_volume(StudyVolume &out);

// Another library volume over v's voxels with the given ISC_VOLUME_* flags
// (0: zero-copy, so v.data must outlive it), for runs that need a volume
// with nothing built yet. Throws iscli::Error.
VolumePtr create_volume_handle(const StudyVolume &v, uint32_t flags);

// The volume called name: "vhm_hip_ct8" or "vhf_head_ct" (read from
// ../shared/data, false with why set if the file is not there), "ml64",
// "ml256" (Marschner-Lobb) or "shell128" (generated). Throws iscli::Error
// for an unknown name or a bad file.
bool load_study_volume(const std::string &name, StudyVolume &out, std::string &why);

// The study's views of a box: frame 0 from the orbit camera (azimuth 30,
// elevation 20, perspective fovy 30), then frames more, each turned
// rotation degrees about the screen's y and x axes from the previous one.
std::vector<isc_camera> study_turntable(const WorldBox &box, double rotation, int frames,
                                        double aspect);

}  // namespace iscli

#endif
