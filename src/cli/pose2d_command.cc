// df3d pose2d: the Stacked Hourglass over every frame of every camera.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/runner.h"
#include "df3d/pose2d/pose2d.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct Pose2dCommandOptions {
  std::string experiment;
  std::string model;
  std::string device;
  std::string rig;
  std::string out;  // empty: the experiment's df3d/pose2d, recorded in its manifest
  int threads = -1;
  int batch = 0;
  bool heatmaps = false;
};

int RunPose2dCommand(const Pose2dCommandOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  if (!options.model.empty()) config.Set("pose2d.model=" + options.model);
  if (!options.device.empty()) config.Set("pose2d.device=" + options.device);
  if (options.threads >= 0) config.Set("pose2d.threads=" + std::to_string(options.threads));
  if (options.batch > 0) config.Set("pose2d.batch=" + std::to_string(options.batch));
  if (options.heatmaps) config.Set("pose2d.heatmaps=true");
  Pose2dConfig pose = Pose2dConfigFromConfig(config);
  pose.options.progress.line_interval_s = config.Double("progress.line_interval_s");
  pose.options.output_dir = options.out;
  const fs::path model = ResolveModel(pose.model.string());

  const RigSetup setup = LoadCommandRig(options.rig, config);
  DiscoverOptions discover;
  discover.require_rig_size = false;
  const Experiment experiment = DiscoverExperiment(options.experiment, setup.rig, discover);
  for (const std::string& note : experiment.notes) spdlog::warn("{}", note);

  Detector detector(model, pose.detector);
  const ModelInfo& info = detector.info();
  spdlog::info("pose2d: {} ({} stacks, {} features, {} maps) on {}, {:.1f} GFLOP per image", model.string(),
               info.shape.stacks, info.shape.features, info.shape.joints, detector.device(),
               detector.flops_per_image() * 1e-9);
  const Pose2dStats stats = RunPose2d(experiment, setup, detector, pose.options);
  for (const std::string& w : stats.warnings) spdlog::warn("{}", w);
  const double rate = stats.images / std::max(stats.network_seconds, 1e-9);
  out << fmt::format(
      "{} frames x {} cameras: {} network images, {:.2f} images/s ({:.1f} GFLOP/s), {:.1f} s\n", stats.frames,
      stats.cameras, stats.images, rate, rate * detector.flops_per_image() * 1e-9, stats.seconds);
  const fs::path dir = options.out.empty() ? experiment.output_dir() / "pose2d" : fs::path(options.out);
  out << "wrote " << dir.string() << "/{candidates.npy, points2d.csv"
      << (pose.options.heatmaps ? ", heatmaps.npy" : "") << "}\n";
  if (!options.out.empty()) return kExitOk;  // standalone: the experiment is not touched

  config.Write(experiment.output_dir() / "config.toml");
  std::vector<std::string> outputs = {"df3d/pose2d/candidates.npy", "df3d/pose2d/points2d.csv"};
  if (pose.options.heatmaps) outputs.push_back("df3d/pose2d/heatmaps.npy");
  RecordStage(experiment.root, "pose2d", {"images", ExperimentPath(model, experiment.root)},
              {{"model", fmt::format("\"{}\"", model.string())},
               {"batch", std::to_string(pose.options.batch)},
               {"peaks", std::to_string(pose.options.peaks.peaks)},
               {"min_peak", fmt::format("{}", pose.options.peaks.min_value)},
               {pipeline::kSettingsParameter, StageSettings(config, "pose2d")}},
              outputs, stats.seconds);
  return kExitOk;
}

}  // namespace

void RunPose2dStage(const fs::path& experiment, const GlobalOptions& global, std::ostream& out) {
  Pose2dCommandOptions options;
  options.experiment = experiment.string();
  RunPose2dCommand(options, global, out);
}

fs::path ResolveModel(const std::string& name) {
  if (name.empty()) {
    ThrowInputError(
        "pose2d: no model (give --model FILE or set pose2d.model; `df3d train` makes one, "
        "tools/convert_checkpoint.py converts a DeepFly3D checkpoint)");
  }
  const fs::path given = name;
  if (fs::exists(given)) return given;
  const fs::path shipped = fs::path(DF3D_MODELS_DIR) / given;
  if (given.is_relative() && fs::exists(shipped)) return shipped;
  ThrowInputError("{}: no such model file (nor in {})", name, DF3D_MODELS_DIR);
}

Command AddPose2dCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<Pose2dCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "pose2d", "Detect the joints in every image with the Stacked Hourglass: heatmap peaks to df3d/pose2d/");
  command->add_option("experiment", options->experiment, "Experiment folder (images/ or videos)")->required();
  command->add_option("--model", options->model, "Model file (default: the config's pose2d.model)");
  command->add_option("--device", options->device, "cpu or cuda (default: pose2d.device)");
  command->add_option("--threads", options->threads, "CPU threads (0: every core; default: pose2d.threads)");
  command->add_option("--batch", options->batch, "Images per forward pass (default: pose2d.batch)");
  command->add_flag("--heatmaps", options->heatmaps, "Also write heatmaps.npy (uint8)");
  command->add_option(
      "--out", options->out,
      "Write here instead of the experiment's df3d/pose2d (a read-only experiment; no manifest entry)");
  AddRigOption(command, &options->rig);
  return {command, [options, &global, &out] {
            return WithExperimentLock(options->experiment,
                                      [&] { return RunPose2dCommand(*options, global, out); });
          }};
}

}  // namespace df3d::cli
