/// \file params.h
/// \brief The table of renderer parameters: type, bounds and default, the
/// single source for validation, isc_param_bounds() and the docs.
#pragma once

#include "isocast.h"

namespace isc {

struct ParamInfo {
  isc_param id;
  const char* name;
  bool isFloat;
  double min, max, def;
};

/// The entry for id, or nullptr when id is not a parameter.
const ParamInfo* findParam(int id) noexcept;

}  // namespace isc
