// df3d export and df3d import: results for Anipose, DeepLabCut and DeepFly3D's post-processing;
// 2D detections of DeepLabCut and SLEAP as df3d's pose2d stage.
#include <fmt/core.h>
#include <spawn.h>
#include <spdlog/spdlog.h>
#include <sys/wait.h>

#include <filesystem>
#include <memory>

#include "commands.h"
#include "df3d/exchange/dlc.h"
#include "df3d/exchange/exchange.h"
#include "df3d/exchange/nwb.h"
#include "df3d/exchange/sleap.h"
#include "df3d/io/config_files.h"
#include "df3d/io/experiment.h"
#include "df3d/io/manifest.h"
#include "df3d/util/error.h"

extern char** environ;

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

struct ExportOptions {
  std::string format;
  std::string experiment;
  std::string out;  // default: <exp>/df3d/export/<format>/
  std::string rig;
};

// tools/export_deepfly3d.py with Debian's Python; its exit code.
int RunDeepFly3dExport(const fs::path& experiment, const fs::path& out) {
  const fs::path script = fs::path(DF3D_TOOLS_DIR) / "export_deepfly3d.py";
  if (!fs::exists(script)) ThrowInputError("{}: missing (the DeepFly3D exporter)", script.string());
  std::vector<std::string> args = {"/usr/bin/python3", script.string(), experiment.string()};
  if (!out.empty()) args.insert(args.end(), {"--out", out.string()});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    ThrowInputError("cannot run {} (python3-numpy and python3-pandas are needed)", args[0]);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : kExitInternalError;
}

int RunExport(const ExportOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const fs::path experiment = options.experiment;
  if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
  if (options.format == "deepfly3d") return RunDeepFly3dExport(experiment, options.out);
  const RigSetup setup = LoadCommandRig(options.rig, config);
  const fs::path dir =
      options.out.empty() ? experiment / "df3d" / "export" / options.format : fs::path(options.out);
  std::string trial = fs::absolute(experiment).lexically_normal().filename().string();
  if (trial.empty()) trial = fs::absolute(experiment).lexically_normal().parent_path().filename().string();
  std::vector<fs::path> written;
  if (options.format == "anipose") {
    written = exchange::ExportAnipose(experiment, dir, trial, setup);
  } else if (options.format == "dlc") {
    written = exchange::ExportDlc(experiment, dir, setup);
  } else if (options.format == "nwb") {
    written = {exchange::ExportNwb(experiment, dir, trial, setup)};
  } else {
    ThrowInputError("--format {}: expected anipose, dlc, nwb or deepfly3d", options.format);
  }
  for (const fs::path& file : written) out << "wrote " << file.string() << "\n";
  return kExitOk;
}

struct ImportOptions {
  std::string format;
  std::string experiment;
  std::vector<std::string> files;
  std::vector<int> cameras;  // ids of the files, in order; default: from their names
  std::string rig;
  int track = 0;
};

int RunImport(const ImportOptions& options, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  const fs::path experiment = options.experiment;
  if (!fs::is_directory(experiment)) ThrowInputError("{}: no such experiment folder", experiment.string());
  if (options.format != "dlc" && options.format != "sleap") {
    ThrowInputError("--format {}: expected dlc (CSV) or sleap (analysis HDF5)", options.format);
  }
  const RigSetup setup = LoadCommandRig(options.rig, config);
  std::vector<int> ids = options.cameras;
  if (!ids.empty()) {
    if (ids.size() != options.files.size()) {
      ThrowInputError("--cameras: {} ids for {} files", ids.size(), options.files.size());
    }
  } else {
    for (const std::string& file : options.files) {
      const int id = exchange::CameraIdFromFileName(file);
      if (id < 0)
        ThrowInputError("{}: no camera number in the file name (give --cameras, one id per file)", file);
      ids.push_back(id);
    }
  }
  std::vector<Detection2D> detections;
  std::vector<std::string> sources;
  int last_frame = -1;
  for (std::size_t i = 0; i < options.files.size(); ++i) {
    if (setup.rig.CameraIndex(ids[i]) < 0) {
      ThrowInputError("{}: camera {} is not one of rig {}'s", options.files[i], ids[i], setup.rig.name);
    }
    const auto read = options.format == "dlc" ? exchange::ReadDlcCsv(options.files[i], ids[i], setup.skeleton)
                                              : exchange::ReadSleapAnalysis(options.files[i], ids[i],
                                                                            setup.skeleton, options.track);
    for (const Detection2D& d : read) last_frame = std::max(last_frame, d.frame);
    detections.insert(detections.end(), read.begin(), read.end());
    sources.push_back(ExperimentPath(options.files[i], experiment));
  }
  // As many frames as the recording has, when its images are there.
  int frames = last_frame + 1;
  try {
    DiscoverOptions discover;
    discover.check_every_image = false;
    discover.require_rig_size = false;
    const Experiment e = DiscoverExperiment(experiment, setup.rig, discover);
    if (e.num_frames < frames) {
      ThrowInputError("{}: detections up to frame {}, but the recording has {} frames", options.files.front(),
                      last_frame, e.num_frames);
    }
    frames = e.num_frames;
  } catch (const InputError& error) {
    if (fs::exists(experiment / "images")) throw;
    spdlog::info("import: no images/ ({}); {} frames from the detections", error.what(), frames);
  }
  if (frames <= 0) ThrowInputError("{}: no detections", options.files.front());
  exchange::WriteImportedPose2d(experiment, detections, frames, setup, sources, options.format);
  out << fmt::format(
      "{} detections of {} cameras, {} frames\nwrote {}/df3d/pose2d/{{points2d.csv, candidates.npy}}\n",
      detections.size(), ids.size(), frames, experiment.string());
  return kExitOk;
}

}  // namespace

Command AddExportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<ExportOptions>();
  CLI::App* command = app.add_subcommand(
      "export",
      "Write an experiment's results for other tools: anipose (pose-3d, angles, calibration), dlc (one "
      "DeepLabCut CSV per camera), nwb (Neurodata Without Borders with ndx-pose: 3D and 2D pose, "
      "joint angles), deepfly3d (DeepFly3D's result pickle, for df3dPostProcessing)");
  command->add_option("--format", options->format, "anipose, dlc, nwb or deepfly3d")->required();
  command->add_option("experiment", options->experiment, "Experiment folder")->required();
  command->add_option("--out", options->out,
                      "Folder (file for deepfly3d) to write; default df3d/export/<format>/");
  AddRigOption(command, &options->rig);
  return {command, [options, &global, &out] { return RunExport(*options, global, out); }};
}

Command AddImportCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<ImportOptions>();
  CLI::App* command = app.add_subcommand(
      "import",
      "Take 2D detections of DeepLabCut (CSV) or SLEAP (analysis HDF5), one file per camera, as the "
      "experiment's pose2d stage: then df3d calibrates, corrects and triangulates them");
  command->add_option("--format", options->format, "dlc or sleap")->required();
  command->add_option("experiment", options->experiment, "Experiment folder")->required();
  command->add_option("files", options->files, "One file per camera")->required();
  command
      ->add_option("--cameras", options->cameras,
                   "Camera ids of the files, in order (default: the number after 'cam' in each name)")
      ->delimiter(',');
  command->add_option("--track", options->track, "SLEAP: the track to take (default 0)");
  AddRigOption(command, &options->rig);
  return {command, [options, &global, &out] { return RunImport(*options, global, out); }};
}

}  // namespace df3d::cli
