// df3d angles: the 34 joint angles of every frame, from the corrected 3D pose.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/embed/joint_angles.h"
#include "df3d/io/config_files.h"
#include "df3d/io/manifest.h"
#include "df3d/io/points3d.h"
#include "df3d/pipeline/runner.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct AnglesCommandOptions {
  std::string experiment;
  std::string points3d;  // default: <exp>/df3d/pose3d/points3d.csv
  std::string out;       // default: <exp>/df3d/angles/angles.csv
  std::string rig;
};

int RunAngles(const AnglesCommandOptions& options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  Config config = MakeConfig(global);
  const fs::path experiment = options.experiment;
  if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
  const fs::path points_path =
      options.points3d.empty() ? experiment / "df3d" / "pose3d" / "points3d.csv" : fs::path(options.points3d);
  if (!fs::exists(points_path)) {
    ThrowInputError(
        "{}: no such file (the 3D pose: run df3d correct or df3d triangulate first, or give --points3d)",
        points_path.string());
  }
  const fs::path out_path =
      options.out.empty() ? experiment / "df3d" / "angles" / "angles.csv" : fs::path(options.out);
  const RigSetup setup = LoadCommandRig(options.rig, config);

  JointAngleOptions angles;
  angles.max_gap = static_cast<int>(config.Int("angles.max_gap"));
  angles.filter = config.Bool("angles.filter");
  angles.one_euro.min_cutoff = config.Double("angles.min_cutoff");
  angles.one_euro.beta = config.Double("angles.beta");
  angles.one_euro.d_cutoff = config.Double("angles.d_cutoff");
  if (angles.max_gap < 0) ThrowInputError("angles.max_gap = {}: expected 0 or more frames", angles.max_gap);

  const Points3D points = ReadPoints3D(points_path, setup.skeleton);
  const Angles result = ComputeJointAngles(points, setup.skeleton, setup.rig.fps, angles);
  if (!out_path.parent_path().empty()) fs::create_directories(out_path.parent_path());
  WriteAngles(out_path, result);
  const Eigen::Index known = (result.values == result.values).count();
  out << fmt::format("{} angles x {} frames ({:.1f}% known) at {} fps\nwrote {}\n", result.names.size(),
                     result.fnum.size(), 100.0 * known / std::max<Eigen::Index>(1, result.values.size()),
                     setup.rig.fps, out_path.string());
  // A stage of the experiment only when it wrote into the experiment (a read-only recording can
  // be processed with --out elsewhere).
  if (!options.out.empty()) return kExitOk;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RecordStage(experiment, "angles", {ExperimentPath(points_path, experiment)},
              {{"max_gap", std::to_string(angles.max_gap)},
               {"filter", angles.filter ? "true" : "false"},
               {"min_cutoff", fmt::format("{}", angles.one_euro.min_cutoff)},
               {"beta", fmt::format("{}", angles.one_euro.beta)},
               {"d_cutoff", fmt::format("{}", angles.one_euro.d_cutoff)},
               {"fps", fmt::format("{}", setup.rig.fps)},
               {pipeline::kSettingsParameter, StageSettings(config, "angles")}},
              {ExperimentPath(out_path, experiment)}, seconds);
  return kExitOk;
}

}  // namespace

void RunAnglesStage(const fs::path& experiment, const GlobalOptions& global, std::ostream& out) {
  AnglesCommandOptions options;
  options.experiment = experiment.string();
  RunAngles(options, global, out);
}

Command AddAnglesCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<AnglesCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "angles",
      "Joint angles (34 per frame) from the 3D pose: gaps filled, 1-euro filtered, into angles.csv");
  command->add_option("experiment", options->experiment, "Experiment folder")->required();
  command->add_option("--points3d", options->points3d, "3D pose (default: df3d/pose3d/points3d.csv)");
  command->add_option("--out", options->out, "angles.csv to write (default: df3d/angles/angles.csv)");
  AddRigOption(command, &options->rig);
  return {command, [options, &global, &out] {
            return WithExperimentLock(options->experiment, [&] { return RunAngles(*options, global, out); });
          }};
}

}  // namespace df3d::cli
