// df3d run as users run it: every stage, then nothing; one calibration for many experiments;
// bad input that stops one experiment and names it; parallel jobs; a second run refused while
// one works; and runs killed at random moments that, resumed, give the very same results.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "df3d/io/manifest.h"
#include "df3d/pipeline/lock.h"
#include "run_df3d.h"
#include "testing.h"

extern char** environ;

namespace df3d {
namespace {

namespace fs = std::filesystem;
using testing::Contains;
using testing::RunDf3d;

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A synthetic experiment with heatmap candidates (pose2d done by the synthetic fly), without
// images unless asked for: rendering is what a sanitizer build pays most for.
fs::path MakeExperiment(const fs::path& dir, int seed, int frames = 20, bool images = false) {
  std::vector<std::string> args = {
      "-q",           "synth",      "--out",  dir.string(),        "--frames", std::to_string(frames),
      "--detections", "candidates", "--seed", std::to_string(seed)};
  if (!images) args.push_back("--no-images");
  const auto made = RunDf3d(args);
  EXPECT_EQ(made.code, 0) << made.err;
  return dir;
}

nlohmann::json WithoutTimings(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [key, value] : j.items()) value = WithoutTimings(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = WithoutTimings(value);
  }
  return j;
}

// The results of a run: every file under df3d/ but the run's own bookkeeping (manifest
// timestamps, logs, the lock) and the page, which says when it was made; JSON reports without
// their timings.
std::map<std::string, std::string> Results(const fs::path& experiment) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(experiment / "df3d")) {
    if (!entry.is_regular_file()) continue;
    const std::string relative = fs::relative(entry.path(), experiment / "df3d").string();
    if (relative == "manifest.json" || relative == "run.lock" || relative.starts_with("log/") ||
        relative == "report/index.html") {
      continue;
    }
    files[relative] = Read(entry.path());
    // Reports say how long their stage took: the one thing that may differ.
    if (entry.path().extension() == ".json")
      files[relative] = WithoutTimings(nlohmann::json::parse(files[relative])).dump();
  }
  return files;
}

const std::vector<std::string> kQuiet = {"-q", "--set", "report.videos=false"};

testing::Df3dResult DfRun(std::vector<std::string> args) {
  args.insert(args.begin(), kQuiet.begin(), kQuiet.end());
  args.insert(args.begin() + static_cast<std::ptrdiff_t>(kQuiet.size()), "run");
  return RunDf3d(args);
}

TEST(RunCli, RunsEveryStageThenNothing) {
  testing::TempDir dir;
  const fs::path e = MakeExperiment(dir / "fly1", 2);
  const auto first = DfRun({e.string()});
  ASSERT_EQ(first.code, 0) << first.err << first.out;
  EXPECT_TRUE(Contains(first.out, "calibrate (not done)")) << first.out;
  EXPECT_TRUE(Contains(first.out, "report done in")) << first.out;
  for (const char* file : {"calibration/calibration.toml", "pose3d/points3d.csv", "angles/angles.csv",
                           "report/index.html", "report/summary.json", "config.toml"}) {
    EXPECT_TRUE(fs::exists(e / "df3d" / file)) << file;
  }
  ASSERT_EQ(std::distance(fs::directory_iterator(e / "df3d/log"), fs::directory_iterator()), 1);
  const std::string log = Read(fs::directory_iterator(e / "df3d/log")->path());
  EXPECT_TRUE(Contains(log, "calibrate: wrote")) << log;
  // The summary row: pose2d came with the synthetic detections (kept), the other four stages ran,
  // on the trial's 20 frames.
  std::istringstream lines(first.out);
  std::string line, row;
  while (std::getline(lines, line)) {
    if (line.rfind(e.string(), 0) == 0) row = line.substr(e.string().size());
  }
  std::istringstream cells(row);
  const std::vector<std::string> cell{std::istream_iterator<std::string>(cells), {}};
  ASSERT_GE(cell.size(), 7u) << first.out;
  EXPECT_EQ(cell[0], "done") << first.out;
  for (int stage = 1; stage <= 4; ++stage) EXPECT_EQ(cell[stage].back(), 's') << first.out;
  EXPECT_EQ(cell[6], "20") << first.out;
  EXPECT_TRUE(Contains(first.out, "1 experiment in")) << first.out;
  const auto results = Results(e);
  const std::string manifest = Read(e / "df3d/manifest.json");

  const auto second = DfRun({e.string()});
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_FALSE(Contains(second.out, "not done")) << second.out;
  EXPECT_EQ(Read(e / "df3d/manifest.json"), manifest) << "nothing ran again";
  EXPECT_EQ(Results(e), results);

  // Another setting of one stage redoes it, and what depends on its output.
  const auto changed =
      RunDf3d({"-q", "--set", "report.videos=false", "--set", "angles.beta=5", "run", e.string()});
  ASSERT_EQ(changed.code, 0) << changed.err;
  EXPECT_TRUE(Contains(changed.out, "angles (settings changed)")) << changed.out;
  EXPECT_TRUE(Contains(changed.out, "report (df3d/angles/angles.csv changed)")) << changed.out;
  EXPECT_FALSE(Contains(changed.out, "calibrate (")) << changed.out;
}

TEST(RunCli, OneCalibrationForEveryExperiment) {
  testing::TempDir dir;
  const fs::path a = MakeExperiment(dir / "day/fly1", 3), b = MakeExperiment(dir / "day/fly2", 4);
  const fs::path calibration = a / "truth/calibration.toml";
  const auto run = DfRun({a.string(), b.string(), "--calibration", calibration.string()});
  ASSERT_EQ(run.code, 0) << run.err << run.out;
  for (const fs::path& e : {a, b}) {
    EXPECT_EQ(Read(e / "df3d/calibration/calibration.toml"), Read(calibration)) << e;
    const auto report = nlohmann::json::parse(Read(e / "df3d/calibration/report.json"));
    EXPECT_EQ(report.at("source"), "calibrate.file");
  }
  EXPECT_TRUE(Contains(run.out, "2 experiments in")) << run.out;
  // Given again, it stays done; without it each experiment is calibrated from its own fly.
  const auto again = DfRun({a.string(), "--calibration", calibration.string(), "--to", "calibrate"});
  EXPECT_FALSE(Contains(again.out, "calibrate (")) << again.out;
  const auto own = DfRun({a.string(), "--to", "calibrate"});
  EXPECT_TRUE(Contains(own.out, "calibrate (settings changed)")) << own.out;
  EXPECT_NE(Read(a / "df3d/calibration/calibration.toml"), Read(calibration));
}

TEST(RunCli, CalibratesOnceFromEveryExperimentTogether) {
  testing::TempDir dir;
  // Two recordings of one rig (the synthetic rig's mount errors come from the seed).
  const fs::path a = MakeExperiment(dir / "day/fly1", 12), b = MakeExperiment(dir / "day/fly2", 12);
  const fs::path together = dir / "day/cameras.toml";
  const auto run = DfRun({a.string(), b.string(), "--calibrate-together", together.string()});
  ASSERT_EQ(run.code, 0) << run.err << run.out;
  EXPECT_TRUE(Contains(run.out, "calibrating the cameras once from 2 experiments")) << run.out;
  ASSERT_TRUE(fs::exists(together));
  EXPECT_TRUE(fs::exists(dir / "day/cameras.report.json"));
  const auto report = nlohmann::json::parse(Read(dir / "day/cameras.report.json"));
  EXPECT_LT(report.at("reprojection").at("trusted_after").at("mean_px").get<double>(), 3.0);
  for (const fs::path& e : {a, b}) {
    EXPECT_EQ(Read(e / "df3d/calibration/calibration.toml"), Read(together)) << e;
    EXPECT_TRUE(fs::exists(e / "df3d/report/summary.json")) << e;
  }
  const auto again = DfRun({a.string(), b.string(), "--calibrate-together", together.string()});
  EXPECT_TRUE(Contains(again.out, "using the calibration")) << again.out;
  EXPECT_FALSE(Contains(again.out, "calibrate (")) << again.out;
  // --from past pose2d skips the detection phase; --to pose2d stops before the calibration.
  const auto later = DfRun(
      {a.string(), b.string(), "--calibrate-together", together.string(), "--from", "correct", "--force"});
  EXPECT_EQ(later.code, 0) << later.out;
  EXPECT_TRUE(Contains(later.out, "correct (--force)")) << later.out;
  EXPECT_FALSE(Contains(later.out, "pose2d (")) << later.out;
  const auto detect_only =
      DfRun({a.string(), "--calibrate-together", (dir / "none.toml").string(), "--to", "pose2d"});
  EXPECT_EQ(detect_only.code, 0) << detect_only.out;
  EXPECT_FALSE(fs::exists(dir / "none.toml"));
  EXPECT_EQ(
      DfRun({a.string(), "--calibrate-together", together.string(), "--calibration", together.string()}).code,
      2);
}

TEST(RunCli, ExportsForOtherToolsAndImportsTheirDetections) {
  testing::TempDir dir;
  const fs::path e = MakeExperiment(dir / "fly", 13);
  ASSERT_EQ(DfRun({e.string()}).code, 0);
  const auto anipose = RunDf3d({"-q", "export", "--format", "anipose", e.string()});
  ASSERT_EQ(anipose.code, 0) << anipose.err;
  EXPECT_TRUE(fs::exists(e / "df3d/export/anipose/pose-3d/fly.csv"));
  EXPECT_TRUE(fs::exists(e / "df3d/export/anipose/angles/fly.csv"));
  const auto pickle =
      RunDf3d({"-q", "export", "--format", "deepfly3d", e.string(), "--out", (dir / "r.pkl").string()});
  ASSERT_EQ(pickle.code, 0) << pickle.err;
  const std::string check =
      "/usr/bin/python3 -c \"import pickle,sys; d=pickle.load(open(sys.argv[1],'rb')); "
      "assert d['points3d'].shape==(20,38,3) and d['points2d'].shape==(7,20,38,2) and "
      "d[6]['R'].shape==(3,3)\" " +
      (dir / "r.pkl").string();
  EXPECT_EQ(std::system(check.c_str()), 0) << "DeepFly3D's layout";
  const auto nwb = RunDf3d({"-q", "export", "--format", "nwb", e.string()});
  ASSERT_EQ(nwb.code, 0) << nwb.err;
  EXPECT_TRUE(Contains(nwb.out, "fly.nwb")) << nwb.out;
  EXPECT_TRUE(fs::exists(e / "df3d/export/nwb/fly.nwb"));
  fs::create_directories(dir / "unrun");
  const auto unrun = RunDf3d({"-q", "export", "--format", "nwb", (dir / "unrun").string()});
  EXPECT_EQ(unrun.code, 2);
  EXPECT_TRUE(Contains(unrun.err, "points3d.csv: no such file")) << unrun.err;
  EXPECT_FALSE(fs::exists(dir / "unrun/df3d/export/nwb/unrun.nwb"));

  // DeepLabCut's files of this experiment, imported into another: df3d takes it from there.
  ASSERT_EQ(RunDf3d({"-q", "export", "--format", "dlc", e.string(), "--out", (dir / "dlc").string()}).code,
            0);
  std::vector<std::string> args = {"-q", "import", "--format", "dlc", (dir / "other").string()};
  for (int c = 0; c < 7; ++c)
    args.push_back((dir / "dlc" / ("camera_" + std::to_string(c) + "DLC_df3d.csv")).string());
  fs::create_directories(dir / "other");
  const auto imported = RunDf3d(args);
  ASSERT_EQ(imported.code, 0) << imported.err;
  const auto run = DfRun({(dir / "other").string()});
  ASSERT_EQ(run.code, 0) << run.out;
  EXPECT_FALSE(Contains(run.out, "pose2d (")) << "the imported detections are kept";
  EXPECT_TRUE(fs::exists(dir / "other/df3d/pose3d/points3d.csv"));

  fs::copy_file(dir / "dlc/camera_0DLC_df3d.csv", dir / "side.csv");
  const auto unnamed =
      RunDf3d({"-q", "import", "--format", "dlc", (dir / "third").string(), (dir / "side.csv").string()});
  EXPECT_EQ(unnamed.code, 2);
  fs::create_directories(dir / "third");
  const auto again =
      RunDf3d({"-q", "import", "--format", "dlc", (dir / "third").string(), (dir / "side.csv").string()});
  EXPECT_TRUE(Contains(again.err, "side.csv: no camera number in the file name (give --cameras"))
      << again.err;
  EXPECT_FALSE(fs::exists(dir / "third/df3d/pose2d"));
}

TEST(RunCli, BadInputStopsThatExperimentOnlyAndIsNamed) {
  testing::TempDir dir;
  const fs::path good = MakeExperiment(dir / "good", 5);
  const fs::path bad = dir / "bad";
  fs::create_directories(bad / "images");
  const auto run = DfRun({bad.string(), good.string(), (dir / "missing").string()});
  EXPECT_EQ(run.code, 2);
  EXPECT_TRUE(Contains(run.out, (dir / "missing").string() + ": no such experiment folder")) << run.out;
  EXPECT_TRUE(Contains(run.out, "FAILED")) << run.out;
  EXPECT_TRUE(fs::exists(good / "df3d/report/summary.json")) << "the good experiment still ran";
  EXPECT_FALSE(fs::exists(bad / "df3d/calibration")) << run.out;

  EXPECT_EQ(DfRun({good.string(), "--from", "nope"}).code, 2);
  EXPECT_TRUE(Contains(DfRun({good.string(), "--from", "nope"}).err, "--from nope: no such stage"));
  EXPECT_EQ(DfRun({good.string(), "--jobs", "0"}).code, 2);
  EXPECT_TRUE(Contains(DfRun({}).err, "no experiment folders"));
  EXPECT_TRUE(Contains(DfRun({good.string(), "--calibration", "none.toml"}).err,
                       "--calibration none.toml: no such file"));

  // A calibration that does not cover the rig.
  testing::WriteFile(dir / "two_cameras.toml", "[cam_0]\nname = \"0\"\nsize = [960, 480]\n");
  const auto partial = DfRun({good.string(), "--calibration", (dir / "two_cameras.toml").string(), "--from",
                              "calibrate", "--force"});
  EXPECT_EQ(partial.code, 2) << partial.out;
}

TEST(RunCli, ASecondRunOnTheSameExperimentIsRefused) {
  testing::TempDir dir;
  const fs::path e = MakeExperiment(dir / "fly", 6);
  const pipeline::ExperimentLock held(e);
  const auto refused = DfRun({e.string()});
  EXPECT_EQ(refused.code, 2);
  EXPECT_TRUE(Contains(refused.out, "another df3d run is working on this experiment (pid ")) << refused.out;
  EXPECT_FALSE(fs::exists(e / "df3d/calibration")) << refused.out;
  // A single stage is refused as well, and writes nothing.
  const auto stage = RunDf3d({"-q", "calibrate", e.string()});
  EXPECT_EQ(stage.code, 2);
  EXPECT_TRUE(Contains(stage.err, "another df3d run is working on this experiment (pid ")) << stage.err;
  EXPECT_FALSE(fs::exists(e / "df3d/calibration")) << stage.err;
}

// The df3d executable in a process of its own; returns its pid.
pid_t Spawn(const std::vector<std::string>& args) {
  std::vector<std::string> all = {DF3D_EXECUTABLE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, DF3D_EXECUTABLE, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int Wait(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

TEST(RunCli, KilledAtRandomMomentsThenResumedGivesTheSameResults) {
  testing::TempDir dir;
  const fs::path reference = MakeExperiment(dir / "reference", 7, 16, /*images=*/true);
  fs::copy(reference, dir / "interrupted", fs::copy_options::recursive);
  const fs::path interrupted = dir / "interrupted";
  const std::vector<std::string> args = {"-q", "run"};

  const auto start = std::chrono::steady_clock::now();
  std::vector<std::string> run_reference = args;
  run_reference.push_back(reference.string());
  ASSERT_EQ(Wait(Spawn(run_reference)), 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::vector<std::string> run_interrupted = args;
  run_interrupted.push_back(interrupted.string());
  std::mt19937 random(11);
  std::uniform_real_distribution<double> moment(0.0, seconds);
  const int signals[] = {SIGKILL, SIGTERM, SIGINT};
  int killed = 0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    const pid_t pid = Spawn(run_interrupted);
    std::this_thread::sleep_for(std::chrono::duration<double>(moment(random)));
    ::kill(pid, signals[attempt % 3]);
    killed += Wait(pid) != 0;
  }
  EXPECT_GT(killed, 0) << "no run was cut short: the test proves nothing";
  ASSERT_EQ(Wait(Spawn(run_interrupted)), 0);
  const auto expected = Results(reference), got = Results(interrupted);
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [file, contents] : expected) {
    ASSERT_TRUE(got.contains(file)) << file;
    EXPECT_TRUE(got.at(file) == contents) << file << " differs after interrupted runs";
  }
  for (const auto& entry : fs::recursive_directory_iterator(interrupted / "df3d")) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST(RunCli, JobsRunExperimentsInProcessesOfTheirOwn) {
  testing::TempDir dir;
  const fs::path a = MakeExperiment(dir / "batch/a", 8), b = MakeExperiment(dir / "batch/b", 9);
  fs::copy(a, dir / "alone", fs::copy_options::recursive);
  testing::WriteFile(dir / "list.txt", "batch/a\nbatch/b\n");
  const pid_t pid = Spawn({"-q", "--set", "report.videos=false", "run", "--from-file",
                           (dir / "list.txt").string(), "--jobs", "2"});
  ASSERT_EQ(Wait(pid), 0);
  ASSERT_EQ(DfRun({(dir / "alone").string()}).code, 0);
  // The same results in a child process; only the thread counts in config.toml differ.
  auto in_child = Results(a), alone = Results(dir / "alone");
  EXPECT_TRUE(Contains(in_child.at("config.toml"), "--set correct.threads=")) << "2 jobs share the cores";
  in_child.erase("config.toml");
  alone.erase("config.toml");
  for (const auto& [file, contents] : alone) EXPECT_TRUE(in_child.at(file) == contents) << file;
  EXPECT_TRUE(fs::exists(b / "df3d/report/summary.json"));
  for (const fs::path& e : {a, b}) {
    ASSERT_TRUE(fs::is_directory(e / "df3d/log")) << e;
    const std::string log = Read(fs::directory_iterator(e / "df3d/log")->path());
    EXPECT_TRUE(Contains(log, "correct: wrote")) << log;
  }
}

}  // namespace
}  // namespace df3d
