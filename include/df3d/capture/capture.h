// Recording trials with the rig's cameras (`df3d capture`): every camera opened by serial number
// through Aravis, set up alike, triggered together (an Arduino's pulses, software triggers, or
// free-running), each frame written by the FrameWriter, and capture.json describing the result.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "df3d/capture/arduino.h"
#include "df3d/capture/frame_writer.h"
#include "df3d/geometry/rig.h"

namespace df3d::capture {

// A camera Aravis can see.
struct DeviceInfo {
  std::string id;  // Aravis' device id, what opens it
  std::string vendor;
  std::string model;
  std::string serial;
  std::string protocol;  // GigEVision, USB3Vision, Fake
  std::string address;
};
// Every connected camera (and Aravis' in-process fake camera if `include_fake`).
std::vector<DeviceInfo> ListCameras(bool include_fake);

// The optogenetic protocol of the paper: each trial a baseline, the LED on, then off again.
struct Protocol {
  double baseline_s = 2.0;
  double stimulation_s = 5.0;
  double after_s = 2.0;
  int trials = 5;
  double trial_interval_s = 60.0;  // from the start of one trial to the start of the next
  double duration_s() const { return baseline_s + stimulation_s + after_s; }
};
// configs/optogenetics.toml's layout; throws InputError naming the file and key.
Protocol ReadProtocol(const std::filesystem::path& path);

struct CaptureOptions {
  // arduino: hardware pulses from tools/arduino on `arduino.port` to each camera's
  // `trigger_line`; software: df3d triggers every camera (slow cameras: tests, checks); free:
  // free-running cameras (not synchronised).
  std::string trigger = "arduino";
  std::string trigger_line = "Line1";  // the cameras' input the Arduino's pulses reach
  ArduinoOptions arduino;
  // > 0: Aravis' in-process fake cameras for the rig's first `fake` cameras, not real ones.
  int fake = 0;
  // Camera settings: region offset (the size is the rig's), exposure, gain.
  int offset_x = 0;
  int offset_y = 0;
  double exposure_us = 2000.0;
  double gain_db = 0.0;  // negative: leave the cameras' gain as it is
  int buffers = 50;      // driver buffers per camera
  // A camera that delivers no frame for this long has failed (the first frame may take 2 s more).
  double frame_timeout_s = 1.0;
  FrameWriterOptions writer;
  // Nonzero when the recording is to stop early (InterruptScope::Received()); it is then marked
  // incomplete.
  const std::atomic<int>* interrupt = nullptr;
};

// What to record in one trial.
struct TrialPlan {
  std::int64_t frames = 900;
  // Frames [led_on, led_off) are under stimulation (led_on == led_off: none).
  std::int64_t led_on = 0;
  std::int64_t led_off = 0;
  int trial = 1;  // 1-based, for capture.json
  int trials = 1;
};

struct CameraRecord {
  int id = 0;
  std::string serial;
  std::string model;
  std::int64_t frames = 0;
  std::int64_t dropped = 0;
  std::vector<std::int64_t> dropped_indices;
  std::uint64_t bytes = 0;
};

struct TrialResult {
  std::filesystem::path experiment;
  bool complete = false;
  std::optional<std::string> error;
  std::int64_t expected_frames = 0;
  double seconds = 0.0;
  double megabytes_per_s = 0.0;
  int peak_queue_frames = 0;
  std::vector<CameraRecord> cameras;
};

// Records one trial into `experiment` (images/ and capture.json, which are written even when the
// trial fails, so that what was recorded stays usable). `rig_file` is written into capture.json.
// Throws InputError before recording for a rig camera without a serial, a camera not found,
// an `experiment` that already holds a recording, or a setting a camera refuses; failures while
// recording end in the result's `error`.
TrialResult RecordTrial(const std::filesystem::path& experiment, const Rig& rig, const std::string& rig_file,
                        const TrialPlan& plan, const CaptureOptions& options, Arduino* arduino);

}  // namespace df3d::capture
