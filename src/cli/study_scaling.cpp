// Placeholder replaced by the scaling part of the study (work in progress
// on branch study-scaling; this file is not committed to main as is).
#include "error.h"
#include "study.h"

namespace iscli {
void run_study_scaling(const StudyOptions &) { throw Error("study: the scaling part is not built yet"); }
}  // namespace iscli
