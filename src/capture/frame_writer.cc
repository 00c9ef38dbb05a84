#include "df3d/capture/frame_writer.h"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <fmt/core.h>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "avi_writer.h"
#include "df3d/util/error.h"

namespace df3d::capture {
namespace {

namespace fs = std::filesystem;

// Free space of the file system holding `path`, MB; infinite if it cannot be asked.
double FreeMegabytes(const fs::path& path) {
  struct statvfs stats {};
  if (::statvfs(path.c_str(), &stats) != 0) return 1e18;
  return static_cast<double>(stats.f_bavail) * static_cast<double>(stats.f_frsize) / 1e6;
}

// Writes `data` to `path` through a temporary name, so an image is whole or absent.
void WriteImageFile(const fs::path& path, const std::vector<std::uint8_t>& data) {
  const fs::path temporary = path.string() + ".part";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowInputError("{}: cannot create the image: {}", path.string(), std::strerror(errno));
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      ::close(fd);
      ::unlink(temporary.c_str());
      if (error == ENOSPC)
        ThrowInputError("{}: the disk is full; the frames written before are kept", path.string());
      ThrowInputError("{}: cannot write the image: {}", path.string(), std::strerror(error));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 || ::rename(temporary.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(temporary.c_str());
    ThrowInputError("{}: cannot write the image: {}", path.string(), std::strerror(error));
  }
}

struct CameraOutput {
  WrittenCamera written;
  std::unique_ptr<MjpegAviWriter> video;
};

struct Worker {
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<Frame> queue;
  bool closing = false;
  std::thread thread;
};

}  // namespace

struct FrameWriter::Impl {
  fs::path images_dir;
  int width = 0;
  int height = 0;
  FrameWriterOptions options;
  std::vector<int> camera_ids;
  std::map<int, CameraOutput> outputs;  // by camera id; each touched by one worker only
  std::map<int, int> worker_of;         // camera id -> worker
  std::vector<std::unique_ptr<Worker>> workers;
  std::atomic<int> pending{0};
  std::atomic<int> peak_pending{0};
  std::atomic<bool> failed{false};
  mutable std::mutex error_mutex;
  std::optional<std::string> error;
  std::atomic<bool> finished{false};

  void Fail(const std::string& message) {
    std::lock_guard lock(error_mutex);
    if (!error) error = message;
    failed = true;
  }

  void WriteFrame(const Frame& frame, std::vector<std::uint8_t>& jpeg, int& frames_since_check) {
    CameraOutput& output = outputs.at(frame.camera);
    if (frame.width != width || frame.height != height ||
        frame.pixels.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height)) {
      throw InputError(fmt::format("camera {}, frame {}: {}x{} pixels ({} bytes), expected {}x{} Mono8",
                                   frame.camera, frame.index, frame.width, frame.height, frame.pixels.size(),
                                   width, height));
    }
    if (++frames_since_check >= 25) {
      frames_since_check = 0;
      const double free_mb = FreeMegabytes(images_dir);
      if (free_mb < options.min_free_mb) {
        throw InputError(
            fmt::format("{}: the disk is almost full ({:.0f} MB free, capture keeps {:.0f} MB); "
                        "recording stopped at frame {} of camera {}, the frames before are kept",
                        images_dir.string(), free_mb, options.min_free_mb, frame.index, frame.camera));
      }
    }
    const cv::Mat image(height, width, CV_8UC1, const_cast<std::uint8_t*>(frame.pixels.data()));
    if (!cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
      throw InternalError(
          fmt::format("camera {}, frame {}: JPEG encoding failed", frame.camera, frame.index));
    }
    if (output.video) {
      output.video->Write(jpeg);
      output.written.bytes = output.video->bytes();
    } else {
      WriteImageFile(images_dir / fmt::format("camera_{}_img_{}.jpg", frame.camera, frame.index), jpeg);
      output.written.bytes += jpeg.size();
    }
    WrittenCamera& w = output.written;
    ++w.frames;
    w.indices.push_back(frame.index);
    w.frame_ids.push_back(frame.frame_id);
    w.timestamps_ns.push_back(frame.timestamp_ns);
    w.system_ns.push_back(frame.system_ns);
  }

  void Work(Worker& worker) {
    std::vector<std::uint8_t> jpeg;
    int frames_since_check = 25;  // check the disk before the first frame
    while (true) {
      Frame frame;
      {
        std::unique_lock lock(worker.mutex);
        worker.wake.wait(lock, [&] { return worker.closing || !worker.queue.empty(); });
        if (worker.queue.empty()) return;
        frame = std::move(worker.queue.front());
        worker.queue.pop_front();
      }
      if (!failed) {
        try {
          WriteFrame(frame, jpeg, frames_since_check);
        } catch (const std::exception& e) {
          Fail(e.what());
        }
      }
      --pending;
    }
  }
};

FrameWriter::FrameWriter(fs::path images_dir, std::vector<int> camera_ids, int width, int height,
                         FrameWriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  if (options.format != "video" && options.format != "images") {
    ThrowInputError("capture format \"{}\": expected video or images", options.format);
  }
  if (options.jpeg_quality < 1 || options.jpeg_quality > 100) {
    ThrowInputError("capture.jpeg_quality = {}: expected 1-100", options.jpeg_quality);
  }
  if (options.queue_frames < 1)
    ThrowInputError("capture.queue_frames = {}: expected at least 1", options.queue_frames);
  if (width <= 0 || height <= 0) ThrowInputError("capture: image size {}x{} is not positive", width, height);
  std::error_code error;
  const bool made_folder = !fs::exists(images_dir);
  fs::create_directories(images_dir, error);
  if (error) ThrowInputError("{}: cannot create the folder: {}", images_dir.string(), error.message());
  s.images_dir = std::move(images_dir);
  s.width = width;
  s.height = height;
  s.options = options;
  s.camera_ids = std::move(camera_ids);
  int threads = options.threads;
  if (threads <= 0) threads = std::clamp(static_cast<int>(s.camera_ids.size() + 1) / 2, 1, 4);
  threads = std::min<int>(threads, std::max<int>(1, static_cast<int>(s.camera_ids.size())));
  try {
    for (std::size_t i = 0; i < s.camera_ids.size(); ++i) {
      const int id = s.camera_ids[i];
      CameraOutput& output = s.outputs[id];
      output.written.camera = id;
      if (options.format == "video") {
        output.written.file = s.images_dir / fmt::format("camera_{}.avi", id);
        output.video = std::make_unique<MjpegAviWriter>(output.written.file, width, height, options.fps);
      } else {
        output.written.file = s.images_dir;
      }
      s.worker_of[id] = static_cast<int>(i) % threads;
    }
    for (int t = 0; t < threads; ++t) s.workers.push_back(std::make_unique<Worker>());
    for (auto& worker : s.workers) worker->thread = std::thread([&s, w = worker.get()] { s.Work(*w); });
  } catch (...) {
    // Nothing half-made stays behind: the threads started end, the videos begun are removed.
    for (auto& worker : s.workers) {
      if (!worker->thread.joinable()) continue;
      {
        std::lock_guard lock(worker->mutex);
        worker->closing = true;
      }
      worker->wake.notify_all();
      worker->thread.join();
    }
    for (auto& [id, output] : s.outputs) {
      if (!output.video) continue;
      output.video.reset();
      fs::remove(output.written.file, error);
    }
    if (made_folder) fs::remove(s.images_dir, error);  // only if empty
    s.finished = true;
    throw;
  }
}

FrameWriter::~FrameWriter() {
  if (!impl_->finished) Finish();
}

bool FrameWriter::Push(Frame frame) {
  Impl& s = *impl_;
  if (s.failed || s.finished) return false;
  const auto worker = s.worker_of.find(frame.camera);
  DF3D_CHECK(worker != s.worker_of.end());
  if (s.pending.load() >= s.options.queue_frames) {
    s.Fail(fmt::format(
        "the disk does not keep up: {} frames wait to be written (capture.queue_frames); recording "
        "stopped at frame {} of camera {}, the frames before are kept",
        s.options.queue_frames, frame.index, frame.camera));
    return false;
  }
  const int now = ++s.pending;
  int peak = s.peak_pending.load();
  while (now > peak && !s.peak_pending.compare_exchange_weak(peak, now)) {
  }
  Worker& w = *s.workers[static_cast<std::size_t>(worker->second)];
  {
    std::lock_guard lock(w.mutex);
    w.queue.push_back(std::move(frame));
  }
  w.wake.notify_one();
  return true;
}

std::optional<std::string> FrameWriter::Error() const {
  std::lock_guard lock(impl_->error_mutex);
  return impl_->error;
}

int FrameWriter::PeakPending() const { return impl_->peak_pending.load(); }

std::vector<WrittenCamera> FrameWriter::Finish() {
  Impl& s = *impl_;
  std::vector<WrittenCamera> result;
  if (s.finished) return result;
  s.finished = true;
  for (auto& worker : s.workers) {
    {
      std::lock_guard lock(worker->mutex);
      worker->closing = true;
    }
    worker->wake.notify_all();
  }
  for (auto& worker : s.workers) worker->thread.join();
  for (const int id : s.camera_ids) {
    CameraOutput& output = s.outputs.at(id);
    if (output.video) {
      try {
        output.video->Close();
        output.written.bytes = output.video->bytes();
      } catch (const std::exception& e) {
        s.Fail(e.what());
      }
    }
    result.push_back(std::move(output.written));
  }
  return result;
}

}  // namespace df3d::capture
