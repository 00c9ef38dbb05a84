#include "aravis_camera.h"

#include <arv.h>
#include <spdlog/spdlog.h>

#include <cstring>

#include "df3d/util/error.h"

namespace df3d::capture {
namespace {

// Takes a GError: throws InputError "camera <id> (<serial>): <what>: <message>" if set.
void Check(GError* error, int rig_id, const std::string& serial, const std::string& what) {
  if (error == nullptr) return;
  const std::string message = error->message;
  g_error_free(error);
  ThrowInputError("camera {} (serial {}): {}: {}", rig_id, serial.empty() ? "?" : serial, what, message);
}

std::string Text(const char* text) { return text != nullptr ? text : ""; }

}  // namespace

void EnableFakeCameras() { arv_enable_interface("Fake"); }

std::vector<DeviceInfo> ListCameras(bool include_fake) {
  if (include_fake) EnableFakeCameras();
  arv_update_device_list();
  std::vector<DeviceInfo> devices;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    DeviceInfo d;
    d.id = Text(arv_get_device_id(i));
    d.vendor = Text(arv_get_device_vendor(i));
    d.model = Text(arv_get_device_model(i));
    d.serial = Text(arv_get_device_serial_nbr(i));
    d.protocol = Text(arv_get_device_protocol(i));
    d.address = Text(arv_get_device_address(i));
    if (!include_fake && d.protocol == "Fake") continue;
    devices.push_back(d);
  }
  return devices;
}

struct AravisCamera::Impl {
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  bool acquiring = false;
};

AravisCamera::AravisCamera(int rig_id, const std::string& device_id)
    : impl_(std::make_unique<Impl>()), rig_id_(rig_id) {
  GError* error = nullptr;
  impl_->camera = arv_camera_new(device_id.c_str(), &error);
  Check(error, rig_id, "", "cannot open device " + device_id);
  if (impl_->camera == nullptr) ThrowInputError("camera {}: cannot open device {}", rig_id, device_id);
  serial_ = Text(arv_camera_get_device_serial_number(impl_->camera, nullptr));
  model_ = Text(arv_camera_get_model_name(impl_->camera, nullptr));
}

AravisCamera::~AravisCamera() {
  if (impl_->acquiring) arv_camera_stop_acquisition(impl_->camera, nullptr);
  if (impl_->stream != nullptr) g_object_unref(impl_->stream);
  if (impl_->camera != nullptr) g_object_unref(impl_->camera);
}

void AravisCamera::Configure(const CameraSetup& setup) {
  ArvCamera* camera = impl_->camera;
  GError* error = nullptr;
  arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
  Check(error, rig_id_, serial_, "acquisition mode Continuous");
  arv_camera_set_pixel_format(camera, ARV_PIXEL_FORMAT_MONO_8, &error);
  Check(error, rig_id_, serial_, "pixel format Mono8");
  arv_camera_set_region(camera, setup.offset_x, setup.offset_y, setup.width, setup.height, &error);
  Check(error, rig_id_, serial_,
        fmt::format("region {}x{} at ({}, {})", setup.width, setup.height, setup.offset_x, setup.offset_y));
  gint x = 0, y = 0, width = 0, height = 0;
  arv_camera_get_region(camera, &x, &y, &width, &height, &error);
  Check(error, rig_id_, serial_, "reading the region");
  if (width != setup.width || height != setup.height) {
    ThrowInputError("camera {} (serial {}): asked for {}x{} pixels, the camera gives {}x{}", rig_id_, serial_,
                    setup.width, setup.height, width, height);
  }
  if (arv_camera_is_exposure_auto_available(camera, nullptr)) {
    arv_camera_set_exposure_time_auto(camera, ARV_AUTO_OFF, &error);
    Check(error, rig_id_, serial_, "exposure auto off");
  }
  arv_camera_set_exposure_time(camera, setup.exposure_us, &error);
  Check(error, rig_id_, serial_, fmt::format("exposure {} us", setup.exposure_us));
  exposure_us_ = arv_camera_get_exposure_time(camera, nullptr);
  if (setup.gain_db >= 0 && arv_camera_is_gain_available(camera, nullptr)) {
    if (arv_camera_is_gain_auto_available(camera, nullptr))
      arv_camera_set_gain_auto(camera, ARV_AUTO_OFF, nullptr);
    arv_camera_set_gain(camera, setup.gain_db, &error);
    Check(error, rig_id_, serial_, fmt::format("gain {} dB", setup.gain_db));
  }
  gain_db_ = arv_camera_is_gain_available(camera, nullptr) ? arv_camera_get_gain(camera, nullptr) : 0.0;
  if (setup.trigger == "free") {
    arv_camera_clear_triggers(camera, &error);
    Check(error, rig_id_, serial_, "switching triggers off");
    arv_camera_set_frame_rate(camera, setup.fps, &error);
    Check(error, rig_id_, serial_, fmt::format("frame rate {} Hz", setup.fps));
  } else {
    const std::string source = setup.trigger == "software" ? "Software" : setup.trigger;
    arv_camera_set_trigger(camera, source.c_str(), &error);
    Check(error, rig_id_, serial_, "trigger source " + source);
  }
  const guint payload = arv_camera_get_payload(camera, &error);
  Check(error, rig_id_, serial_, "payload size");
  impl_->stream = arv_camera_create_stream(camera, nullptr, nullptr, &error);
  Check(error, rig_id_, serial_, "creating the stream");
  for (int i = 0; i < setup.buffers; ++i)
    arv_stream_push_buffer(impl_->stream, arv_buffer_new(payload, nullptr));
}

void AravisCamera::StartAcquisition() {
  GError* error = nullptr;
  arv_camera_start_acquisition(impl_->camera, &error);
  Check(error, rig_id_, serial_, "starting acquisition");
  impl_->acquiring = true;
}

void AravisCamera::StopAcquisition() {
  if (!impl_->acquiring) return;
  impl_->acquiring = false;
  GError* error = nullptr;
  arv_camera_stop_acquisition(impl_->camera, &error);
  if (error != nullptr) {
    spdlog::warn("camera {} (serial {}): stopping acquisition: {}", rig_id_, serial_, error->message);
    g_error_free(error);
  }
}

void AravisCamera::SoftwareTrigger() {
  GError* error = nullptr;
  arv_camera_software_trigger(impl_->camera, &error);
  Check(error, rig_id_, serial_, "software trigger");
}

bool AravisCamera::Pop(Frame& frame, int timeout_ms) {
  ArvBuffer* buffer = arv_stream_timeout_pop_buffer(impl_->stream, static_cast<guint64>(timeout_ms) * 1000);
  if (buffer == nullptr) return false;
  bool ok = arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS;
  if (ok) {
    size_t size = 0;
    const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_data(buffer, &size));
    frame.camera = rig_id_;
    frame.frame_id = arv_buffer_get_frame_id(buffer);
    frame.timestamp_ns = arv_buffer_get_timestamp(buffer);
    frame.system_ns = arv_buffer_get_system_timestamp(buffer);
    frame.width = arv_buffer_get_image_width(buffer);
    frame.height = arv_buffer_get_image_height(buffer);
    const std::size_t expected =
        static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height);
    const ArvPixelFormat format = arv_buffer_get_image_pixel_format(buffer);
    if (data == nullptr || size < expected || format != ARV_PIXEL_FORMAT_MONO_8) {
      arv_stream_push_buffer(impl_->stream, buffer);
      ThrowInputError(
          "camera {} (serial {}), frame id {}: {} bytes of pixel format 0x{:08x}, expected {}x{} Mono8 "
          "({} bytes)",
          rig_id_, serial_, frame.frame_id, size, static_cast<unsigned>(format), frame.width, frame.height,
          expected);
    }
    frame.pixels.assign(data, data + expected);
  }
  arv_stream_push_buffer(impl_->stream, buffer);
  return ok;
}

StreamCounts AravisCamera::Counts() const {
  StreamCounts counts;
  if (impl_->stream != nullptr) {
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(impl_->stream, &completed, &failures, &underruns);
    counts = {completed, failures, underruns};
  }
  return counts;
}

}  // namespace df3d::capture
