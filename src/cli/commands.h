// Registration of df3d's subcommands (private to the cli module).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "df3d/io/config.h"
#include "df3d/io/config_files.h"

namespace df3d::cli {

// Options of the top-level command, shared by every subcommand.
struct GlobalOptions {
  std::vector<std::string> config_files;  // --config FILE (repeatable, later wins)
  std::vector<std::string> assignments;   // --set section.key=value (repeatable, applied last)
  std::string log_level;                  // --log-level; empty = the config's log.level
  std::string log_file;                   // --log-file
  bool quiet = false;                     // -q: warnings and errors only
};

// defaults <- --config files <- --set flags.
Config MakeConfig(const GlobalOptions& global);

// Adds --rig FILE to a subcommand that reads the rig description.
CLI::Option* AddRigOption(CLI::App* command, std::string* rig);

// The rig a subcommand runs on: `flag` (its --rig) when given, else the config's experiment.rig.
// A given flag also becomes the config's experiment.rig, so that the settings the stage records
// and the config it writes name the rig it ran on.
RigSetup LoadCommandRig(const std::string& flag, Config& config);

// A subcommand and what it does once the command line is parsed (returns the exit code).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

// Each adds its subcommand to `app`.
Command AddInfoCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddConfigCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddSynthCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddCalibrateCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddTriangulateCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddCorrectCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddPose2dCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddTrainCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddEval2dCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddLabelsCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddAnglesCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddEmbedCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddReportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddRunCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddExportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddImportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);
Command AddCaptureCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out);

// The stages of `df3d run`: each runs its command on an experiment with the default flags, in
// the experiment's own folders; `out` gets the command's report.
void RunPose2dStage(const std::filesystem::path& experiment, const GlobalOptions& global, std::ostream& out);
void RunCalibrateStage(const std::filesystem::path& experiment, const GlobalOptions& global,
                       std::ostream& out);
void RunCorrectStage(const std::filesystem::path& experiment, const GlobalOptions& global, std::ostream& out);
void RunAnglesStage(const std::filesystem::path& experiment, const GlobalOptions& global, std::ostream& out);
void RunReportStage(const std::filesystem::path& experiment, const GlobalOptions& global, std::ostream& out);

// Calibrates the cameras from several points2d.csv files together (recordings of one rig) into
// `out`, with its report.json beside it (`out` without .toml, then .report.json).
void CalibrateFiles(const std::vector<std::string>& points2d, const std::filesystem::path& out,
                    const GlobalOptions& global, std::ostream& text);

// The settings fingerprint a stage records in the manifest (pipeline::kSettingsParameter): its
// config section without thread counts, and the rig file's text. `df3d run` redoes a stage whose
// recorded settings differ from the current ones.
std::string StageSettings(const Config& config, std::string_view stage);

// A model file as given, else the file of that name in df3d's models/ folder; InputError if neither.
std::filesystem::path ResolveModel(const std::string& name);

// Runs a stage command on `experiment` holding its run lock (df3d/run.lock), so that it never
// writes beside a `df3d run` or another stage command on the same folder; InputError naming the
// holder if one is working there. An empty or missing `experiment` runs `run` as it is (the
// command reports a missing folder itself).
int WithExperimentLock(const std::string& experiment, const std::function<int()>& run);

// "df3d X.Y.Z" and the versions of the libraries it was built with.
std::string VersionText();

}  // namespace df3d::cli
