// Recording with Aravis' in-process fake cameras (free-running at the rig's rate).
#include "df3d/capture/capture.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "arduino_emulator.h"
#include "df3d/io/config_files.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d::capture {
namespace {

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

CaptureOptions FakeOptions(int cameras, const std::string& trigger) {
  CaptureOptions options;
  options.fake = cameras;
  options.trigger = trigger;
  options.writer.min_free_mb = 0;
  return options;
}

TEST(Capture, FakeCamerasRecordEveryFrameIntoVideosAndCaptureJson) {
  df3d::testing::TempDir dir;
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  TrialPlan plan;
  plan.frames = 60;
  const TrialResult result =
      RecordTrial(dir / "trial", rig, "rig_deepfly3d.toml", plan, FakeOptions(3, "free"), nullptr);
  EXPECT_FALSE(result.error) << *result.error;
  EXPECT_TRUE(result.complete);
  ASSERT_EQ(result.cameras.size(), 3u);
  const nlohmann::json json = ReadJson(dir / "trial" / "capture.json");
  EXPECT_EQ(json["complete"], true);
  EXPECT_EQ(json["frames_expected"], 60);
  EXPECT_EQ(json["synchronised"], false);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(json["cameras"][c]["id"], c);
    EXPECT_EQ(json["cameras"][c]["frames"], 60);
    EXPECT_EQ(json["cameras"][c]["dropped"], 0);
    EXPECT_EQ(json["cameras"][c]["file"], "images/camera_" + std::to_string(c) + ".avi");
    cv::VideoCapture video((dir / "trial" / "images" / ("camera_" + std::to_string(c) + ".avi")).string());
    ASSERT_TRUE(video.isOpened());
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), 60);
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_WIDTH), 960);
    EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_HEIGHT), 480);
  }
  std::ifstream frames(dir / "trial" / "capture_frames.csv");
  std::string line;
  int rows = 0;
  while (std::getline(frames, line)) ++rows;
  EXPECT_EQ(rows, 1 + 3 * 60);
}

TEST(Capture, TheArduinoTimesTheTrialAndItsStimulation) {
  emulation::ArduinoEmulator emulator;
  ArduinoOptions arduino_options;
  arduino_options.port = emulator.port();
  Arduino arduino(arduino_options);
  df3d::testing::TempDir dir;
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  TrialPlan plan;
  plan.frames = 120;
  plan.led_on = 20;
  plan.led_off = 70;
  // The in-process fake ignores the line trigger and runs at the rig's rate; the host side,
  // START to DONE, runs as with the board.
  const TrialResult result =
      RecordTrial(dir / "trial", rig, "rig_deepfly3d.toml", plan, FakeOptions(2, "arduino"), &arduino);
  EXPECT_FALSE(result.error) << *result.error;
  EXPECT_EQ(emulator.start_line(), "START 100 120 20 70");
  const nlohmann::json json = ReadJson(dir / "trial" / "capture.json");
  EXPECT_EQ(json["arduino"]["pulses"], 120);
  EXPECT_EQ(json["trial"]["stimulation_frames"], nlohmann::json({20, 70}));
  EXPECT_EQ(json["settings"]["trigger_source"], "free");  // fake cameras run free
  EXPECT_EQ(json["cameras"][1]["frames"], 120);
}

TEST(Capture, AnArduinoThatFallsSilentEndsTheTrialKeepingItsFrames) {
  emulation::EmulatorOptions emulator_options;
  emulator_options.silent_after = 30;
  emulation::ArduinoEmulator emulator(emulator_options);
  ArduinoOptions arduino_options;
  arduino_options.port = emulator.port();
  arduino_options.silence_timeout_s = 1.2;
  Arduino arduino(arduino_options);
  df3d::testing::TempDir dir;
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  TrialPlan plan;
  plan.frames = 1000;
  const TrialResult result =
      RecordTrial(dir / "trial", rig, "rig_deepfly3d.toml", plan, FakeOptions(2, "arduino"), &arduino);
  ASSERT_TRUE(result.error);
  EXPECT_NE(result.error->find("the Arduino stopped answering"), std::string::npos) << *result.error;
  EXPECT_FALSE(result.complete);
  const nlohmann::json json = ReadJson(dir / "trial" / "capture.json");
  EXPECT_EQ(json["complete"], false);
  const std::int64_t frames = json["cameras"][0]["frames"];
  EXPECT_GT(frames, 50);
  EXPECT_EQ(json["cameras"][0]["dropped"], 1000 - frames);
  cv::VideoCapture video((dir / "trial" / "images" / "camera_0.avi").string());
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), frames);
}

TEST(Capture, AnExistingRecordingIsNeverOverwritten) {
  df3d::testing::TempDir dir;
  df3d::testing::WriteFile(dir / "trial" / "capture.json", "{}\n");
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  try {
    RecordTrial(dir / "trial", rig, "rig_deepfly3d.toml", {}, FakeOptions(1, "free"), nullptr);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a recording"), std::string::npos) << e.what();
  }
  std::ifstream in(dir / "trial" / "capture.json");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "{}\n");
}

TEST(Capture, ARigCameraWithoutASerialIsAnErrorNamingTheFileAndCamera) {
  df3d::testing::TempDir dir;
  const Rig rig = LoadRigSetup("rig_deepfly3d.toml").rig;
  CaptureOptions options;
  options.trigger = "software";
  try {
    RecordTrial(dir / "trial", rig, "rig_deepfly3d.toml", {}, options, nullptr);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rig_deepfly3d.toml: camera 0 has no serial number"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "trial" / "capture.json"));
}

}  // namespace
}  // namespace df3d::capture
