// A tiny streaming JSON writer: objects, arrays, strings, numbers, bools.
// Non-finite doubles are written as null. Output is indented (or, compact,
// on one line); arrays begun with inline_array() stay on one line.
#ifndef ISOCAST_CLI_JSON_H
#define ISOCAST_CLI_JSON_H

#include <cstdint>
#include <string>
#include <vector>

namespace iscli {

class JsonWriter {
 public:
  // compact: everything on one line (for JSON Lines).
  explicit JsonWriter(bool compact = false) : compact_(compact) {}
  JsonWriter &begin_object();
  JsonWriter &end_object();
  JsonWriter &begin_array();
  JsonWriter &inline_array();  // begin_array, kept on one line
  JsonWriter &end_array();
  JsonWriter &key(const std::string &name);

  JsonWriter &value(const std::string &s);
  JsonWriter &value(const char *s);
  JsonWriter &value(double v);
  JsonWriter &value(float v);  // the float's own shortest decimal (0.94, not 0.9399999976)
  JsonWriter &value(int64_t v);
  JsonWriter &value(uint64_t v);
  JsonWriter &value(int v) { return value(int64_t(v)); }
  JsonWriter &value(unsigned v) { return value(uint64_t(v)); }
  JsonWriter &value(bool v);
  JsonWriter &null();

  // key(name).value(v)
  template <class T>
  JsonWriter &field(const std::string &name, const T &v) {
    key(name);
    return value(v);
  }

  // The document so far, with a trailing newline once complete.
  std::string str() const;

 private:
  struct Level {
    bool is_object;
    bool inline_;
    bool empty = true;
  };
  void before_value();
  void newline_indent();
  void raw(const std::string &text);
  std::string out_;
  std::vector<Level> stack_;
  bool after_key_ = false;
  bool compact_ = false;
};

// s quoted and escaped as a JSON string.
std::string json_quote(const std::string &s);
// Shortest decimal that reads back as v; "null" if not finite.
std::string json_number(double v);
std::string json_number(float v);

}  // namespace iscli

#endif
