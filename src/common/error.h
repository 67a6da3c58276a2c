/// \file error.h
/// \brief The core's one exception type: thrown only during setup, build and
/// validation, caught at the C boundary (capi/) and mapped to isc_status.
#pragma once

#include <cstdarg>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "isocast.h"

namespace isc {

class Error : public std::runtime_error {
 public:
  Error(isc_status status, const std::string& message)
      : std::runtime_error(message), mStatus(status) {}
  isc_status status() const noexcept { return mStatus; }

 private:
  isc_status mStatus;
};

/// Throws isc::Error with a printf-formatted message.
[[noreturn]] inline void fail(isc_status status, const char* format, ...)
    __attribute__((format(printf, 2, 3)));

[[noreturn]] inline void fail(isc_status status, const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  throw Error(status, buffer);
}

}  // namespace isc
