// df3d correct: pictorial structures over the pose2d stage's heatmap candidates.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/correct/correct.h"
#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/runner.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct CorrectCommandOptions {
  std::string experiment;
  std::string calibration;  // empty: the experiment's df3d/calibration/calibration.toml
  std::string annotations;  // optional points2d-format file
  std::string rig;
  int threads = -1;
};

int RunCorrect(CorrectCommandOptions options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  Config config = MakeConfig(global);
  if (options.threads >= 0) config.Set("correct.threads=" + std::to_string(options.threads));
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path experiment = options.experiment;
  if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
  const fs::path candidates_path = experiment / "df3d" / "pose2d" / "candidates.npy";
  if (!fs::exists(candidates_path)) {
    ThrowInputError("{}: no such file (the heatmap candidates: run `df3d pose2d` first)",
                    candidates_path.string());
  }
  if (options.calibration.empty()) {
    options.calibration = (experiment / "df3d" / "calibration" / "calibration.toml").string();
  }
  if (!fs::exists(options.calibration)) {
    ThrowInputError("{}: no such file (the calibration: run `df3d calibrate` first, or give --calibration)",
                    options.calibration);
  }
  const CameraGroup cameras =
      InRigOrder(ReadCalibration(options.calibration), setup.rig, options.calibration);
  const CandidateFile candidates(candidates_path, setup.rig, setup.skeleton);
  std::vector<Detection2D> annotations;
  if (!options.annotations.empty()) {
    Points2DReadOptions read;
    read.rig = &setup.rig;
    annotations = ReadPoints2D(options.annotations, setup.skeleton, read);
    spdlog::info("correct: {} manual annotations from {}", annotations.size(), options.annotations);
  }

  const CorrectOptions correct_options = CorrectOptionsFromConfig(config);
  const CorrectionResult result =
      Correct(candidates, cameras, setup, correct_options, annotations, options.annotations);

  const fs::path dir = experiment / "df3d" / "pose3d";
  fs::create_directories(dir);
  WritePoints2D(dir / "points2d_corrected.csv", result.corrected, setup.skeleton);
  WritePoints3D(dir / "points3d.csv", result.points, setup.skeleton);
  WriteFlaggedFrames(dir / "flagged_frames.csv", result.flagged, setup.skeleton);
  WriteTextFileAtomically(dir / "report.json", FormatCorrectionReport(result, setup.skeleton));
  config.Write(experiment / "df3d" / "config.toml");

  int changed = 0, dropped = 0, detections = 0;
  for (const auto& j : result.per_joint) {
    changed += j.changed;
    dropped += j.dropped;
    detections += j.detections;
  }
  out << fmt::format(
      "{} frames: {} of {} detections changed to another candidate, {} dropped; {} frames flagged; "
      "{:.0f} frames/s\n",
      candidates.frames(), changed, detections, dropped, result.flagged.size(),
      candidates.frames() / std::max(result.seconds, 1e-9));
  out << "wrote " << dir.string()
      << "/{points3d.csv, points2d_corrected.csv, flagged_frames.csv, report.json}\n";

  std::vector<std::string> inputs = {"df3d/pose2d/candidates.npy",
                                     ExperimentPath(options.calibration, experiment)};
  if (!options.annotations.empty()) inputs.push_back(ExperimentPath(options.annotations, experiment));
  std::map<std::string, std::string> parameters = {
      {"pair_candidates", std::to_string(correct_options.pictorial.pair_candidates)},
      {"max_hypotheses", std::to_string(correct_options.pictorial.max_hypotheses)},
      {"sigma_px", fmt::format("{}", correct_options.pictorial.sigma_px)},
      {"floor", fmt::format("{}", correct_options.pictorial.floor)},
      {"bone_weight", fmt::format("{}", correct_options.pictorial.bone_weight)},
      {"snap_px", fmt::format("{}", correct_options.pictorial.snap_px)},
      {pipeline::kSettingsParameter, StageSettings(config, "correct")}};
  RecordStage(experiment, "correct", inputs, parameters,
              {"df3d/pose3d/points3d.csv", "df3d/pose3d/points2d_corrected.csv",
               "df3d/pose3d/flagged_frames.csv", "df3d/pose3d/report.json"},
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

}  // namespace

void RunCorrectStage(const fs::path& experiment, const GlobalOptions& global, std::ostream& out) {
  CorrectCommandOptions options;
  options.experiment = experiment.string();
  RunCorrect(options, global, out);
}

Command AddCorrectCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<CorrectCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "correct",
      "Correct the 2D detections and triangulate them with pictorial structures: the most probable 3D pose "
      "given "
      "every camera's heatmap candidates and the bone lengths, by exact max-sum on the skeleton");
  command
      ->add_option("experiment", options->experiment,
                   "Experiment folder: df3d/pose2d/candidates.npy and the calibration to df3d/pose3d/")
      ->required();
  command->add_option("--calibration", options->calibration,
                      "Calibration (default: the experiment's df3d/calibration/calibration.toml)");
  command->add_option("--annotations", options->annotations,
                      "Manual annotations (points2d.csv format): the only candidate of their heatmap");
  AddRigOption(command, &options->rig);
  command->add_option("--threads", options->threads, "Threads (0: every core)");
  return {command, [options, &global, &out] {
            return WithExperimentLock(options->experiment, [&] { return RunCorrect(*options, global, out); });
          }};
}

}  // namespace df3d::cli
