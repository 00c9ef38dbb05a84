#include "testing.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>

namespace df3d::testing {
namespace fs = std::filesystem;

TempDir::TempDir() {
  std::random_device entropy;
  for (int attempt = 0; attempt < 100; ++attempt) {
    path_ = fs::temp_directory_path() /
            ("df3d-test-" + std::to_string(::getpid()) + "-" + std::to_string(entropy()));
    if (fs::create_directory(path_)) return;
  }
  throw std::runtime_error("cannot create a temporary folder");
}

TempDir::~TempDir() {
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

void WriteFile(const fs::path& path, const std::string& text) {
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::optional<fs::path> SampleDir() {
  const char* dir = std::getenv("DF3D_SAMPLE_DIR");
  if (dir == nullptr) return std::nullopt;
  std::error_code ec;
  if (!fs::is_directory(fs::path(dir) / "images", ec)) return std::nullopt;
  return fs::path(dir);
}

}  // namespace df3d::testing
