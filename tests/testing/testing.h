// Helpers shared by df3d's tests.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace df3d::testing {

// A fresh folder under the system's temporary folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Writes `text` to `path` (creating folders), plainly: tests use it to make malformed inputs.
void WriteFile(const std::filesystem::path& path, const std::string& text);

// ../shared/data/deepfly3d-sample (from DF3D_SAMPLE_DIR), or nullopt if it is not there.
std::optional<std::filesystem::path> SampleDir();

}  // namespace df3d::testing

// Skips the current test, saying why, when the real sample is absent.
#define DF3D_REQUIRE_SAMPLE(var)                                                                    \
  const auto var##_optional = ::df3d::testing::SampleDir();                                         \
  if (!var##_optional) GTEST_SKIP() << "DeepFly3D sample not found (set DF3D_SAMPLE_DIR); skipped"; \
  const std::filesystem::path var = *var##_optional
