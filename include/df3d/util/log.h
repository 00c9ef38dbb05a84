// The one logger of df3d (spdlog's default logger), configured once by the executable.
//
// Library code logs with spdlog::info/warn/...; it never writes to std::cout.
#pragma once

#include <filesystem>
#include <string>

namespace df3d {

struct LogOptions {
  // Lowest level shown on the terminal: "trace", "debug", "info", "warn", "error", "off".
  std::string level = "info";
  // Also append every message (at debug level and above) to this file; empty = none.
  std::filesystem::path file;
};

// Routes spdlog's default logger to stderr (and `options.file`). Throws InputError on a bad
// level name or an unwritable log file.
void SetupLogging(const LogOptions& options);

}  // namespace df3d
