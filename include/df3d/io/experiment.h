// An experiment folder: what `images/` holds, checked against the rig.
//
// images/ holds either DeepFly3D's image files, camera_{c}_img_{i}.jpg|jpeg|png (i zero-padded
// or not), or one video per camera, camera_{c}.mp4|avi. Every camera of the rig must be there,
// with the same frames (numbered without gaps) and the rig's image size.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "df3d/geometry/rig.h"

namespace df3d {

enum class FrameSourceKind { kImages, kVideos };

struct Experiment {
  std::filesystem::path root;
  FrameSourceKind source = FrameSourceKind::kImages;
  // Camera ids in rig order.
  std::vector<int> camera_ids;
  // Frames are first_frame .. first_frame + num_frames - 1.
  int first_frame = 0;
  int num_frames = 0;
  int width = 0;
  int height = 0;
  // kImages: image_files[camera index][frame - first_frame].
  std::vector<std::vector<std::filesystem::path>> image_files;
  // kVideos: one file per camera index.
  std::vector<std::filesystem::path> videos;
  // Things worth telling the user that do not stop the run (e.g. videos next to images).
  std::vector<std::string> notes;

  std::filesystem::path images_dir() const { return root / "images"; }
  std::filesystem::path output_dir() const { return root / "df3d"; }
};

struct DiscoverOptions {
  // Read the header of every image to check its size (cheap: no pixels are decoded); false
  // checks only the first image of each camera.
  bool check_every_image = true;
  // The images must have the rig's image_size; false allows another (every camera's the same),
  // for a stage that resizes them (pose2d).
  bool require_rig_size = true;
};

// Throws InputError naming the folder, file, camera and frame when something is missing or
// does not match (see the file comment).
Experiment DiscoverExperiment(const std::filesystem::path& root, const Rig& rig,
                              const DiscoverOptions& options = {});

// Reads frames of an experiment as 8-bit grey images, sequentially or at random.
class FrameReader {
 public:
  explicit FrameReader(const Experiment& experiment);
  ~FrameReader();
  FrameReader(const FrameReader&) = delete;
  FrameReader& operator=(const FrameReader&) = delete;

  // Throws InputError naming the file, camera and frame if it cannot be decoded or its size is
  // not the experiment's.
  cv::Mat Read(int camera_index, int frame);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace df3d
