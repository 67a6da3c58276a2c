#include "args.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "error.h"

namespace iscli {

Args::Args(int argc, char **argv, int first) {
  for (int i = first; i < argc; ++i) {
    std::string t = argv[i];
    size_t eq = t.find('=');
    if (t.size() > 2 && t[0] == '-' && t[1] == '-' && eq != std::string::npos && eq > 2) {
      tokens_.push_back(t.substr(0, eq));
      tokens_.push_back(t.substr(eq + 1));
    } else {
      tokens_.push_back(t);
    }
  }
}

std::string Args::next() { return tokens_.at(pos_++); }

std::string Args::value(const std::string &flag) {
  if (done() || is_flag(tokens_[pos_])) throw Error(flag + " needs a value");
  return tokens_[pos_++];
}

std::vector<std::string> Args::values(const std::string &flag, size_t n) {
  std::string first = value(flag);
  if (first.find(',') != std::string::npos || n == 1) {
    std::vector<std::string> parts = split(first, ',');
    if (parts.size() != n)
      throw Error(flag + ": '" + first + "' should be " + std::to_string(n) + " values");
    return parts;
  }
  std::vector<std::string> out{first};
  while (out.size() < n) {
    if (done() || is_flag(tokens_[pos_]))
      throw Error(flag + " needs " + std::to_string(n) + " values");
    out.push_back(tokens_[pos_++]);
  }
  return out;
}

std::vector<double> Args::numbers(const std::string &flag, size_t n) {
  std::vector<double> out;
  for (const std::string &s : values(flag, n)) out.push_back(parse_double(s, flag));
  return out;
}

bool is_flag(const std::string &t) {
  if (t.size() < 2 || t[0] != '-') return false;
  char c = t[1];
  return !(std::isdigit(static_cast<unsigned char>(c)) || c == '.');
}

std::vector<std::string> split(const std::string &text, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    size_t p = text.find(sep, start);
    out.push_back(text.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

namespace {

// Only these characters may appear in a number we accept: no leading
// space, no "inf"/"nan", no hex floats.
bool plain_decimal(const std::string &t) {
  if (t.empty()) return false;
  for (char c : t)
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' ||
          c == 'e' || c == 'E'))
      return false;
  return true;
}

}  // namespace

double parse_double(const std::string &text, const std::string &what) {
  if (!plain_decimal(text)) throw Error(what + ": '" + text + "' is not a finite number");
  errno = 0;
  char *end = nullptr;
  double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0')
    throw Error(what + ": '" + text + "' is not a finite number");
  if (!std::isfinite(v) || (errno == ERANGE && std::fabs(v) > 1.0))
    throw Error(what + ": '" + text + "' is out of range");
  return v;
}

float parse_float(const std::string &text, const std::string &what) {
  double v = parse_double(text, what);
  if (std::fabs(v) > double(std::numeric_limits<float>::max()))
    throw Error(what + ": '" + text + "' is out of range");
  return float(v);
}

int64_t parse_int(const std::string &text, const std::string &what, int64_t lo, int64_t hi) {
  bool ok = !text.empty();
  for (size_t i = 0; i < text.size() && ok; ++i)
    ok = std::isdigit(static_cast<unsigned char>(text[i])) || (i == 0 && text[i] == '-' && text.size() > 1);
  if (!ok) throw Error(what + ": '" + text + "' is not an integer");
  errno = 0;
  char *end = nullptr;
  long long v = std::strtoll(text.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0' || v < lo || v > hi)
    throw Error(what + ": " + text + " is out of range [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  return v;
}

uint64_t parse_uint(const std::string &text, const std::string &what, uint64_t lo, uint64_t hi) {
  bool ok = !text.empty();
  for (char c : text) ok = ok && std::isdigit(static_cast<unsigned char>(c));
  if (!ok) throw Error(what + ": '" + text + "' is not a non-negative integer");
  errno = 0;
  char *end = nullptr;
  unsigned long long v = std::strtoull(text.c_str(), &end, 10);
  if (errno == ERANGE || *end != '\0' || v < lo || v > hi)
    throw Error(what + ": " + text + " is out of range [" + std::to_string(lo) + ", " +
                std::to_string(hi) + "]");
  return v;
}

std::vector<double> parse_number_list(const std::string &text, const std::string &what,
                                      size_t min_count, size_t max_count) {
  std::vector<std::string> parts = split(text, ',');
  if (parts.size() < min_count || parts.size() > max_count) {
    std::string want = min_count == max_count
                           ? std::to_string(min_count)
                           : std::to_string(min_count) + " to " + std::to_string(max_count);
    throw Error(what + ": '" + text + "' should be " + want + " comma-separated numbers");
  }
  std::vector<double> out;
  for (const std::string &p : parts) out.push_back(parse_double(p, what));
  return out;
}

void parse_size(const std::string &text, const std::string &what, uint32_t max_side,
                uint32_t &width, uint32_t &height) {
  size_t x = text.find_first_of("xX");
  std::string ws = x == std::string::npos ? text : text.substr(0, x);
  std::string hs = x == std::string::npos ? text : text.substr(x + 1);
  uint64_t w = parse_uint(ws, what, 0, UINT32_MAX);
  uint64_t h = parse_uint(hs, what, 0, UINT32_MAX);
  if (w == 0 || h == 0) throw Error(what + ": image size " + text + " is empty (need at least 1x1)");
  if (w > max_side || h > max_side)
    throw Error(what + ": image size " + text + " is too large (each side at most " +
                std::to_string(max_side) + ")");
  width = uint32_t(w);
  height = uint32_t(h);
}

void parse_rgba(const std::string &text, const std::string &what, float rgba[4]) {
  std::vector<double> v = parse_number_list(text, what, 3, 4);
  for (double c : v)
    if (c < 0.0 || c > 1.0) throw Error(what + ": '" + text + "': components must be in [0, 1]");
  for (int i = 0; i < 3; ++i) rgba[i] = float(v[i]);
  rgba[3] = v.size() == 4 ? float(v[3]) : 1.0f;
}

}  // namespace iscli
