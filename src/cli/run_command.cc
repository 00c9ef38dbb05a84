// df3d run: every stage that is not done, for one experiment or many.
#include <fcntl.h>
#include <fmt/core.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>
#include <thread>

#include "commands.h"
#include "df3d/io/manifest.h"
#include "df3d/pipeline/experiments.h"
#include "df3d/pipeline/forked.h"
#include "df3d/pipeline/runner.h"
#include "df3d/pipeline/summary.h"
#include "df3d/util/error.h"
#include "df3d/util/log.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;
using pipeline::ExperimentRun;
using pipeline::StageAction;
using pipeline::StageRun;

struct RunCommandOptions {
  std::vector<std::string> folders;
  bool recursive = false;  // -r: search the folders for experiments
  std::string from_file;   // --from-file LIST
  std::string from, to;    // stage range
  bool force = false;
  int jobs = 1;
  std::string calibration;         // one calibration for every experiment
  std::string calibrate_together;  // computed once from every experiment's detections, into this file
  std::string rig;
  int threads = -1;  // per experiment; -1: every core divided among the jobs
};

std::vector<fs::path> CollectExperiments(const RunCommandOptions& options) {
  std::vector<fs::path> experiments;
  for (const std::string& folder : options.folders) {
    if (options.recursive) {
      const auto found = pipeline::FindExperiments(folder);
      if (found.empty()) spdlog::warn("{}: no experiment folder (holding images/) below it", folder);
      experiments.insert(experiments.end(), found.begin(), found.end());
    } else {
      experiments.emplace_back(folder);
    }
  }
  if (!options.from_file.empty()) {
    const auto listed = pipeline::ReadExperimentList(options.from_file);
    experiments.insert(experiments.end(), listed.begin(), listed.end());
  }
  experiments = pipeline::UniqueExperiments(experiments);
  if (experiments.empty())
    ThrowInputError("run: no experiment folders (give folders, -r ROOT or --from-file LIST)");
  return experiments;
}

// The global options every stage runs with: the user's, then what `df3d run`'s own flags set.
GlobalOptions StageOptions(const RunCommandOptions& options, const GlobalOptions& global, int jobs) {
  GlobalOptions stage = global;
  if (!options.calibration.empty()) {
    if (!fs::exists(options.calibration))
      ThrowInputError("--calibration {}: no such file", options.calibration);
    stage.assignments.push_back("calibrate.file=" +
                                fs::absolute(options.calibration).lexically_normal().string());
  }
  if (!options.rig.empty()) stage.assignments.push_back("experiment.rig=" + options.rig);
  int threads = options.threads;
  if (threads < 0 && jobs > 1)
    threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / jobs);
  if (threads >= 0) {
    for (const char* key : {"pose2d.threads", "correct.threads", "triangulate.threads"}) {
      stage.assignments.push_back(fmt::format("{}={}", key, threads));
    }
  }
  return stage;
}

using StageFunction = void (*)(const fs::path&, const GlobalOptions&, std::ostream&);

std::vector<pipeline::Stage> MakeStages(const GlobalOptions& stage_options) {
  const Config config = MakeConfig(stage_options);
#ifdef DF3D_WITH_TORCH
  const StageFunction pose2d = RunPose2dStage;
#else
  const StageFunction pose2d = [](const fs::path&, const GlobalOptions&, std::ostream&) {
    ThrowInputError(
        "pose2d: this df3d was built without libtorch; give detections (df3d/pose2d/) or rebuild");
  };
#endif
  const std::pair<const char*, StageFunction> functions[] = {{"pose2d", pose2d},
                                                             {"calibrate", RunCalibrateStage},
                                                             {"correct", RunCorrectStage},
                                                             {"angles", RunAnglesStage},
                                                             {"report", RunReportStage}};
  std::vector<pipeline::Stage> stages;
  for (const auto& [name, function] : functions) {
    stages.push_back({name, StageSettings(config, name), [function, stage_options, name](const fs::path& e) {
                        std::ostringstream text;
                        function(e, stage_options, text);
                        std::istringstream lines(text.str());
                        for (std::string line; std::getline(lines, line);) spdlog::info("{}: {}", name, line);
                      }});
  }
  return stages;
}

fs::path NewLogFile(const fs::path& experiment) {
  const fs::path dir = experiment / "df3d" / "log";
  fs::create_directories(dir);
  std::string stamp = UtcTimestamp();
  std::erase(stamp, ':');
  std::erase(stamp, '-');
  return dir / fmt::format("run_{}_{}.log", stamp, ::getpid());
}

std::string Describe(const StageRun& stage, bool started) {
  if (started) return fmt::format("{} ({})", stage.stage, stage.reason);
  switch (stage.action) {
    case StageAction::kRan:
      return fmt::format("{} done in {:.1f} s", stage.stage, stage.seconds);
    case StageAction::kDone:
      return fmt::format("{} already done", stage.stage);
    case StageAction::kFailed:
      return fmt::format("{} FAILED: {}", stage.stage, stage.reason);
    default:
      return stage.stage;
  }
}

// One experiment in this process, logged to its own file as well.
ExperimentRun RunHere(const fs::path& experiment, const std::vector<pipeline::Stage>& stages,
                      const pipeline::RunOptions& run_options, const pipeline::StageObserver& observer,
                      fs::path file = {}) {
  std::unique_ptr<ScopedLogFile> log;
  std::error_code ec;
  if (fs::is_directory(experiment, ec)) {
    try {
      if (file.empty()) file = NewLogFile(experiment);
      log = std::make_unique<ScopedLogFile>(file);
      spdlog::debug("df3d run {}: log {}", experiment.string(), file.string());
    } catch (const std::exception& error) {
      spdlog::warn("{}: no log file ({})", experiment.string(), error.what());
    }
  }
  return pipeline::RunExperiment(experiment, stages, run_options, observer);
}

int ExitCodeOf(const std::vector<ExperimentRun>& runs, bool interrupted) {
  if (interrupted) return 130;
  int code = kExitOk;
  for (const auto& r : runs) {
    if (r.exit_code == kExitInternalError) return kExitInternalError;
    if (r.exit_code != kExitOk) code = kExitInputError;
  }
  return code;
}

// Runs `stages` on every experiment, `jobs` at a time, with progress lines on `out`. Sets
// `interrupted` when SIGINT or SIGTERM stopped a forked batch.
std::vector<ExperimentRun> RunBatch(const std::vector<fs::path>& experiments,
                                    const std::vector<pipeline::Stage>& stages,
                                    const pipeline::RunOptions& run_options, int jobs, std::ostream& out,
                                    bool* interrupted) {
  const int total = static_cast<int>(experiments.size());
  std::vector<ExperimentRun> runs(experiments.size());
  int finished = 0;
  const auto progress = [&](const std::string& experiment, const std::string& what) {
    out << fmt::format("[{}/{}] {}: {}\n", finished, total, experiment, what) << std::flush;
  };
  const auto not_run = [&](std::size_t i, int code, const std::string& why) {
    runs[i].experiment = experiments[i];
    runs[i].stages.clear();
    for (const auto& s : stages) runs[i].stages.push_back({s.name, StageAction::kNotReached, "", 0.0});
    runs[i].exit_code = code;
    runs[i].error = why;
  };
  const auto ended = [&](std::size_t i) {
    ++finished;
    progress(experiments[i].string(), runs[i].exit_code == 0
                                          ? fmt::format("finished in {:.1f} s", runs[i].seconds)
                                          : "FAILED: " + runs[i].error);
  };
  if (jobs <= 1) {
    for (std::size_t i = 0; i < experiments.size(); ++i) {
      const std::string name = experiments[i].string();
      runs[i] = RunHere(experiments[i], stages, run_options, [&](const StageRun& stage, bool started) {
        if (started || stage.action != StageAction::kDone) progress(name, Describe(stage, started));
      });
      ended(i);
    }
    return runs;
  }
  spdlog::info("run: {} experiments, {} at a time, each in a process of its own", total, jobs);
  std::vector<bool> reported(experiments.size(), false);
  pipeline::ForkedCallbacks callbacks;
  callbacks.run = [&](int task, const pipeline::SendLine& send) {
    // The child's terminal is its log: the parent shows the progress.
    LogOptions quiet;
    quiet.level = "off";
    SetupLogging(quiet);
    const fs::path& experiment = experiments[task];
    fs::path file;
    std::error_code ec;
    if (fs::is_directory(experiment, ec)) {
      try {
        file = NewLogFile(experiment);
        const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (fd >= 0) {
          ::dup2(fd, STDOUT_FILENO);
          ::dup2(fd, STDERR_FILENO);
          ::close(fd);
        }
      } catch (const std::exception&) {
        // RunHere reports a folder it cannot write to.
      }
    }
    const ExperimentRun run = RunHere(
        experiment, stages, run_options,
        [&](const StageRun& stage, bool started) {
          if (started || stage.action != StageAction::kDone) send("STAGE " + Describe(stage, started));
        },
        file);
    send("RESULT " + pipeline::ExperimentRunToJson(run));
    spdlog::default_logger()->flush();
    return run.exit_code;
  };
  callbacks.on_line = [&](int task, const std::string& line) {
    if (line.starts_with("STAGE ")) {
      progress(experiments[task].string(), line.substr(6));
    } else if (line.starts_with("RESULT ")) {
      runs[task] = pipeline::ExperimentRunFromJson(line.substr(7));
      runs[task].experiment = experiments[task];
      reported[task] = true;
    }
  };
  callbacks.on_exit = [&](int task, int code) {
    if (!reported[task]) {
      not_run(task, kExitInternalError,
              code > 128 ? fmt::format("killed by signal {} (see its df3d/log/)", code - 128)
                         : fmt::format("ended with code {} (see its df3d/log/)", code));
    }
    ended(task);
  };
  *interrupted = pipeline::RunForked(total, jobs, callbacks);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].stages.empty()) not_run(i, kExitInputError, "not started (interrupted)");
  }
  return runs;
}

// --calibrate-together FILE: the detections of every experiment calibrate one set of cameras
// (kept in FILE and reused while it exists), which every experiment then uses.
void CalibrateTogether(const std::vector<fs::path>& experiments, const std::vector<ExperimentRun>& detected,
                       const std::string& file, const GlobalOptions& global, std::ostream& out) {
  if (fs::exists(file)) {
    out << "using the calibration " << file << " (delete it to calibrate again)\n";
    return;
  }
  std::vector<std::string> points2d;
  for (std::size_t i = 0; i < experiments.size(); ++i) {
    if (detected[i].exit_code == 0)
      points2d.push_back((experiments[i] / "df3d/pose2d/points2d.csv").string());
  }
  if (points2d.empty()) ThrowInputError("--calibrate-together {}: no experiment has 2D detections", file);
  out << fmt::format("calibrating the cameras once from {} experiments into {}\n", points2d.size(), file);
  std::ostringstream text;
  CalibrateFiles(points2d, file, global, text);
  out << text.str();
}

int RunRun(const RunCommandOptions& options, const GlobalOptions& global, std::ostream& out) {
  const auto start = std::chrono::steady_clock::now();
  if (options.jobs < 1) ThrowInputError("--jobs {}: expected 1 or more", options.jobs);
  if (!options.calibration.empty() && !options.calibrate_together.empty())
    ThrowInputError("give --calibration or --calibrate-together, not both");
  const std::vector<fs::path> experiments = CollectExperiments(options);
  const int jobs = std::min<int>(options.jobs, static_cast<int>(experiments.size()));
  GlobalOptions stage_options = StageOptions(options, global, jobs);
  const pipeline::RunOptions run_options{options.from, options.to, options.force};
  pipeline::CheckRunOptions(MakeStages(stage_options), run_options);

  bool interrupted = false;
  std::vector<ExperimentRun> runs;
  if (options.calibrate_together.empty()) {
    runs = RunBatch(experiments, MakeStages(stage_options), run_options, jobs, out, &interrupted);
  } else {
    // pose2d everywhere, one calibration, then the rest with it (each phase as far as
    // --from/--to reach).
    const bool detect = run_options.from.empty() || run_options.from == "pose2d";
    pipeline::RunOptions first = run_options;
    first.to = "pose2d";
    std::vector<ExperimentRun> detected(experiments.size());
    if (detect) detected = RunBatch(experiments, MakeStages(stage_options), first, jobs, out, &interrupted);
    if (!interrupted && run_options.to != "pose2d") {
      const std::string file = fs::absolute(options.calibrate_together).lexically_normal().string();
      CalibrateTogether(experiments, detected, file, stage_options, out);
      stage_options.assignments.push_back("calibrate.file=" + file);
      pipeline::RunOptions rest = run_options;
      if (detect) rest.from = "calibrate";
      runs = RunBatch(experiments, MakeStages(stage_options), rest, jobs, out, &interrupted);
    } else {
      runs = detected;
    }
    for (std::size_t i = 0; i < runs.size() && i < detected.size(); ++i) {
      if (!runs[i].stages.empty() && !detected[i].stages.empty())
        runs[i].stages.front() = detected[i].stages.front();
      if (detected[i].exit_code != 0) runs[i] = detected[i];
    }
  }

  std::vector<pipeline::ExperimentFigures> figures;
  double stage_seconds = 0;
  for (const auto& r : runs) {
    figures.push_back(pipeline::ReadExperimentFigures(r.experiment));
    for (const auto& s : r.stages) stage_seconds += s.seconds;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int total = static_cast<int>(experiments.size());
  out << "\n" << pipeline::FormatRunSummary(runs, figures);
  out << fmt::format("{} experiment{} in {:.1f} s ({:.1f} s in stages{})\n", total, total == 1 ? "" : "s",
                     wall, stage_seconds, jobs > 1 ? fmt::format(", {} at a time", jobs) : "");
  if (interrupted) out << "interrupted: run the same command again to go on where it stopped\n";
  return ExitCodeOf(runs, interrupted);
}

}  // namespace

Command AddRunCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto options = std::make_shared<RunCommandOptions>();
  CLI::App* command =
      app.add_subcommand("run",
                         "Run every stage that is not done (pose2d, calibrate, correct, angles, report) on "
                         "one experiment or many; "
                         "resumable, one log per experiment in df3d/log/, a summary table at the end");
  command->add_option("folders", options->folders, "Experiment folders (with -r: folders to search)");
  command->add_flag("-r,--recursive", options->recursive,
                    "Run every experiment (a folder with images/) below the folders");
  command->add_option("--from-file", options->from_file,
                      "File listing experiment folders, one per line (relative to the file's folder)");
  command->add_option("--from", options->from,
                      "First stage to run (pose2d, calibrate, correct, angles, report)");
  command->add_option("--to", options->to, "Last stage to run");
  command->add_flag("--force", options->force, "Run the stages from..to even when they are done");
  command->add_option("--jobs,-j", options->jobs,
                      "Experiments at once, each in a process of its own (default 1)");
  command->add_option(
      "--calibration", options->calibration,
      "Use this calibration.toml for every experiment instead of calibrating each (calibrate.file)");
  command->add_option(
      "--calibrate-together", options->calibrate_together,
      "Calibrate once from the detections of all the experiments (one rig and day) into this file, "
      "then use it for each; an existing file is reused");
  AddRigOption(command, &options->rig);
  command->add_option("--threads", options->threads,
                      "Threads per experiment (default: every core, divided among the jobs)");
  return {command, [options, &global, &out] { return RunRun(*options, global, out); }};
}

}  // namespace df3d::cli
