#include "nwb_session.h"

#include <fmt/core.h>
#include <sys/stat.h>

#include <array>
#include <nlohmann/json.hpp>
#include <random>
#include <string_view>

#include "df3d/io/manifest.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d::exchange {
namespace fs = std::filesystem;
namespace {

// "YYYY-MM-DDTHH:MM:SS", then anything (fractions of a second, Z or an offset). Without
// std::regex: GCC 12's sanitizer build warns inside <regex>.
bool StartsWithIsoDateTime(std::string_view text) {
  constexpr std::string_view kPattern = "dddd-dd-ddTdd:dd:dd";
  if (text.size() < kPattern.size()) return false;
  for (std::size_t i = 0; i < kPattern.size(); ++i) {
    const bool digit = text[i] >= '0' && text[i] <= '9';
    if (kPattern[i] == 'd' ? !digit : text[i] != kPattern[i]) return false;
  }
  return true;
}

}  // namespace

std::string NewUuid4() {
  std::random_device entropy;
  std::array<unsigned char, 16> b{};
  for (std::size_t i = 0; i < b.size(); i += 4) {
    const unsigned word = entropy();
    for (std::size_t k = 0; k < 4; ++k) b[i + k] = static_cast<unsigned char>(word >> (8 * k));
  }
  b[6] = static_cast<unsigned char>((b[6] & 0x0f) | 0x40);  // version 4: random
  b[8] = static_cast<unsigned char>((b[8] & 0x3f) | 0x80);  // variant 1 (RFC 4122)
  std::string text;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) text += '-';
    text += fmt::format("{:02x}", b[i]);
  }
  return text;
}

std::string SessionStartTime(const fs::path& experiment) {
  const fs::path capture = experiment / "capture.json";
  if (fs::exists(capture)) {
    nlohmann::json root;
    try {
      root = nlohmann::json::parse(ReadTextFile(capture));
    } catch (const nlohmann::json::exception& e) {
      ThrowInputError("{}: not JSON ({})", capture.string(), e.what());
    }
    if (root.is_object() && root.contains("started_at")) {
      const nlohmann::json& start = root["started_at"];
      if (!start.is_string() || !StartsWithIsoDateTime(start.get<std::string>())) {
        ThrowInputError(
            "{}: started_at is {}; expected ISO 8601 text, e.g. \"2026-12-14T10:03:04.250+01:00\"",
            capture.string(), start.dump());
      }
      return start.get<std::string>();
    }
  }
  const fs::path dir = fs::is_directory(experiment / "images") ? experiment / "images" : experiment;
  struct stat status {};
  if (::stat(dir.c_str(), &status) != 0)
    ThrowInputError("{}: cannot read its modification time", dir.string());
  return UtcTimestamp(status.st_mtime);
}

}  // namespace df3d::exchange
