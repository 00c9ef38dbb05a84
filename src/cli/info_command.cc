// df3d info <exp>: what an experiment folder holds and which stages are done.
#include <memory>
#include <optional>

#include "commands.h"
#include "df3d/io/config_files.h"
#include "df3d/io/experiment.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/runner.h"
#include "df3d/util/error.h"

namespace df3d::cli {
namespace {

struct InfoOptions {
  std::string experiment;
  std::string rig;  // empty: the config's experiment.rig
};

int RunInfo(const InfoOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const Experiment e = DiscoverExperiment(options.experiment, setup.rig);

  std::string ids;
  for (const int id : e.camera_ids) ids += (ids.empty() ? "" : " ") + std::to_string(id);
  out << "experiment: " << e.root.string() << "\n";
  out << "rig: " << setup.rig.name << " (skeleton " << setup.skeleton.name() << ", "
      << setup.skeleton.num_joints() << " joints)\n";
  out << "cameras: " << e.camera_ids.size() << " (" << ids << ")\n";
  out << "frames: " << e.num_frames;
  if (e.first_frame != 0) out << " (" << e.first_frame << ".." << e.first_frame + e.num_frames - 1 << ")";
  out << "\n";
  out << "image size: " << e.width << "x" << e.height << "\n";
  if (e.source == FrameSourceKind::kImages) {
    out << "source: images (" << e.num_frames * static_cast<int>(e.camera_ids.size()) << " files)\n";
  } else {
    out << "source: videos (" << e.videos.size() << " files)\n";
  }
  for (const auto& note : e.notes) out << "note: " << note << "\n";

  const Manifest manifest = Manifest::Load(e.output_dir() / "manifest.json");
  std::string done, not_done;
  for (const std::string_view stage : kPipelineStages) {
    // As `df3d run` decides: recorded, inputs and outputs unchanged, the same settings.
    const pipeline::Stage current{std::string(stage), StageSettings(config, stage), {}};
    const std::optional<std::string> why = pipeline::WhyRun(manifest, current, e.root, false);
    if (!why) {
      done += (done.empty() ? "" : " ") + std::string(stage);
    } else {
      not_done += (not_done.empty() ? "" : " ") + std::string(stage);
      if (*why != "not done") not_done += " (stale: " + *why + ")";
    }
  }
  out << "stages done: " << (done.empty() ? "none" : done) << "\n";
  out << "stages to do: " << (not_done.empty() ? "none" : not_done) << "\n";
  return kExitOk;
}

}  // namespace

Command AddInfoCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* command = app.add_subcommand("info",
                                         "Describe an experiment folder: cameras, frames, "
                                         "image size, source and the stages done");
  command->add_option("experiment", options->experiment, "Experiment folder (holding images/)")->required();
  AddRigOption(command, &options->rig);
  return {command, [options, &global, &out] { return RunInfo(*options, global, out); }};
}

}  // namespace df3d::cli
