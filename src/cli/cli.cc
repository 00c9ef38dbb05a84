#include "df3d/cli/cli.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <vector>

#include "commands.h"
#include "df3d/io/config_files.h"
#include "df3d/pipeline/lock.h"
#include "df3d/util/error.h"
#include "df3d/util/hash.h"
#include "df3d/util/log.h"

namespace df3d::cli {

Config MakeConfig(const GlobalOptions& global) {
  Config config;
  for (const auto& file : global.config_files) config.MergeFile(file);
  for (const auto& assignment : global.assignments) config.Set(assignment);
  return config;
}

CLI::Option* AddRigOption(CLI::App* command, std::string* rig) {
  return command->add_option("--rig", *rig, "Rig description (default: the config's experiment.rig)");
}

RigSetup LoadCommandRig(const std::string& flag, Config& config) {
  if (!flag.empty()) config.Set("experiment.rig=" + flag);
  return LoadRigSetup(config.String("experiment.rig"));
}

int WithExperimentLock(const std::string& experiment, const std::function<int()>& run) {
  if (experiment.empty() || !std::filesystem::is_directory(experiment)) return run();
  const pipeline::ExperimentLock lock(experiment);
  return run();
}

std::string StageSettings(const Config& config, std::string_view stage) {
  // Keys that change how fast a stage runs, not what it writes.
  const std::vector<std::string> ignore = {"threads", "batch"};
  std::string text = ResolveConfig(config.String("experiment.rig")).text;
  text += "\n[" + std::string(stage) + "]\n" + config.SectionToml(stage, ignore);
  if (stage == "calibrate" && !config.String("calibrate.file").empty()) {
    text += "\nfile " + HashFile(config.String("calibrate.file"));
  }
  return fmt::format("{:016x}", HashBytes(text));
}

int Main(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
  CLI::App app{"df3d: 3D pose of tethered Drosophila from a ring of synchronised cameras", "df3d"};
  app.set_version_flag("--version", VersionText());
  app.require_subcommand(1);
  app.fallthrough();
  GlobalOptions global;
  app.add_option("--config", global.config_files, "TOML file overriding the defaults (repeatable)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", global.assignments, "Override one key: section.key=value (repeatable)");
  app.add_option("--log-level", global.log_level, "trace, debug, info, warn, error or off");
  app.add_option("--log-file", global.log_file, "Also write the log to this file");
  app.add_flag("-q,--quiet", global.quiet, "Only warnings and errors");

  std::vector<Command> commands = {
      AddInfoCommand(app, global, out),      AddSynthCommand(app, global, out),
      AddCalibrateCommand(app, global, out), AddTriangulateCommand(app, global, out),
      AddCorrectCommand(app, global, out),   AddConfigCommand(app, global, out),
      AddAnglesCommand(app, global, out),    AddEmbedCommand(app, global, out),
      AddReportCommand(app, global, out),    AddRunCommand(app, global, out),
      AddExportCommand(app, global, out),    AddImportCommand(app, global, out),
      AddCaptureCommand(app, global, out)};
#ifdef DF3D_WITH_TORCH
  commands.push_back(AddPose2dCommand(app, global, out));
  commands.push_back(AddTrainCommand(app, global, out));
  commands.push_back(AddEval2dCommand(app, global, out));
  commands.push_back(AddLabelsCommand(app, global, out));
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error, out, err);
    return code == 0 ? kExitOk : kExitInputError;
  }
  try {
    LogOptions log;
    log.level = global.quiet ? "warn" : global.log_level;
    if (log.level.empty()) log.level = MakeConfig(global).String("log.level");
    log.file = global.log_file;
    SetupLogging(log);
    for (const Command& command : commands) {
      if (command.app->parsed()) return command.run();
    }
    return kExitInputError;
  } catch (const InputError& error) {
    err << "df3d: error: " << error.what() << "\n";
    return kExitInputError;
  } catch (const std::exception& error) {
    err << "df3d: internal error: " << error.what() << "\n";
    return kExitInternalError;
  }
}

}  // namespace df3d::cli
