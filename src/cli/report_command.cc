// df3d report: the experiment's df3d/report/ (index.html, figures, videos).
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/runner.h"
#include "df3d/report/report.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct ReportCommandOptions {
  std::string experiment;
  std::string rig;
  bool no_videos = false;
};

int RunReport(const ReportCommandOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  if (options.no_videos) config.Set("report.videos=false");
  const fs::path experiment = options.experiment;
  if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
  const RigSetup setup = LoadCommandRig(options.rig, config);
  report::ReportOptions report;
  report.videos = config.Bool("report.videos");
  report.video_frames = static_cast<int>(config.Int("report.video_frames"));
  report.frame = static_cast<int>(config.Int("report.frame"));
  report.image_scale = config.Double("report.image_scale");
  report.progress.line_interval_s = config.Double("progress.line_interval_s");
  if (!(report.image_scale > 0 && report.image_scale <= 4)) {
    ThrowInputError("report.image_scale = {}: expected a factor in (0, 4]", report.image_scale);
  }
  if (report.video_frames < 0)
    ThrowInputError("report.video_frames = {}: expected 0 or more", report.video_frames);

  const report::ReportSummary summary = report::WriteReport(experiment, setup, {}, report);
  for (const std::string& note : summary.notes) spdlog::info("report: {}", note);
  out << fmt::format(
      "{} frames; reprojection error of the corrected pose: mean {:.2f} px, median {:.2f} px; {} frames "
      "flagged\n",
      summary.frames, summary.reprojection_mean_px, summary.reprojection_median_px, summary.flagged);
  out << "wrote " << summary.directory.string() << "/index.html (" << summary.files.size() << " files)\n";

  config.Write(experiment / "df3d" / "config.toml");
  std::vector<std::string> outputs;
  for (const std::string& file : summary.files) outputs.push_back("df3d/report/" + file);
  RecordStage(experiment, "report", report::ReportInputPaths({}, experiment),
              {{"videos", report.videos ? "true" : "false"},
               {pipeline::kSettingsParameter, StageSettings(config, "report")}},
              outputs, summary.seconds);
  return kExitOk;
}

}  // namespace

void RunReportStage(const fs::path& experiment, const GlobalOptions& global, std::ostream& out) {
  ReportCommandOptions options;
  options.experiment = experiment.string();
  RunReport(options, global, out);
}

Command AddReportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<ReportCommandOptions>();
  CLI::App* command = app.add_subcommand("report",
                                         "Write df3d/report/: index.html with the reprojection errors, the "
                                         "detections on every camera, 3D views, "
                                         "joint angles and flagged frames; videos of the 2D and 3D pose");
  command->add_option("experiment", options->experiment, "Experiment folder (after df3d correct)")
      ->required();
  AddRigOption(command, &options->rig);
  command->add_flag("--no-videos", options->no_videos, "Skip video_2d.mp4 and video_3d.mp4 (report.videos)");
  return {command, [options, &global, &out] {
            return WithExperimentLock(options->experiment, [&] { return RunReport(*options, global, out); });
          }};
}

}  // namespace df3d::cli
