#include <toml++/toml.h>

#include "df3d/capture/capture.h"
#include "df3d/io/config_files.h"
#include "df3d/util/error.h"

namespace df3d::capture {

Protocol ReadProtocol(const std::filesystem::path& path) {
  const ConfigText config = ResolveConfig(path.string());
  toml::table table;
  try {
    table = toml::parse(config.text, config.origin);
  } catch (const toml::parse_error& e) {
    ThrowInputError("{}: {} (line {})", config.origin, e.description(), e.source().begin.line);
  }
  const toml::table* section = table["protocol"].as_table();
  if (section == nullptr) ThrowInputError("{}: no [protocol] table", config.origin);
  Protocol protocol;
  const auto number = [&](const char* key, double& value, double minimum) {
    const toml::node* node = section->get(key);
    if (node == nullptr) return;
    const std::optional<double> v = node->value<double>();
    if (!v || *v < minimum)
      ThrowInputError("{}: protocol.{}: expected a number of at least {}", config.origin, key, minimum);
    value = *v;
  };
  for (const auto& [key, node] : *section) {
    const std::string_view name = key.str();
    if (name != "baseline_s" && name != "stimulation_s" && name != "after_s" && name != "trials" &&
        name != "trial_interval_s") {
      ThrowInputError(
          "{}: protocol.{} is not a key of the protocol (baseline_s, stimulation_s, after_s, trials, "
          "trial_interval_s)",
          config.origin, name);
    }
  }
  number("baseline_s", protocol.baseline_s, 0.0);
  number("stimulation_s", protocol.stimulation_s, 0.0);
  number("after_s", protocol.after_s, 0.0);
  double trials = protocol.trials;
  number("trials", trials, 1.0);
  protocol.trials = static_cast<int>(trials);
  number("trial_interval_s", protocol.trial_interval_s, 0.0);
  if (protocol.duration_s() <= 0) ThrowInputError("{}: the trial lasts 0 s", config.origin);
  return protocol;
}

}  // namespace df3d::capture
