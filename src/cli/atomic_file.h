// Writing an output file so that nothing half-written is ever left behind:
// the data goes to a temporary file in the target's directory, which is
// renamed over the target by commit(). Destroying an AtomicFile that was
// not committed removes the temporary.
//
// Targets that exist and are not regular files (/dev/null, /dev/stdout, a
// FIFO) are written directly, since they cannot be replaced by a rename.
#ifndef ISOCAST_CLI_ATOMIC_FILE_H
#define ISOCAST_CLI_ATOMIC_FILE_H

#include <cstdio>
#include <string>

namespace iscli {

class AtomicFile {
 public:
  // Opens the temporary file (or the special target). Throws iscli::Error
  // if the target's directory cannot be written or the target is a
  // directory.
  explicit AtomicFile(const std::string &path);
  ~AtomicFile();
  AtomicFile(const AtomicFile &) = delete;
  AtomicFile &operator=(const AtomicFile &) = delete;

  // The stream to write to; valid until commit() or destruction.
  std::FILE *stream() const { return file_; }
  const std::string &path() const { return path_; }

  // Writes bytes; throws iscli::Error on a short write.
  void write(const void *data, size_t bytes);

  // Flushes and closes the temporary but does not rename it yet (so many
  // outputs can be staged without holding a descriptor each); commit()
  // renames it later, destruction removes it. Throws iscli::Error (and
  // removes the temporary) if the data cannot be written.
  void finish();

  // Flushes, closes and renames the temporary over the target (after
  // finish(), only renames). Throws iscli::Error (and removes the
  // temporary) if any step fails.
  void commit();

  // Closes and removes the temporary now (also done by the destructor).
  void discard();

 private:
  std::string path_;      // the target
  std::string tmp_path_;  // the temporary ("" in direct mode)
  std::FILE *file_ = nullptr;
  bool finished_ = false;
};

// What file path names, to tell outputs apart whatever their spelling:
// the device and inode of an existing file (through symlinks), else the
// real path of its directory and its name (the path itself if that
// directory does not exist either).
std::string output_identity(const std::string &path);

}  // namespace iscli

#endif
