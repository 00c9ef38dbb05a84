// One GenICam camera through Aravis (private to capture: nothing else sees Aravis).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "df3d/capture/capture.h"
#include "df3d/capture/frame_writer.h"

namespace df3d::capture {

// Makes Aravis' in-process fake cameras visible (device id "Fake_1", any number of them).
void EnableFakeCameras();

// How a camera is set up for a recording.
struct CameraSetup {
  int width = 960;
  int height = 480;
  int offset_x = 0;
  int offset_y = 0;
  double exposure_us = 2000.0;
  double gain_db = 0.0;          // negative: leave the camera's gain as it is
  double fps = 100.0;            // free-running rate
  std::string trigger = "free";  // free, software, or a hardware line ("Line1")
  int buffers = 50;              // stream buffers, i.e. frames the driver can hold before we take them
};

// What the stream saw of a camera, beyond the frames handed over.
struct StreamCounts {
  std::uint64_t completed = 0;
  std::uint64_t failures = 0;   // incomplete frames (missing packets, timeouts in the driver)
  std::uint64_t underruns = 0;  // frames lost because no buffer was free
};

class AravisCamera {
 public:
  // Opens the device with this Aravis id (ListCameras' `id`); `rig_id` names it in messages.
  AravisCamera(int rig_id, const std::string& device_id);
  ~AravisCamera();
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  // Pixel format Mono8, region, exposure, gain, trigger; creates the stream and its buffers.
  // Throws InputError naming the camera and the setting the camera refused.
  void Configure(const CameraSetup& setup);
  void StartAcquisition();
  void StopAcquisition();
  void SoftwareTrigger();

  // Waits up to `timeout_ms` for the next complete frame and fills `frame` (index left to the
  // caller); false on timeout. Incomplete frames are returned to the driver and show up as
  // gaps in the frame ids.
  bool Pop(Frame& frame, int timeout_ms);
  StreamCounts Counts() const;

  int rig_id() const { return rig_id_; }
  const std::string& serial() const { return serial_; }
  const std::string& model() const { return model_; }
  // Settings as the camera reports them after Configure().
  double exposure_us() const { return exposure_us_; }
  double gain_db() const { return gain_db_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int rig_id_;
  std::string serial_;
  std::string model_;
  double exposure_us_ = 0.0;
  double gain_db_ = 0.0;
};

}  // namespace df3d::capture
