// df3d capture: record trials with the rig's cameras, triggered by the Arduino.
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <thread>

#include "commands.h"
#include "df3d/capture/capture.h"
#include "df3d/io/config_files.h"
#include "df3d/util/error.h"
#include "df3d/util/interrupt.h"

namespace df3d::cli {
namespace {

namespace fs = std::filesystem;

// Exit code after Ctrl-C, as a shell reports a process ended by SIGINT.
constexpr int kExitInterrupted = 130;

bool Interrupted() { return InterruptScope::Received().load() != 0; }

struct CaptureCommandOptions {
  std::string out;
  std::string trigger;
  std::string protocol;
  std::string port;
  std::string rig;
  double duration_s = 0.0;
  int fake = 0;
  bool images = false;
  bool list = false;
};

capture::CaptureOptions MakeCaptureOptions(const Config& config, const CaptureCommandOptions& o) {
  capture::CaptureOptions c;
  c.trigger = o.trigger.empty() ? config.String("capture.trigger") : o.trigger;
  c.trigger_line = config.String("capture.trigger_line");
  c.arduino.port = o.port.empty() ? config.String("capture.port") : o.port;
  c.arduino.baud = static_cast<int>(config.Int("capture.baud"));
  c.fake = o.fake;
  c.exposure_us = config.Double("capture.exposure_us");
  c.gain_db = config.Double("capture.gain_db");
  c.offset_x = static_cast<int>(config.Int("capture.offset_x"));
  c.offset_y = static_cast<int>(config.Int("capture.offset_y"));
  c.buffers = static_cast<int>(config.Int("capture.buffers"));
  c.frame_timeout_s = config.Double("capture.frame_timeout_s");
  c.writer.format = o.images ? "images" : config.String("capture.format");
  c.writer.jpeg_quality = static_cast<int>(config.Int("capture.jpeg_quality"));
  c.writer.queue_frames = static_cast<int>(config.Int("capture.queue_frames"));
  c.writer.threads = static_cast<int>(config.Int("capture.writer_threads"));
  c.writer.min_free_mb = config.Double("capture.min_free_mb");
  c.interrupt = &InterruptScope::Received();
  return c;
}

int ListDevices(std::ostream& out, bool fake) {
  const std::vector<capture::DeviceInfo> devices = capture::ListCameras(fake);
  if (devices.empty()) out << "no cameras found\n";
  for (const auto& d : devices) {
    out << fmt::format("{:<12} serial {:<14} {} {} ({})\n", d.protocol, d.serial, d.vendor, d.model, d.id);
  }
  return kExitOk;
}

int RunCapture(const CaptureCommandOptions& o, const GlobalOptions& global, std::ostream& out) {
  Config config = MakeConfig(global);
  if (o.list) return ListDevices(out, o.fake > 0);
  if (o.out.empty()) ThrowInputError("df3d capture: --out DIR is required");
  if (o.duration_s < 0) ThrowInputError("--duration {}: expected seconds > 0", o.duration_s);
  if (o.duration_s > 0 && !o.protocol.empty()) {
    ThrowInputError(
        "--duration and --protocol: give one (a single trial of --duration seconds, or the protocol)");
  }
  const RigSetup setup = LoadCommandRig(o.rig, config);
  const std::string rig_name = config.String("experiment.rig");
  capture::CaptureOptions options = MakeCaptureOptions(config, o);

  // One trial of --duration seconds into --out, or the protocol's trials into --out/trial_NNN.
  capture::Protocol protocol;
  const bool single = o.duration_s > 0;
  if (single) {
    protocol = {0.0, 0.0, o.duration_s, 1, 0.0};
  } else {
    protocol = capture::ReadProtocol(o.protocol.empty() ? "optogenetics.toml" : o.protocol);
  }
  const fs::path out_dir = o.out;
  std::vector<fs::path> folders;
  for (int t = 1; t <= protocol.trials; ++t) {
    folders.push_back(single ? out_dir : out_dir / fmt::format("trial_{:03d}", t));
    const fs::path images = folders.back() / "images";
    if (fs::exists(folders.back() / "capture.json") || (fs::is_directory(images) && !fs::is_empty(images))) {
      ThrowInputError("{}: already holds a recording (images/ or capture.json); record into a new folder",
                      folders.back().string());
    }
  }
  std::unique_ptr<capture::Arduino> arduino;
  if (options.trigger == "arduino") arduino = std::make_unique<capture::Arduino>(options.arduino);
  if (options.trigger != "arduino" && protocol.stimulation_s > 0) {
    spdlog::warn(
        "--trigger {}: without the Arduino no LED is switched; capture.json records the planned "
        "stimulation frames",
        options.trigger);
  }

  const InterruptScope signals;  // Ctrl-C ends the trial in progress, which is kept
  bool all_complete = true;
  const double fps = setup.rig.fps;
  const auto start = std::chrono::steady_clock::now();
  for (int t = 0; t < protocol.trials; ++t) {
    // Waits for the trial's start, answering Ctrl-C at once.
    const auto begin = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(t * protocol.trial_interval_s));
    while (!Interrupted() && std::chrono::steady_clock::now() < begin) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (Interrupted()) break;
    capture::TrialPlan plan;
    plan.frames = std::llround(protocol.duration_s() * fps);
    plan.led_on = std::llround(protocol.baseline_s * fps);
    plan.led_off = std::llround((protocol.baseline_s + protocol.stimulation_s) * fps);
    plan.trial = t + 1;
    plan.trials = protocol.trials;
    spdlog::info("trial {} of {}: {} frames into {}", plan.trial, plan.trials, plan.frames,
                 folders[t].string());
    const capture::TrialResult r =
        capture::RecordTrial(folders[t], setup.rig, rig_name, plan, options, arduino.get());
    std::int64_t dropped = 0;
    for (const auto& c : r.cameras) dropped += c.dropped;
    out << fmt::format("{}: {} cameras x {} frames, {} dropped, {:.1f} s, {:.0f} MB/s{}\n",
                       folders[t].string(), r.cameras.size(), r.expected_frames, dropped, r.seconds,
                       r.megabytes_per_s, r.complete ? "" : " - INCOMPLETE");
    if (Interrupted()) break;
    if (r.error) ThrowInputError("{}: {}", folders[t].string(), *r.error);
    all_complete = all_complete && r.complete;
  }
  if (Interrupted()) {
    spdlog::error("interrupted: the trial in progress was ended and kept (capture.json: complete = false)");
    return kExitInterrupted;
  }
  if (!all_complete) {
    ThrowInputError("{}: frames were dropped (capture.json lists them per camera); the trial is incomplete",
                    out_dir.string());
  }
  return kExitOk;
}

}  // namespace

Command AddCaptureCommand(CLI::App& app, const GlobalOptions& global, std::ostream& out) {
  auto o = std::make_shared<CaptureCommandOptions>();
  CLI::App* c =
      app.add_subcommand("capture",
                         "Record trials with the rig's cameras (Aravis), triggered by the Arduino of "
                         "tools/arduino: DIR/images/ and DIR/capture.json per trial");
  c->add_option("--out", o->out, "Experiment folder (with --duration), else the folder of trial_001...");
  c->add_option("--trigger", o->trigger, "arduino, software or free (default: capture.trigger)");
  c->add_option("--protocol", o->protocol, "Trial protocol (default: configs/optogenetics.toml)");
  c->add_option("--port", o->port, "The Arduino's serial port (default: capture.port)");
  c->add_option("--rig", o->rig, "Rig description with the cameras' serials (default: experiment.rig)");
  c->add_option("--duration", o->duration_s, "Record one trial of this many seconds instead of the protocol");
  c->add_option("--fake", o->fake, "Use N of Aravis' in-process fake cameras instead of the rig's");
  c->add_flag("--images", o->images, "Write JPEG images instead of one video per camera");
  c->add_flag("--list", o->list, "List the cameras Aravis sees and exit");
  return {c, [o, &global, &out] { return RunCapture(*o, global, out); }};
}

}  // namespace df3d::cli
