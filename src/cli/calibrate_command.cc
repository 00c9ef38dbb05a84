// df3d calibrate: the cameras from the fly itself (epipolar test, Ceres bundle adjustment).
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "df3d/calibrate/calibrate.h"
#include "df3d/calibrate/report.h"
#include "df3d/geometry/ring.h"
#include "df3d/io/calibration.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/runner.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/version.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct CalibrateCommandOptions {
  std::string experiment;  // empty: standalone, from --points2d to --out
  // Several files (standalone only) are calibrated together, as recordings of one rig and day.
  std::vector<std::string> points2d;
  std::string initial;  // empty: the rig's nominal ring
  std::string out;
  std::string report;
  std::string rig;   // empty: the config's experiment.rig
  int threads = -1;  // -1: the config's
};

std::map<std::string, std::string> Parameters(const Config& config) {
  std::map<std::string, std::string> parameters;
  for (const char* key : {"epipolar_threshold_px", "outlier_px", "huber_px", "rounds", "schedule_factor",
                          "refine_distortion", "refine_intrinsics", "distortion_sigma", "reference_camera",
                          "bone_sigma", "symmetry_sigma", "max_iterations"}) {
    const std::string full = std::string("calibrate.") + key;
    if (std::string(key) == "rounds" || std::string(key) == "max_iterations" ||
        std::string(key) == "reference_camera") {
      parameters[key] = std::to_string(config.Int(full));
    } else if (std::string(key).starts_with("refine")) {
      parameters[key] = config.Bool(full) ? "true" : "false";
    } else {
      parameters[key] = fmt::format("{}", config.Double(full));
    }
  }
  parameters["static_joints"] = "\"" + config.String("calibrate.static_joints") + "\"";
  return parameters;
}

void PrintSummary(const CalibrationResult& result, std::ostream& out) {
  out << fmt::format("{:>6} {:>10} {:>8} {:>11} {:>10} {:>12}\n", "camera", "detections", "trusted",
                     "before px", "after px", "trusted px");
  for (const auto& c : result.per_camera) {
    out << fmt::format("{:>6} {:>10} {:>8} {:>11.3f} {:>10.3f} {:>12.3f}{}\n", c.id, c.detections, c.trusted,
                       c.mean_before_px, c.mean_after_px, c.trusted_mean_after_px,
                       c.adjusted ? "" : "  (not adjusted)");
  }
  out << fmt::format("{:>6} {:>10} {:>8} {:>11.3f} {:>10.3f} {:>12.3f}\n", "all", result.detections,
                     result.trusted, result.before.overall_mean_px, result.after.overall_mean_px,
                     result.trusted_after.overall_mean_px);
  out << fmt::format("{} epipolar outliers; {} rounds; {:.3f} s\n", result.epipolar_outliers,
                     result.rounds.size(), result.seconds);
}

// The detections of every file; each file's frames follow the previous file's, so that
// recordings calibrated together share the cameras and nothing else.
std::vector<Detection2D> ReadDetections(const std::vector<std::string>& files, const Skeleton& skeleton,
                                        const Points2DReadOptions& read) {
  std::vector<Detection2D> all;
  int offset = 0;
  for (const std::string& file : files) {
    std::vector<Detection2D> detections = ReadPoints2D(file, skeleton, read);
    int last = -1;
    for (Detection2D& d : detections) {
      last = std::max(last, d.frame);
      d.frame += offset;
    }
    offset += last + 1;
    all.insert(all.end(), detections.begin(), detections.end());
  }
  return all;
}

// calibrate.file: the cameras of a calibration made before (once per rig and day, say), checked
// against the rig and copied as they are.
int UseGivenCalibration(const std::string& given, const CalibrateCommandOptions& options,
                        const RigSetup& setup, const Config& config,
                        std::chrono::steady_clock::time_point start, std::ostream& out) {
  if (!fs::exists(given)) ThrowInputError("calibrate.file = {}: no such file", given);
  CheckCalibrationCoversRig(ReadCalibration(given), setup.rig, given);
  if (!fs::path(options.out).parent_path().empty())
    fs::create_directories(fs::path(options.out).parent_path());
  const nlohmann::json report = {{"df3d_version", Version()}, {"source", "calibrate.file"}, {"file", given}};
  if (!options.report.empty()) WriteTextFileAtomically(options.report, report.dump(2) + "\n");
  WriteTextFileAtomically(options.out, ReadTextFile(given));
  out << "used the calibration " << given << " as it is\nwrote " << options.out << "\n";
  if (options.experiment.empty()) return kExitOk;
  const fs::path experiment = options.experiment;
  config.Write(experiment / "df3d" / "config.toml");
  RecordStage(
      experiment, "calibrate", {ExperimentPath(given, experiment)},
      {{"file", "\"" + given + "\""}, {pipeline::kSettingsParameter, StageSettings(config, "calibrate")}},
      {ExperimentPath(options.out, experiment), ExperimentPath(options.report, experiment)},
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return kExitOk;
}

int RunCalibrate(CalibrateCommandOptions options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  Config config = MakeConfig(global);
  if (options.threads >= 0) config.Set("calibrate.threads=" + std::to_string(options.threads));
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path experiment = options.experiment;
  const bool in_experiment = !options.experiment.empty();
  if (in_experiment) {
    if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
    if (options.points2d.size() > 1) {
      ThrowInputError(
          "calibrate: several --points2d are calibrated together without an experiment folder "
          "(give --out)");
    }
    if (options.points2d.empty())
      options.points2d = {(experiment / "df3d" / "pose2d" / "points2d.csv").string()};
    if (options.out.empty())
      options.out = (experiment / "df3d" / "calibration" / "calibration.toml").string();
    if (options.report.empty())
      options.report = (fs::path(options.out).parent_path() / "report.json").string();
  } else if (options.points2d.empty() || options.out.empty()) {
    ThrowInputError("calibrate: give an experiment folder, or --points2d FILE and --out FILE");
  }
  if (const std::string given = config.String("calibrate.file"); !given.empty()) {
    return UseGivenCalibration(given, options, setup, config, start, out);
  }
  for (const std::string& file : options.points2d) {
    if (!fs::exists(file)) {
      ThrowInputError("{}: no such file (the detections to calibrate from{})", file,
                      in_experiment ? ": run `df3d pose2d` first, or give --points2d" : "");
    }
  }
  std::string points2d_names;
  for (const std::string& file : options.points2d)
    points2d_names += (points2d_names.empty() ? "" : " + ") + file;

  CameraGroup initial;
  std::string initial_origin;
  if (!options.initial.empty()) {
    initial = ReadCalibration(options.initial);
    initial_origin = options.initial;
  } else {
    initial = NominalCameras(setup.rig);
    initial_origin = "the nominal ring of rig " + setup.rig.name;
  }
  if (in_experiment) CheckCalibrationCoversRig(initial, setup.rig, initial_origin);

  Points2DReadOptions read_options;
  if (in_experiment) read_options.rig = &setup.rig;
  const std::vector<Detection2D> detections = ReadDetections(options.points2d, setup.skeleton, read_options);
  if (detections.empty()) ThrowInputError("{}: no detections", points2d_names);
  ObservationSet set = GroupObservations(detections, initial, points2d_names, initial_origin);
  spdlog::info("calibrate: {} detections of {} points in {} cameras, from {}", set.num_observations(),
               set.tracks.size(), initial.cameras.size(), initial_origin);

  if (options.points2d.size() > 1 && !config.String("calibrate.static_joints").empty()) {
    // One point per static joint holds within a recording, not across flies or tetherings.
    spdlog::info("calibrate: {} recordings together: static joints are not held (calibrate.static_joints)",
                 options.points2d.size());
    config.Set("calibrate.static_joints=\"\"");
  }
  const CalibrateOptions calibrate_options = CalibrateOptionsFromConfig(config, setup.skeleton, initial);
  const CalibrationResult result = Calibrate(std::move(set), initial, setup.skeleton, calibrate_options);
  for (const auto& warning : result.warnings) spdlog::warn("{}", warning);

  CameraGroup cameras = result.cameras;
  cameras.metadata.clear();
  cameras.metadata.push_back({"source", "\"df3d calibrate\""});
  // Inside an experiment, paths relative to it: the folder can move and its results stay the same.
  const auto named = [&](const std::string& path) {
    return in_experiment ? ExperimentPath(path, experiment) : path;
  };
  std::string sources;
  for (const std::string& file : options.points2d) sources += (sources.empty() ? "" : " + ") + named(file);
  cameras.metadata.push_back({"points2d", "\"" + sources + "\""});
  cameras.metadata.push_back({"initial", "\"" + initial_origin + "\""});
  cameras.metadata.push_back({"reprojection_error_px", fmt::format("{}", result.after.overall_mean_px)});

  CalibrationReportInputs inputs{sources, initial_origin, named(options.out), Parameters(config)};
  if (!fs::path(options.out).parent_path().empty())
    fs::create_directories(fs::path(options.out).parent_path());
  if (!options.report.empty() && !fs::path(options.report).parent_path().empty()) {
    fs::create_directories(fs::path(options.report).parent_path());
  }
  // The report first: the calibration, and then the manifest entry, mark the stage as done.
  if (!options.report.empty()) WriteCalibrationReport(options.report, result, inputs);
  WriteCalibration(options.out, cameras);
  PrintSummary(result, out);
  out << "wrote " << options.out << (options.report.empty() ? "" : " and " + options.report) << "\n";

  if (in_experiment) {
    config.Write(experiment / "df3d" / "config.toml");
    std::vector<std::string> stage_inputs = {ExperimentPath(options.points2d.front(), experiment)};
    std::map<std::string, std::string> parameters = inputs.parameters;
    parameters["initial"] = "\"" + initial_origin + "\"";
    parameters[pipeline::kSettingsParameter] = StageSettings(config, "calibrate");
    RecordStage(experiment, "calibrate", stage_inputs, parameters,
                {ExperimentPath(options.out, experiment), ExperimentPath(options.report, experiment)},
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return kExitOk;
}

}  // namespace

void CalibrateFiles(const std::vector<std::string>& points2d, const fs::path& out,
                    const GlobalOptions& global, std::ostream& text) {
  CalibrateCommandOptions options;
  options.points2d = points2d;
  options.out = out.string();
  fs::path report = out;
  report.replace_extension(".report.json");
  options.report = report.string();
  RunCalibrate(options, global, text);
}

void RunCalibrateStage(const fs::path& experiment, const GlobalOptions& global, std::ostream& out) {
  CalibrateCommandOptions options;
  options.experiment = experiment.string();
  RunCalibrate(options, global, out);
}

Command AddCalibrateCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<CalibrateCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "calibrate",
      "Calibrate the cameras with the fly as the target: epipolar outlier test, then Ceres bundle adjustment "
      "of "
      "the detections (robust Huber loss, a schedule from wide to tight, priors of a tethered fly)");
  command->add_option("experiment", options->experiment,
                      "Experiment folder: reads df3d/pose2d/points2d.csv, writes df3d/calibration/");
  command->add_option(
      "--points2d", options->points2d,
      "Detections (points2d.csv) instead of the experiment's; repeated without an experiment: "
      "recordings of one rig calibrated together");
  command->add_option("--initial", options->initial,
                      "Initial calibration (calibration.toml); default: the rig's nominal ring of cameras");
  command->add_option("--out", options->out, "Calibration to write");
  command->add_option("--report", options->report,
                      "report.json to write (default: next to --out in an experiment)");
  AddRigOption(command, &options->rig);
  command->add_option("--threads", options->threads, "Threads (0: every core; default: calibrate.threads)");
  return {command, [options, &global, &out] {
            return WithExperimentLock(options->experiment,
                                      [&] { return RunCalibrate(*options, global, out); });
          }};
}

}  // namespace df3d::cli
