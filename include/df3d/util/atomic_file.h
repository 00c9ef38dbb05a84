// Writing files and folders so that a reader never sees half of them.
//
// Everything df3d writes goes to a temporary name in the destination's folder and is renamed
// into place once complete, so a crash or a full disk leaves the old file (or none) intact.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace df3d {

// A file being written under a temporary name next to `path`. Commit() flushes, checks the
// stream, fsyncs and renames it to `path`; destroying it uncommitted removes the temporary.
class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return stream_; }
  const std::filesystem::path& temporary_path() const { return temporary_path_; }

  // Throws InputError naming the file if anything failed while writing or renaming.
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temporary_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes `path` atomically with `write`, which fills the stream.
void WriteFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

// Writes `path` atomically with `write`, which creates the file itself at the temporary name it
// is given (for libraries that open their own files, such as HDF5). If `write` throws, the
// temporary is removed and `path` stays as it was.
void WritePathAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& temporary)>& write);

// Writes `contents` to `path` atomically.
void WriteTextFileAtomically(const std::filesystem::path& path, const std::string& contents);

// A folder being filled under a temporary name next to `path`. Commit() replaces `path` by it
// (an existing `path` is moved aside first and removed after the rename); destroying it
// uncommitted removes the temporary folder and leaves `path` as it was.
class AtomicDirectory {
 public:
  explicit AtomicDirectory(std::filesystem::path path);
  ~AtomicDirectory();
  AtomicDirectory(const AtomicDirectory&) = delete;
  AtomicDirectory& operator=(const AtomicDirectory&) = delete;

  // Where to write the folder's contents until Commit().
  const std::filesystem::path& temporary_path() const { return temporary_path_; }
  void Commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path temporary_path_;
  bool committed_ = false;
};

// Reads a whole file; throws InputError naming it if it cannot be read.
std::string ReadTextFile(const std::filesystem::path& path);

}  // namespace df3d
