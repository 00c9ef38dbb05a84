#include "df3d/util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>
#include <sstream>

#include "df3d/util/error.h"

namespace df3d {
namespace fs = std::filesystem;
namespace {

// A name next to `path` that no other writer (thread or process) picks.
fs::path TemporarySibling(const fs::path& path) {
  static std::atomic<unsigned> counter{0};
  std::random_device entropy;
  const std::string suffix = fmt::format(".tmp-{}-{}-{:08x}", ::getpid(), counter.fetch_add(1), entropy());
  return path.parent_path() / (path.filename().string() + suffix);
}

void FsyncPath(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

void EnsureParentExists(const fs::path& path) {
  const fs::path parent = path.parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) ThrowInputError("cannot create folder {}: {}", parent.string(), ec.message());
}

// Moves a complete `temporary` to `path` and makes both durable.
void RenameIntoPlace(const fs::path& temporary, const fs::path& path) {
  FsyncPath(temporary, false);
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) ThrowInputError("cannot rename {} to {}: {}", temporary.string(), path.string(), ec.message());
  FsyncPath(path.parent_path().empty() ? fs::path(".") : path.parent_path(), true);
}

}  // namespace

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)) {
  EnsureParentExists(path_);
  temporary_path_ = TemporarySibling(path_);
  stream_.open(temporary_path_, std::ios::binary | std::ios::trunc);
  if (!stream_) {
    ThrowInputError("cannot write {}: {}", temporary_path_.string(), std::strerror(errno));
  }
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  stream_.close();
  std::error_code ignored;
  fs::remove(temporary_path_, ignored);
}

void AtomicFile::Commit() {
  stream_.flush();
  const bool ok = static_cast<bool>(stream_);
  stream_.close();
  if (!ok || stream_.fail()) {
    ThrowInputError("writing {} failed (disk full or not writable); the previous file, if any, is intact",
                    path_.string());
  }
  RenameIntoPlace(temporary_path_, path_);
  committed_ = true;
}

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  AtomicFile file(path);
  write(file.stream());
  file.Commit();
}

void WritePathAtomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
  EnsureParentExists(path);
  const fs::path temporary = TemporarySibling(path);
  try {
    write(temporary);
    if (!fs::exists(temporary)) ThrowInputError("writing {} failed: nothing was written", path.string());
    RenameIntoPlace(temporary, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteTextFileAtomically(const fs::path& path, const std::string& contents) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << contents; });
}

AtomicDirectory::AtomicDirectory(fs::path path) : path_(std::move(path)) {
  EnsureParentExists(path_);
  temporary_path_ = TemporarySibling(path_);
  std::error_code ec;
  fs::create_directory(temporary_path_, ec);
  if (ec) ThrowInputError("cannot create folder {}: {}", temporary_path_.string(), ec.message());
}

AtomicDirectory::~AtomicDirectory() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(temporary_path_, ignored);
}

void AtomicDirectory::Commit() {
  std::error_code ec;
  fs::path aside;
  if (fs::exists(path_)) {
    aside = TemporarySibling(path_);
    fs::rename(path_, aside, ec);
    if (ec) ThrowInputError("cannot move {} aside: {}", path_.string(), ec.message());
  }
  fs::rename(temporary_path_, path_, ec);
  if (ec) {
    std::error_code ignored;
    if (!aside.empty()) fs::rename(aside, path_, ignored);
    ThrowInputError("cannot rename {} to {}: {}", temporary_path_.string(), path_.string(), ec.message());
  }
  committed_ = true;
  if (!aside.empty()) fs::remove_all(aside, ec);
  FsyncPath(path_.parent_path().empty() ? fs::path(".") : path_.parent_path(), true);
}

std::string ReadTextFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) ThrowInputError("cannot read {}: {}", path.string(), std::strerror(errno));
  const std::streamoff size = in.tellg();
  std::string contents;
  if (size > 0) {
    contents.resize(static_cast<std::size_t>(size));
    in.seekg(0);
    in.read(contents.data(), size);
    if (in.gcount() != size) ThrowInputError("error while reading {}", path.string());
  } else {
    // Not seekable or empty: read what there is.
    in.clear();
    in.seekg(0);
    std::ostringstream stream;
    stream << in.rdbuf();
    contents = stream.str();
  }
  return contents;
}

}  // namespace df3d
