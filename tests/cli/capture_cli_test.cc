// df3d capture on the command line, with Aravis' in-process fake cameras.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "run_df3d.h"
#include "testing.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
using testing::Contains;
using testing::RunDf3d;

TEST(CaptureCli, RecordsTheProtocolsTrialsIntoTheirOwnFolders) {
  testing::TempDir dir;
  testing::WriteFile(dir / "protocol.toml",
                     "[protocol]\nbaseline_s = 0.1\nstimulation_s = 0.2\nafter_s = 0.1\ntrials = 2\n"
                     "trial_interval_s = 0.6\n");
  const auto r =
      RunDf3d({"-q", "--set", "capture.min_free_mb=0", "capture", "--fake", "2", "--trigger", "free",
               "--protocol", (dir / "protocol.toml").string(), "--out", (dir / "session").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* trial : {"trial_001", "trial_002"}) {
    std::ifstream in(dir / "session" / trial / "capture.json");
    const nlohmann::json json = nlohmann::json::parse(in);
    EXPECT_EQ(json["frames_expected"], 40);
    EXPECT_EQ(json["trial"]["stimulation_frames"], nlohmann::json({10, 30}));
    EXPECT_EQ(json["cameras"].size(), 2u);
    EXPECT_EQ(json["cameras"][1]["frames"], 40);
  }
  EXPECT_TRUE(fs::exists(dir / "session" / "trial_002" / "images" / "camera_1.avi"));
}

TEST(CaptureCli, CtrlCEndsTheTrialAndKeepsWhatWasRecorded) {
  testing::TempDir dir;
  const fs::path trial = dir / "trial";
  // Ctrl-C once the recording runs (its videos exist: the signal handler is in place by then).
  std::thread ctrl_c([&] {
    for (int i = 0; i < 600 && !fs::exists(trial / "images" / "camera_1.avi"); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    // Only while it records: after, SIGINT would end the test program itself.
    if (!fs::exists(trial / "images" / "camera_1.avi")) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    std::raise(SIGINT);
  });
  const auto r = RunDf3d({"-q", "--set", "capture.min_free_mb=0", "capture", "--fake", "2", "--trigger",
                          "free", "--duration", "20", "--out", trial.string()});
  ctrl_c.join();
  EXPECT_EQ(r.code, 130) << r.err;
  std::ifstream in(trial / "capture.json");
  const nlohmann::json json = nlohmann::json::parse(in);
  EXPECT_EQ(json["complete"], false);
  EXPECT_NE(json["error"].get<std::string>().find("interrupted"), std::string::npos);
  const int frames = json["cameras"][0]["frames"];
  EXPECT_GT(frames, 0);
  EXPECT_LT(frames, 2000);
  EXPECT_EQ(json["cameras"][0]["dropped"], 2000 - frames);
}

TEST(CaptureCli, ListsTheFakeCamera) {
  const auto r = RunDf3d({"capture", "--list", "--fake", "1"});
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "Fake")) << r.out;
}

TEST(CaptureCli, BadInputIsExitCodeTwoWithTheReason) {
  testing::TempDir dir;
  auto r = RunDf3d({"-q", "capture", "--fake", "1", "--trigger", "sometimes", "--duration", "1", "--out",
                    (dir / "a").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "--trigger sometimes: expected arduino, software or free")) << r.err;
  r = RunDf3d({"-q", "capture", "--trigger", "arduino", "--port", (dir / "no-such-port").string(),
               "--duration", "1", "--out", (dir / "b").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "no-such-port: cannot open the Arduino's serial port")) << r.err;
  testing::WriteFile(dir / "bad.toml", "[protocol]\nbaseline_s = -1\n");
  r = RunDf3d({"-q", "capture", "--fake", "1", "--trigger", "free", "--protocol", (dir / "bad.toml").string(),
               "--out", (dir / "c").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "protocol.baseline_s: expected a number of at least 0")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c"));
  r = RunDf3d({"-q", "capture", "--fake", "1", "--duration", "1", "--protocol", "optogenetics.toml", "--out",
               (dir / "d").string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Contains(r.err, "--duration and --protocol: give one")) << r.err;
}

}  // namespace
}  // namespace df3d
