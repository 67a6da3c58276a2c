// The one exception type of the isocast CLI and its file readers/writers.
// Every failure is reported as a single line "isocast: error: <what()>" by
// main(), which then exits with status 2.
#ifndef ISOCAST_CLI_ERROR_H
#define ISOCAST_CLI_ERROR_H

#include <stdexcept>
#include <string>

namespace iscli {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string &message) : std::runtime_error(message) {}
};

}  // namespace iscli

#endif
