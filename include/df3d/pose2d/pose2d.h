// The pose2d stage: every frame of every camera through the 2D network, into df3d/pose2d/.
//
// Each camera is run once per side of the animal it sees: as it is for the side the network was
// trained on (R), flipped horizontally for the other (L), so one 19-map network serves both
// sides; a camera marked `mirrored` in the rig is always flipped. Writes, as one folder renamed
// into place:
//   candidates.npy  float32 (cameras, frames, joints, K, 3): x, y, value of the K strongest peaks
//                   in image pixels, strongest first; NaN where the camera does not see the joint.
//   points2d.csv    candidate 0 of every seen joint.
//   heatmaps.npy    optional uint8 (cameras, frames, joints, H/4... map size), 255 = 1.0.
// Memory is bounded by the batch, whatever the length of the recording.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "df3d/io/config.h"
#include "df3d/io/config_files.h"
#include "df3d/io/experiment.h"
#include "df3d/pose2d/detector.h"
#include "df3d/pose2d/peaks.h"
#include "df3d/util/progress.h"

namespace df3d {

struct Pose2dOptions {
  int batch = 1;                     // images per forward pass (1 is the fastest on CPUs here; see bench/)
  PeakOptions peaks;                 // K and what counts as a peak
  bool heatmaps = false;             // also write heatmaps.npy (large: 8 KB per camera, frame and joint)
  std::filesystem::path output_dir;  // where to write; empty: the experiment's df3d/pose2d
  ProgressOptions progress;
};

// [pose2d] of the config: model, device, threads, batch, peaks, min_peak, heatmaps.
struct Pose2dConfig {
  std::filesystem::path model;
  DetectorOptions detector;
  Pose2dOptions options;
};
Pose2dConfig Pose2dConfigFromConfig(const Config& config);

struct Pose2dStats {
  int frames = 0;
  int cameras = 0;
  int images = 0;      // network inputs: frames x (camera, side) passes
  double seconds = 0;  // the whole stage
  double network_seconds = 0;
  std::vector<std::string> warnings;
};

// A grey frame as the network sees it: resized to the model's input (area interpolation), flipped
// for the other side. Training starts from the very same image (PrepareExample).
cv::Mat NetworkInput(const cv::Mat& grey, const ModelInfo& info, bool flipped);

// The sides (passes) of camera `camera_index`: false = as it is, true = flipped.
std::vector<bool> CameraPasses(const RigSetup& setup, int camera_index, int network_joints);

// Runs the stage and writes `experiment`/df3d/pose2d/ or options.output_dir (replacing an
// earlier one only once everything is written). Throws InputError naming the file, camera and frame of an
// image that cannot be read; nothing is changed then.
Pose2dStats RunPose2d(const Experiment& experiment, const RigSetup& setup, Detector& detector,
                      const Pose2dOptions& options);

}  // namespace df3d
