// df3d triangulate: 3D points from 2D detections and a calibration.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/calibrate/triangulate.h"
#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct TriangulateCommandOptions {
  std::string experiment;
  std::string points2d;
  std::string calibration;
  std::string out;
  std::string rig;
  double subset_threshold_px = -1.0;  // < 0: the config's
  int threads = -1;                   // < 0: the config's
};

int RunTriangulate(TriangulateCommandOptions options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  Config config = MakeConfig(global);
  if (options.subset_threshold_px >= 0.0) {
    config.Set(fmt::format("triangulate.subset_threshold_px={}", options.subset_threshold_px));
  }
  if (options.threads >= 0) config.Set("triangulate.threads=" + std::to_string(options.threads));
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path experiment = options.experiment;
  const bool in_experiment = !options.experiment.empty();
  if (in_experiment) {
    if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
    if (options.points2d.empty())
      options.points2d = (experiment / "df3d" / "pose2d" / "points2d.csv").string();
    if (options.calibration.empty()) {
      options.calibration = (experiment / "df3d" / "calibration" / "calibration.toml").string();
    }
    if (options.out.empty()) options.out = (experiment / "df3d" / "pose3d" / "points3d.csv").string();
  } else if (options.points2d.empty() || options.calibration.empty() || options.out.empty()) {
    ThrowInputError("triangulate: give an experiment folder, or --points2d, --calibration and --out");
  }
  for (const auto& [file, what] :
       {std::pair{options.points2d, "the detections"}, std::pair{options.calibration, "the calibration"}}) {
    if (!fs::exists(file)) ThrowInputError("{}: no such file ({})", file, what);
  }

  const CameraGroup cameras = ReadCalibration(options.calibration);
  Points2DReadOptions read_options;
  if (in_experiment) read_options.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadPoints2D(options.points2d, setup.skeleton, read_options);
  const ObservationSet set = GroupObservations(detections, cameras, options.points2d, options.calibration);

  TriangulateOptions triangulate;
  triangulate.triangulation.refine_iterations = static_cast<int>(config.Int("triangulate.refine_iterations"));
  triangulate.triangulation.weight_by_score = config.Bool("triangulate.weight_by_score");
  triangulate.triangulation.subset_threshold_px = config.Double("triangulate.subset_threshold_px");
  triangulate.threads = static_cast<int>(config.Int("triangulate.threads"));
  if (in_experiment && set.last_frame >= 0) triangulate.frames = set.last_frame + 1;
  const TriangulateResult result = TriangulateDetections(set, cameras, setup.skeleton, triangulate);
  for (const auto& warning : result.warnings) spdlog::warn("{}", warning);

  if (!fs::path(options.out).parent_path().empty())
    fs::create_directories(fs::path(options.out).parent_path());
  WritePoints3D(options.out, result.points, setup.skeleton);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out << fmt::format(
      "{} of {} points triangulated ({} frames); mean reprojection error {:.3f} px over {} detections\n",
      result.triangulated, result.tracks, result.points.num_frames(), result.stats.overall_mean_px,
      result.stats.total);
  out << "wrote " << options.out << "\n";
  if (in_experiment) {
    std::map<std::string, std::string> parameters = {
        {"refine_iterations", std::to_string(triangulate.triangulation.refine_iterations)},
        {"weight_by_score", triangulate.triangulation.weight_by_score ? "true" : "false"},
        {"subset_threshold_px", fmt::format("{}", triangulate.triangulation.subset_threshold_px)}};
    RecordStage(
        experiment, "triangulate",
        {ExperimentPath(options.points2d, experiment), ExperimentPath(options.calibration, experiment)},
        parameters, {ExperimentPath(options.out, experiment)}, seconds);
  }
  return kExitOk;
}

}  // namespace

Command AddTriangulateCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<TriangulateCommandOptions>();
  CLI::App* command = app.add_subcommand("triangulate",
                                         "Triangulate 2D detections into points3d.csv: linear (DLT) on "
                                         "undistorted points, score-weighted, best camera "
                                         "subset, refined on the reprojection error");
  command->add_option("experiment", options->experiment,
                      "Experiment folder: df3d/pose2d/points2d.csv and df3d/calibration/calibration.toml to "
                      "df3d/pose3d/points3d.csv");
  command->add_option("--points2d", options->points2d, "Detections (points2d.csv)");
  command->add_option("--calibration", options->calibration, "Calibration (calibration.toml)");
  command->add_option("--out", options->out, "points3d.csv to write");
  command->add_option("--subset-threshold", options->subset_threshold_px,
                      "Best camera subset above this reprojection error, px (0: every camera)");
  AddRigOption(command, &options->rig);
  command->add_option("--threads", options->threads, "Threads (0: every core)");
  return {command, [options, &global, &out] { return RunTriangulate(*options, global, out); }};
}

}  // namespace df3d::cli
