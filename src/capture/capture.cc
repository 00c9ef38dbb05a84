#include "df3d/capture/capture.h"

#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "aravis_camera.h"
#include "df3d/capture/frame_sync.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "df3d/util/version.h"

namespace df3d::capture {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string UtcNow() {
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

// The first failure of a recording, which stops every thread.
class Failure {
 public:
  void Set(const std::string& message) {
    std::lock_guard lock(mutex_);
    if (!message_) message_ = message;
    stop_ = true;
  }
  bool stop() const { return stop_.load(); }
  std::optional<std::string> message() const {
    std::lock_guard lock(mutex_);
    return message_;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<std::string> message_;
  std::atomic<bool> stop_{false};
};

// Aravis device ids of the rig's cameras, in rig order.
std::vector<std::string> DeviceIds(const std::vector<RigCamera>& cameras, const std::string& rig_file,
                                   bool fake) {
  if (fake) {
    EnableFakeCameras();
    return std::vector<std::string>(cameras.size(), "Fake_1");
  }
  const std::vector<DeviceInfo> devices = ListCameras(false);
  std::vector<std::string> ids;
  for (const RigCamera& camera : cameras) {
    if (camera.serial.empty()) {
      ThrowInputError(
          "{}: camera {} has no serial number; set `serial` (df3d capture --list shows the connected "
          "cameras), or record with --fake N",
          rig_file, camera.id);
    }
    std::string found;
    std::string seen;
    for (const DeviceInfo& device : devices) {
      if (device.serial == camera.serial) found = device.id;
      seen += (seen.empty() ? "" : ", ") + device.serial;
    }
    if (found.empty()) {
      ThrowInputError("{}: camera {} (serial {}) is not connected; Aravis sees {}", rig_file, camera.id,
                      camera.serial, seen.empty() ? "no camera" : "serials " + seen);
    }
    ids.push_back(found);
  }
  return ids;
}

// Receives one camera's frames until the trial's last frame, a failure or the trigger's end.
struct CameraLoop {
  AravisCamera* camera = nullptr;
  FrameWriter* writer = nullptr;
  Failure* failure = nullptr;
  const std::atomic<bool>* triggers_done = nullptr;
  std::int64_t expected = 0;
  double timeout_s = 1.0;
  double first_timeout_s = 3.0;
  FrameSyncOptions sync_options;
  // Never throws: whatever goes wrong ends the trial through `failure`.
  void Run() {
    try {
      Receive();
    } catch (const std::exception& e) {
      failure->Set(fmt::format("camera {} (serial {}): {}", camera->rig_id(), camera->serial(), e.what()));
    }
  }

  void Receive() {
    FrameSync sync(sync_options);
    auto last = Clock::now();
    std::int64_t last_index = -1;
    while (!failure->stop()) {
      Frame frame;
      if (camera->Pop(frame, 50)) {
        const std::int64_t index = sync.Next(frame.frame_id, frame.timestamp_ns);
        if (index >= expected) break;
        frame.index = index;
        last = Clock::now();
        last_index = index;
        if (!writer->Push(std::move(frame))) {
          failure->Set(writer->Error().value_or("the frame writer stopped"));
          break;
        }
        if (index == expected - 1) break;
        continue;
      }
      const double silent = SecondsSince(last);
      if (triggers_done->load() && silent > timeout_s) break;  // the last triggers were missed
      if (silent > (last_index < 0 ? first_timeout_s : timeout_s)) {
        failure->Set(last_index < 0
                         ? fmt::format("camera {} (serial {}): no frame within {:.1f} s of the start",
                                       camera->rig_id(), camera->serial(), silent)
                         : fmt::format("camera {} (serial {}): no frame for {:.1f} s after frame {} of "
                                       "{}; the camera stopped or was disconnected",
                                       camera->rig_id(), camera->serial(), silent, last_index, expected));
        break;
      }
    }
  }
};

void WriteFramesCsv(const fs::path& path, const std::vector<WrittenCamera>& written) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "camera,index,video_frame,frame_id,timestamp_ns,system_ns\n";
    for (const WrittenCamera& w : written) {
      for (std::size_t i = 0; i < w.indices.size(); ++i) {
        out << w.camera << ',' << w.indices[i] << ',' << i << ',' << w.frame_ids[i] << ','
            << w.timestamps_ns[i] << ',' << w.system_ns[i] << '\n';
      }
    }
  });
}

}  // namespace

TrialResult RecordTrial(const fs::path& experiment, const Rig& rig, const std::string& rig_file,
                        const TrialPlan& plan, const CaptureOptions& options, Arduino* arduino) {
  const fs::path images = experiment / "images";
  if (fs::exists(experiment / "capture.json") || (fs::is_directory(images) && !fs::is_empty(images))) {
    ThrowInputError("{}: already holds a recording (images/ or capture.json); record into a new folder",
                    experiment.string());
  }
  if (options.trigger != "arduino" && options.trigger != "software" && options.trigger != "free") {
    ThrowInputError("--trigger {}: expected arduino, software or free", options.trigger);
  }
  if (options.trigger == "arduino" && arduino == nullptr)
    ThrowInputError("--trigger arduino: no Arduino connected");
  if (plan.frames <= 0) {
    ThrowInputError(
        "capture: the trial is {} frames at the rig's {} fps; expected at least 1 (a longer --duration "
        "or protocol)",
        plan.frames, rig.fps);
  }
  std::vector<RigCamera> cameras = rig.cameras;
  if (options.fake > rig.num_cameras()) {
    ThrowInputError("--fake {}: the rig {} has {} cameras", options.fake, rig_file, rig.num_cameras());
  }
  if (options.fake > 0) cameras.resize(static_cast<std::size_t>(options.fake));
  const std::vector<std::string> device_ids = DeviceIds(cameras, rig_file, options.fake > 0);

  CameraSetup setup;
  setup.width = rig.image_width;
  setup.height = rig.image_height;
  setup.offset_x = options.offset_x;
  setup.offset_y = options.offset_y;
  setup.exposure_us = options.exposure_us;
  setup.gain_db = options.gain_db;
  setup.fps = rig.fps;
  setup.trigger = options.trigger == "arduino" ? options.trigger_line : options.trigger;
  // Aravis' in-process fake cameras cannot be triggered: they run at the rig's rate, and the
  // Arduino (or the software trigger) times the trial only.
  if (options.fake > 0) setup.trigger = "free";
  setup.buffers = options.buffers;
  std::vector<std::unique_ptr<AravisCamera>> devices;
  std::vector<int> ids;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    devices.push_back(std::make_unique<AravisCamera>(cameras[i].id, device_ids[i]));
    devices.back()->Configure(setup);
    ids.push_back(cameras[i].id);
  }
  FrameWriterOptions writer_options = options.writer;
  writer_options.fps = rig.fps;
  FrameWriter writer(images, ids, rig.image_width, rig.image_height, writer_options);

  Failure failure;
  std::atomic<bool> triggers_done{false};
  std::vector<CameraLoop> loops(devices.size());
  const double period_s = 1.0 / rig.fps;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    CameraLoop& loop = loops[i];
    loop.camera = devices[i].get();
    loop.writer = &writer;
    loop.failure = &failure;
    loop.triggers_done = &triggers_done;
    loop.expected = plan.frames;
    loop.timeout_s = std::max(options.frame_timeout_s, 5 * period_s);
    loop.first_timeout_s = loop.timeout_s + 2.0;
    loop.sync_options.period_ns = 1e9 * period_s;
    // Host-timed software triggers are not regular enough for timestamps to show a lost one.
    loop.sync_options.check_timestamps = setup.trigger != "free" && setup.trigger != "software";
  }
  const std::string started_at = UtcNow();
  try {
    for (auto& device : devices) device->StartAcquisition();
  } catch (const InputError& e) {
    failure.Set(e.what());
  }
  const auto start = Clock::now();  // the trigger schedule's origin, once every camera acquires
  std::vector<std::thread> threads;
  std::atomic<int> cameras_done{0};
  // Joins the camera threads on every way out of this function (an exception included).
  struct Joiner {
    std::vector<std::thread>& threads;
    Failure& failure;
    std::atomic<bool>& triggers_done;
    ~Joiner() {
      triggers_done = true;
      for (std::thread& thread : threads) {
        if (!thread.joinable()) continue;
        failure.Set("capture stopped");  // a no-op unless the trial had not failed yet
        thread.join();
      }
    }
  } joiner{threads, failure, triggers_done};
  try {
    for (CameraLoop& loop : loops) {
      threads.emplace_back([&loop, &cameras_done] {
        loop.Run();
        ++cameras_done;
      });
    }
  } catch (const std::exception& e) {
    failure.Set(fmt::format("cannot start the camera threads: {}", e.what()));
  }
  const auto all_cameras_done = [&] { return cameras_done.load() == static_cast<int>(loops.size()); };
  std::int64_t pulses = -1;
  const auto interrupted = [&] { return options.interrupt != nullptr && options.interrupt->load() != 0; };
  try {
    if (options.trigger == "software") {
      // One thread per camera, so that a camera that hangs does not hold back the others' triggers.
      std::vector<std::thread> triggers;
      for (auto& device : devices) {
        triggers.emplace_back([&, camera = device.get()] {
          try {
            for (std::int64_t k = 0; k < plan.frames && !failure.stop() && !interrupted(); ++k) {
              const std::chrono::duration<double> at(static_cast<double>(k) * period_s);
              std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(at));
              camera->SoftwareTrigger();
            }
          } catch (const std::exception& e) {
            failure.Set(e.what());
          }
        });
      }
      for (std::thread& thread : triggers) thread.join();
      pulses = plan.frames;
    } else if (options.trigger == "arduino" && !failure.stop()) {
      arduino->Start(rig.fps, plan.frames, plan.led_on, plan.led_off);
      while (!failure.stop() && !interrupted()) {
        const ArduinoEvent event = arduino->Next();
        pulses = event.pulses;
        if (event.kind == ArduinoEvent::Kind::kDone) break;
      }
      if (failure.stop() || interrupted()) pulses = arduino->Stop();
    } else {
      while (!failure.stop() && !interrupted() && !all_cameras_done()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    }
  } catch (const std::exception& e) {
    failure.Set(e.what());
    if (arduino != nullptr) arduino->Stop();
  }
  if (interrupted()) failure.Set("interrupted; the frames recorded before are kept");
  triggers_done = true;
  for (std::thread& thread : threads) thread.join();
  threads.clear();
  for (auto& device : devices) device->StopAcquisition();
  const double seconds = SecondsSince(start);
  std::vector<WrittenCamera> written = writer.Finish();
  if (const auto error = writer.Error()) failure.Set(*error);

  TrialResult result;
  result.experiment = experiment;
  result.expected_frames = plan.frames;
  result.seconds = seconds;
  result.peak_queue_frames = writer.PeakPending();
  std::uint64_t bytes = 0;
  std::vector<std::int64_t> frames_per_camera;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    CameraRecord record;
    record.id = devices[i]->rig_id();
    record.serial = devices[i]->serial();
    record.model = devices[i]->model();
    record.frames = written[i].frames;
    record.dropped = plan.frames - written[i].frames;
    record.dropped_indices = MissingIndices(written[i].indices, plan.frames);
    record.bytes = written[i].bytes;
    bytes += record.bytes;
    frames_per_camera.push_back(record.frames);
    result.cameras.push_back(record);
  }
  result.error = failure.message();
  result.complete = !result.error && AllFramesPresent(frames_per_camera, plan.frames);
  result.megabytes_per_s = seconds > 0 ? static_cast<double>(bytes) / 1e6 / seconds : 0.0;

  Json json;
  json["df3d_version"] = Version();
  json["rig"] = {{"name", rig.name}, {"file", rig_file}};
  json["started_at"] = started_at;
  json["trigger"] = options.trigger;
  if (options.trigger == "arduino") {
    json["arduino"] = {{"port", options.arduino.port}, {"version", arduino->version()}, {"pulses", pulses}};
  }
  json["synchronised"] = setup.trigger != "free";
  json["fake_cameras"] = options.fake > 0;
  json["fps"] = rig.fps;
  json["frames_expected"] = plan.frames;
  json["complete"] = result.complete;
  json["error"] = result.error ? Json(*result.error) : Json(nullptr);
  json["trial"] = {{"number", plan.trial},
                   {"of", plan.trials},
                   {"stimulation_frames", {plan.led_on, plan.led_off}},
                   {"seconds", seconds}};
  json["settings"] = {{"pixel_format", "Mono8"},
                      {"width", rig.image_width},
                      {"height", rig.image_height},
                      {"offset", {options.offset_x, options.offset_y}},
                      {"exposure_us", devices.front()->exposure_us()},
                      {"gain_db", devices.front()->gain_db()},
                      {"trigger_source", setup.trigger},
                      {"format", writer_options.format},
                      {"jpeg_quality", writer_options.jpeg_quality}};
  json["writer"] = {{"megabytes", static_cast<double>(bytes) / 1e6},
                    {"megabytes_per_s", result.megabytes_per_s},
                    {"peak_queue_frames", result.peak_queue_frames},
                    {"queue_frames", writer_options.queue_frames}};
  json["frames_file"] = "capture_frames.csv";
  Json camera_list = Json::array();
  for (std::size_t i = 0; i < result.cameras.size(); ++i) {
    const CameraRecord& c = result.cameras[i];
    const StreamCounts counts = devices[i]->Counts();
    const fs::path file = written[i].file;
    camera_list.push_back(
        {{"id", c.id},
         {"serial", c.serial},
         {"model", c.model},
         {"file", fs::relative(file, experiment).generic_string()},
         {"frames", c.frames},
         {"dropped", c.dropped},
         {"dropped_frames", c.dropped_indices},
         {"stream",
          {{"completed", counts.completed}, {"failures", counts.failures}, {"underruns", counts.underruns}}},
         {"first_timestamp_ns", written[i].timestamps_ns.empty() ? 0 : written[i].timestamps_ns.front()},
         {"last_timestamp_ns", written[i].timestamps_ns.empty() ? 0 : written[i].timestamps_ns.back()}});
  }
  json["cameras"] = camera_list;
  try {
    WriteTextFileAtomically(experiment / "capture.json", json.dump(2) + "\n");
    WriteFramesCsv(experiment / "capture_frames.csv", written);
  } catch (const InputError& e) {
    // On a full disk the recording's own error says more; keep both.
    if (!result.error) throw;
    result.error = *result.error + "; and " + e.what();
  }
  return result;
}

}  // namespace df3d::capture
