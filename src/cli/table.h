// A plain-text table with columns aligned to their widest cell: text
// columns left-aligned, numeric ones right-aligned.
#ifndef ISOCAST_CLI_TABLE_H
#define ISOCAST_CLI_TABLE_H

#include <string>
#include <vector>

namespace iscli {

class TextTable {
 public:
  // right_aligned[i] says whether column i is right-aligned.
  TextTable(std::vector<std::string> header, std::vector<bool> right_aligned);
  void add_row(std::vector<std::string> cells);
  std::string str() const;

 private:
  std::vector<std::string> header_;
  std::vector<bool> right_;
  std::vector<std::vector<std::string>> rows_;
};

// printf-style formatting into a std::string.
std::string format(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace iscli

#endif
