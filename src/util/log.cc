#include "df3d/util/log.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <vector>

#include "df3d/util/error.h"

namespace df3d {

void SetupLogging(const LogOptions& options) {
  const spdlog::level::level_enum level = spdlog::level::from_str(options.level);
  if (level == spdlog::level::off && options.level != "off") {
    ThrowInputError("unknown log level '{}': expected trace, debug, info, warn, error or off", options.level);
  }
  std::vector<spdlog::sink_ptr> sinks;
  auto terminal = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  terminal->set_level(level);
  terminal->set_pattern("%^[%l]%$ %v");
  sinks.push_back(terminal);
  if (!options.file.empty()) {
    try {
      auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>(options.file.string());
      file->set_level(spdlog::level::debug);
      file->set_pattern("%Y-%m-%d %H:%M:%S.%e [%l] %v");
      sinks.push_back(file);
    } catch (const spdlog::spdlog_ex& e) {
      ThrowInputError("cannot open log file {}: {}", options.file.string(), e.what());
    }
  }
  auto logger = std::make_shared<spdlog::logger>("df3d", sinks.begin(), sinks.end());
  logger->set_level(std::min(level, spdlog::level::debug));
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(logger);
}

}  // namespace df3d
