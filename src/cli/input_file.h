// Opening a file to read, for the CLI's file readers: one-line errors
// that name the file.
#ifndef ISOCAST_CLI_INPUT_FILE_H
#define ISOCAST_CLI_INPUT_FILE_H

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include <sys/stat.h>

#include "error.h"

namespace iscli {

// A path quoted for a message, its control bytes escaped.
inline std::string quoted(const std::string &path) { return "'" + printable(path) + "'"; }

using InputFile = std::unique_ptr<std::FILE, int (*)(std::FILE *)>;

// path opened to read ("rb"). Throws Error when it cannot be opened or is a
// directory (which fopen opens and reading then fails on). If size is not
// NULL it receives the file's size, or UINT64_MAX if it is not a regular
// file (a pipe).
inline InputFile open_input(const std::string &path, uint64_t *size = nullptr) {
  InputFile f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw Error("cannot open " + quoted(path) + ": " + std::strerror(errno));
  struct stat st;
  if (fstat(fileno(f.get()), &st) != 0)
    throw Error("cannot stat " + quoted(path) + ": " + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) throw Error("cannot read " + quoted(path) + ": it is a directory");
  if (size) *size = S_ISREG(st.st_mode) ? uint64_t(st.st_size) : UINT64_MAX;
  return f;
}

}  // namespace iscli

#endif
