// Command-line tokens and strict number parsing. Numbers must be complete
// (no trailing garbage), in range and finite; anything else throws
// iscli::Error naming the flag.
#ifndef ISOCAST_CLI_ARGS_H
#define ISOCAST_CLI_ARGS_H

#include <cstdint>
#include <string>
#include <vector>

namespace iscli {

// The tokens after the command name. "--flag=value" is split into "--flag"
// and "value".
class Args {
 public:
  Args(int argc, char **argv, int first);

  bool done() const { return pos_ >= tokens_.size(); }
  // The next token (flag or positional).
  std::string next();

  // The value of flag: the next token, which must exist and must not be a
  // flag (a token starting with "-" is a value only if it is a number).
  std::string value(const std::string &flag);

  // n numbers for flag, given either as one comma-separated token
  // ("1,2,3") or as n separate tokens ("1 2 3").
  std::vector<double> numbers(const std::string &flag, size_t n);
  // The same as raw strings, for integer lists.
  std::vector<std::string> values(const std::string &flag, size_t n);

 private:
  std::vector<std::string> tokens_;
  size_t pos_ = 0;
};

// True for "--x" / "-x" tokens that are not negative numbers.
bool is_flag(const std::string &token);

std::vector<std::string> split(const std::string &text, char sep);

// A finite double; what names the flag in the message.
double parse_double(const std::string &text, const std::string &what);
// A finite double that is also finite as a float.
float parse_float(const std::string &text, const std::string &what);
// A decimal integer in [lo, hi].
int64_t parse_int(const std::string &text, const std::string &what, int64_t lo, int64_t hi);
uint64_t parse_uint(const std::string &text, const std::string &what, uint64_t lo, uint64_t hi);

// Comma-separated finite numbers, between min_count and max_count of them.
std::vector<double> parse_number_list(const std::string &text, const std::string &what,
                                      size_t min_count, size_t max_count);

// "WxH" (or "N" for NxN), each side in [1, max_side].
void parse_size(const std::string &text, const std::string &what, uint32_t max_side,
                uint32_t &width, uint32_t &height);

// "R,G,B" or "R,G,B,A", each in [0,1]; alpha defaults to 1.
void parse_rgba(const std::string &text, const std::string &what, float rgba[4]);

}  // namespace iscli

#endif
