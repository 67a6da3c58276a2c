#include "atomic_file.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "error.h"

namespace iscli {
namespace {

std::string errno_text() { return std::strerror(errno); }

// Directory part of path ("." when there is none) and the file name.
void split_path(const std::string &path, std::string &dir, std::string &base) {
  size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) {
    dir = ".";
    base = path;
  } else {
    dir = slash == 0 ? "/" : path.substr(0, slash);
    base = path.substr(slash + 1);
  }
}

}  // namespace

std::string output_identity(const std::string &path) {
  struct stat st;
  if (stat(path.c_str(), &st) == 0)
    return "inode " + std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  std::string dir, base;
  split_path(path, dir, base);
  char *real = realpath(dir.c_str(), nullptr);
  if (!real) return "path " + path;
  std::string out = std::string("path ") + real + "/" + base;
  std::free(real);
  return out;
}

AtomicFile::AtomicFile(const std::string &path) : path_(path) {
  if (path.empty()) throw Error("empty output file name");
  struct stat st;
  std::string target = path;
  if (stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw Error("cannot write '" + path + "': it is a directory");
    if (!S_ISREG(st.st_mode)) {
      // A device or FIFO: write it directly.
      file_ = std::fopen(path.c_str(), "wb");
      if (!file_) throw Error("cannot write '" + path + "': " + errno_text());
      return;
    }
    // Write through a symlink to the file it names.
    char *real = realpath(path.c_str(), nullptr);
    if (real) {
      target = real;
      std::free(real);
    }
  }
  std::string dir, base;
  split_path(target, dir, base);
  if (base.empty()) throw Error("cannot write '" + path + "': not a file name");
  static unsigned counter = 0;
  for (int attempt = 0; attempt < 100; ++attempt) {
    // At most 200 bytes of the name, so that the temporary's stays within
    // NAME_MAX (255) for any name the target may have.
    std::string tmp = dir + "/." + base.substr(0, 200) + ".tmp." + std::to_string(getpid()) +
                      "." + std::to_string(counter++);
    int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      if (errno == EEXIST) continue;
      throw Error("cannot write '" + path + "': " + errno_text());
    }
    file_ = fdopen(fd, "wb");
    if (!file_) {
      int saved = errno;
      close(fd);
      unlink(tmp.c_str());
      errno = saved;
      throw Error("cannot write '" + path + "': " + errno_text());
    }
    tmp_path_ = tmp;
    path_ = target;
    return;
  }
  throw Error("cannot write '" + path + "': no free temporary file name");
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::write(const void *data, size_t bytes) {
  if (!file_) throw Error("internal: write to a closed output '" + path_ + "'");
  if (bytes && std::fwrite(data, 1, bytes, file_) != bytes)
    throw Error("cannot write '" + path_ + "': " + errno_text());
}

void AtomicFile::finish() {
  if (!file_) throw Error("internal: finish of a closed output '" + path_ + "'");
  bool ok = std::fflush(file_) == 0 && !std::ferror(file_);
  int saved = errno;
  if (std::fclose(file_) != 0 && ok) {
    ok = false;
    saved = errno;
  }
  file_ = nullptr;
  if (!ok) {
    if (!tmp_path_.empty()) unlink(tmp_path_.c_str());
    tmp_path_.clear();
    errno = saved;
    throw Error("cannot write '" + path_ + "': " + errno_text());
  }
  finished_ = true;
}

void AtomicFile::commit() {
  if (!finished_) {
    if (!file_) throw Error("internal: commit of a closed output '" + path_ + "'");
    finish();  // throws (and removes the temporary) if the data cannot be written
  }
  finished_ = false;
  if (!tmp_path_.empty()) {
    if (std::rename(tmp_path_.c_str(), path_.c_str()) != 0) {
      int saved = errno;
      unlink(tmp_path_.c_str());
      tmp_path_.clear();
      errno = saved;
      throw Error("cannot write '" + path_ + "': " + errno_text());
    }
    tmp_path_.clear();
  }
}

void AtomicFile::discard() {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (!tmp_path_.empty()) {
    unlink(tmp_path_.c_str());
    tmp_path_.clear();
  }
}

}  // namespace iscli
