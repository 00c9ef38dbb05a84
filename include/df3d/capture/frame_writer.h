// Writes the frames of every camera to disk on its own threads, behind a bounded queue.
//
// Cameras hand frames over with Push(), which never blocks: when the queue is full the disk is
// not keeping up, Push() refuses the frame and the writer reports it, so that capture stops with
// a clear message instead of growing without bound. Each camera's frames are encoded (JPEG) and
// written in order by one thread; a camera's video or images stay readable whatever stops the
// recording, up to the last frame written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace df3d::capture {

// One Mono8 frame of one camera.
struct Frame {
  int camera = 0;          // camera id of the rig
  std::int64_t index = 0;  // trigger index in the recording (FrameSync)
  std::uint64_t frame_id = 0;
  std::uint64_t timestamp_ns = 0;  // camera clock
  std::uint64_t system_ns = 0;     // host clock at arrival
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height, row after row
};

struct FrameWriterOptions {
  // "video": images/camera_<c>.avi (Motion JPEG), one per camera; "images":
  // images/camera_<c>_img_<i>.jpg, i the trigger index (a dropped frame leaves its number out).
  std::string format = "video";
  int jpeg_quality = 95;  // 0-100
  // Frames waiting to be written, all cameras together (960x480: 0.46 MB each).
  int queue_frames = 512;
  // Writing threads; each camera's frames go to one of them. 0: one per two cameras, at most 4.
  int threads = 0;
  // Stop before the disk is full: the free space that must stay on its file system, MB.
  double min_free_mb = 256.0;
  // Frame rate written into the videos.
  double fps = 100.0;
};

// What was written for one camera.
struct WrittenCamera {
  int camera = 0;
  std::int64_t frames = 0;
  std::uint64_t bytes = 0;
  std::filesystem::path file;  // the video, or the images' folder
  // One row per frame written: video frame -> trigger index, frame id, timestamps.
  std::vector<std::int64_t> indices;
  std::vector<std::uint64_t> frame_ids;
  std::vector<std::uint64_t> timestamps_ns;
  std::vector<std::uint64_t> system_ns;
};

class FrameWriter {
 public:
  // Writes into `images_dir` (created) for the cameras `camera_ids`. Throws InputError if the
  // folder cannot be made or an option is out of range.
  FrameWriter(std::filesystem::path images_dir, std::vector<int> camera_ids, int width, int height,
              FrameWriterOptions options);
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Queues a frame; false (and the frame dropped) when the queue is full or writing failed.
  bool Push(Frame frame);
  // The first error (disk full, queue overflow, a failed write), once there is one.
  std::optional<std::string> Error() const;
  // The most frames that ever waited in the queue.
  int PeakPending() const;

  // Writes what is queued, closes every file and returns what was written per camera, in the
  // order of `camera_ids`. Does not throw: a failure is in Error().
  std::vector<WrittenCamera> Finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace df3d::capture
