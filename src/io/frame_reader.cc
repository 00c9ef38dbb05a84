#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "df3d/io/experiment.h"
#include "df3d/util/error.h"
#include "video_source.h"

namespace df3d {
namespace io_internal {

VideoInfo ProbeVideo(const std::filesystem::path& path, int camera_id) {
  cv::VideoCapture capture(path.string());
  if (!capture.isOpened()) {
    ThrowInputError("{} (camera {}): cannot open the video (expected an mp4 or avi that FFmpeg reads)",
                    path.string(), camera_id);
  }
  VideoInfo info;
  info.frames = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_COUNT));
  info.width = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_WIDTH));
  info.height = static_cast<int>(capture.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (info.frames <= 0 || info.width <= 0 || info.height <= 0) {
    ThrowInputError("{} (camera {}): the video reports no frames or no size", path.string(), camera_id);
  }
  return info;
}

}  // namespace io_internal

struct FrameReader::Impl {
  const Experiment& experiment;
  std::vector<cv::VideoCapture> captures;
  // Index (from 0) of the frame each capture reads next.
  std::vector<int> next;
};

FrameReader::FrameReader(const Experiment& experiment)
    : impl_(std::make_unique<Impl>(Impl{experiment, {}, {}})) {
  if (experiment.source == FrameSourceKind::kVideos) {
    impl_->captures.resize(experiment.videos.size());
    impl_->next.assign(experiment.videos.size(), -1);
  }
}

FrameReader::~FrameReader() = default;

cv::Mat FrameReader::Read(int camera_index, int frame) {
  const Experiment& e = impl_->experiment;
  DF3D_CHECK(camera_index >= 0 && camera_index < static_cast<int>(e.camera_ids.size()));
  const int camera = e.camera_ids[camera_index];
  const int index = frame - e.first_frame;
  if (index < 0 || index >= e.num_frames) {
    ThrowInputError("camera {}: frame {} is outside the recording (frames {}..{})", camera, frame,
                    e.first_frame, e.first_frame + e.num_frames - 1);
  }
  cv::Mat image;
  std::string file;
  if (e.source == FrameSourceKind::kImages) {
    file = e.image_files[camera_index][index].string();
    image = cv::imread(file, cv::IMREAD_GRAYSCALE);
  } else {
    file = e.videos[camera_index].string();
    cv::VideoCapture& capture = impl_->captures[camera_index];
    if (!capture.isOpened() && !capture.open(file)) {
      ThrowInputError("{} (camera {}): cannot open the video", file, camera);
    }
    if (impl_->next[camera_index] != index) capture.set(cv::CAP_PROP_POS_FRAMES, index);
    cv::Mat decoded;
    if (capture.read(decoded) && !decoded.empty()) {
      if (decoded.channels() == 1) {
        image = decoded;
      } else {
        cv::cvtColor(decoded, image, cv::COLOR_BGR2GRAY);
      }
    }
    impl_->next[camera_index] = image.empty() ? -1 : index + 1;
  }
  if (image.empty()) {
    ThrowInputError("{} (camera {}, frame {}): cannot decode the image", file, camera, frame);
  }
  if (image.cols != e.width || image.rows != e.height) {
    ThrowInputError("{} (camera {}, frame {}): decoded image is {}x{}, expected {}x{}", file, camera, frame,
                    image.cols, image.rows, e.width, e.height);
  }
  return image;
}

}  // namespace df3d
