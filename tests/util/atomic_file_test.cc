#include "df3d/util/atomic_file.h"

#include <gtest/gtest.h>

#include <chrono>

#include <stdexcept>

#include "df3d/util/error.h"
#include "df3d/util/hash.h"
#include "testing.h"

namespace df3d {
namespace {
namespace fs = std::filesystem;

int CountEntries(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, CommitReplacesTheFile) {
  testing::TempDir dir;
  const fs::path path = dir / "out.txt";
  testing::WriteFile(path, "old");
  WriteTextFileAtomically(path, "new contents");
  EXPECT_EQ(ReadTextFile(path), "new contents");
  EXPECT_EQ(CountEntries(dir.path()), 1) << "no temporary file is left behind";
}

TEST(AtomicFile, AFailedWriteLeavesTheOldFileIntact) {
  testing::TempDir dir;
  const fs::path path = dir / "out.txt";
  testing::WriteFile(path, "old");
  EXPECT_THROW(WriteFileAtomically(path,
                                   [](std::ostream& out) {
                                     out << "half of it";
                                     throw std::runtime_error("crash while writing");
                                   }),
               std::runtime_error);
  EXPECT_EQ(ReadTextFile(path), "old");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(WritePathAtomically, TheWriterMakesTheFileAndAFailureLeavesTheOldOne) {
  testing::TempDir dir;
  const fs::path path = dir / "out.h5";
  testing::WriteFile(path, "old");
  EXPECT_THROW(WritePathAtomically(path,
                                   [](const fs::path& temporary) {
                                     testing::WriteFile(temporary, "half of it");
                                     throw InputError("disk full");
                                   }),
               InputError);
  EXPECT_EQ(ReadTextFile(path), "old");
  EXPECT_EQ(CountEntries(dir.path()), 1) << "the temporary is removed";
  EXPECT_THROW(WritePathAtomically(path, [](const fs::path&) {}), InputError) << "nothing was written";
  WritePathAtomically(path, [](const fs::path& temporary) { testing::WriteFile(temporary, "new"); });
  EXPECT_EQ(ReadTextFile(path), "new");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(AtomicFile, UnwritableFolderIsAnInputError) {
  testing::TempDir dir;
  testing::WriteFile(dir / "file", "x");
  // A path below a regular file cannot be created.
  EXPECT_THROW(WriteTextFileAtomically(dir / "file" / "sub" / "out.txt", "x"), InputError);
}

TEST(AtomicDirectory, CommitSwapsTheFolderAndAbandonLeavesItAlone) {
  testing::TempDir dir;
  const fs::path target = dir / "pose2d";
  testing::WriteFile(target / "points2d.csv", "old");
  {
    AtomicDirectory abandoned(target);
    testing::WriteFile(abandoned.temporary_path() / "points2d.csv", "half");
  }
  EXPECT_EQ(ReadTextFile(target / "points2d.csv"), "old");
  EXPECT_EQ(CountEntries(dir.path()), 1);
  {
    AtomicDirectory replacement(target);
    testing::WriteFile(replacement.temporary_path() / "points2d.csv", "new");
    replacement.Commit();
  }
  EXPECT_EQ(ReadTextFile(target / "points2d.csv"), "new");
  EXPECT_EQ(CountEntries(dir.path()), 1);
}

TEST(ReadTextFile, MissingFileNamesIt) {
  try {
    ReadTextFile("/nonexistent/df3d/file.csv");
    FAIL() << "expected an InputError";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/df3d/file.csv"), std::string::npos);
  }
}

TEST(Hash, FileAndListingChangeWithContents) {
  testing::TempDir dir;
  testing::WriteFile(dir / "a" / "x.txt", "one");
  const std::string file_before = HashFile(dir / "a" / "x.txt");
  const std::string listing_before = HashDirectoryListing(dir / "a");
  EXPECT_EQ(file_before, HashFile(dir / "a" / "x.txt"));
  testing::WriteFile(dir / "a" / "x.txt", "three");
  EXPECT_NE(file_before, HashFile(dir / "a" / "x.txt"));
  EXPECT_NE(listing_before, HashDirectoryListing(dir / "a"));
  // A copy with new modification times lists the same.
  const std::string listing = HashDirectoryListing(dir / "a");
  std::filesystem::copy(dir / "a", dir / "b");
  std::filesystem::last_write_time(dir / "b" / "x.txt",
                                   std::filesystem::file_time_type::clock::now() + std::chrono::hours(1));
  EXPECT_EQ(HashDirectoryListing(dir / "b"), listing);
  testing::WriteFile(dir / "b" / "y.txt", "");
  EXPECT_NE(HashDirectoryListing(dir / "b"), listing);
  EXPECT_EQ(HashBytes("a"), 0xaf63dc4c8601ec8cULL) << "FNV-1a 64 reference value";
}

}  // namespace
}  // namespace df3d
