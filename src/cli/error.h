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

// Text from outside (a file name, a type name) made safe for a one-line
// message: control bytes become \n, \t, \r or \xHH.
inline std::string printable(const std::string &text) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char c : text) {
    if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else if (c == '\r') out += "\\r";
    else if (c < 0x20 || c == 0x7f) out += std::string("\\x") + kHex[c >> 4] + kHex[c & 15];
    else out += char(c);
  }
  return out;
}

}  // namespace iscli

#endif
