#include "json.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace iscli {

namespace {

/// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no
/// overlong forms, surrogates or code points past U+10FFFF), 0 if none.
size_t utf8Length(const std::string &s, size_t i) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  size_t n;
  unsigned lo = 0x80, hi = 0xBF;  // the second byte's range
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  else if (c >= 0xE0 && c <= 0xEF) n = 3, lo = c == 0xE0 ? 0xA0 : 0x80, hi = c == 0xED ? 0x9F : 0xBF;
  else if (c >= 0xF0 && c <= 0xF4) n = 4, lo = c == 0xF0 ? 0x90 : 0x80, hi = c == 0xF4 ? 0x8F : 0xBF;
  else return 0;
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    const unsigned char b = static_cast<unsigned char>(s[i + k]);
    if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return 0;
  }
  return n;
}

}  // namespace

std::string json_quote(const std::string &s) {
  std::string out = "\"";
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      // JSON text is UTF-8: a file name's bytes that are not become U+FFFD.
      const size_t n = utf8Length(s, i);
      if (n == 0) {
        out += "\\ufffd";
      } else {
        out.append(s, i, n);
        i += n - 1;
      }
      continue;
    }
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += char(c);
        }
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string json_number(float v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void JsonWriter::newline_indent() {
  if (compact_) return;
  out_ += '\n';
  out_.append(stack_.size() * 2, ' ');
}

void JsonWriter::before_value() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (stack_.empty()) return;
  Level &top = stack_.back();
  if (!top.empty) out_ += top.inline_ || compact_ ? ", " : ",";
  if (!top.inline_) newline_indent();
  top.empty = false;
}

void JsonWriter::raw(const std::string &text) {
  before_value();
  out_ += text;
}

JsonWriter &JsonWriter::begin_object() {
  before_value();
  out_ += '{';
  stack_.push_back({true, false});
  return *this;
}

JsonWriter &JsonWriter::end_object() {
  bool empty = stack_.back().empty;
  stack_.pop_back();
  if (!empty) newline_indent();
  out_ += '}';
  return *this;
}

JsonWriter &JsonWriter::begin_array() {
  before_value();
  out_ += '[';
  stack_.push_back({false, false});
  return *this;
}

JsonWriter &JsonWriter::inline_array() {
  before_value();
  out_ += '[';
  stack_.push_back({false, true});
  return *this;
}

JsonWriter &JsonWriter::end_array() {
  Level top = stack_.back();
  stack_.pop_back();
  if (!top.empty && !top.inline_) newline_indent();
  out_ += ']';
  return *this;
}

JsonWriter &JsonWriter::key(const std::string &name) {
  before_value();
  out_ += json_quote(name) + ": ";
  after_key_ = true;
  return *this;
}

JsonWriter &JsonWriter::value(const std::string &s) {
  raw(json_quote(s));
  return *this;
}
JsonWriter &JsonWriter::value(const char *s) { return value(std::string(s ? s : "")); }
JsonWriter &JsonWriter::value(double v) {
  raw(json_number(v));
  return *this;
}
JsonWriter &JsonWriter::value(float v) {
  raw(json_number(v));
  return *this;
}
JsonWriter &JsonWriter::value(int64_t v) {
  raw(std::to_string(v));
  return *this;
}
JsonWriter &JsonWriter::value(uint64_t v) {
  raw(std::to_string(v));
  return *this;
}
JsonWriter &JsonWriter::value(bool v) {
  raw(v ? "true" : "false");
  return *this;
}
JsonWriter &JsonWriter::null() {
  raw("null");
  return *this;
}

std::string JsonWriter::str() const { return stack_.empty() ? out_ + "\n" : out_; }

}  // namespace iscli
