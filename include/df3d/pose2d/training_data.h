// Training examples for the 2D network, without libtorch: labelled frames of experiments, the
// paper's augmentation, and Gaussian heatmap targets.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core/mat.hpp>
#include <random>
#include <string>
#include <vector>

#include "df3d/io/config_files.h"
#include "df3d/io/experiment.h"
#include "df3d/io/points2d.h"
#include "df3d/pose2d/model.h"

namespace df3d {

// One network input: a frame of a camera, as it is or flipped (see pose2d.h), with the image
// position of each of the network's maps; NaN where unlabelled (no loss on that map).
struct TrainingExample {
  int experiment = 0;  // index into TrainingSet::experiments
  int camera = 0;      // index in the rig
  int frame = 0;       // frame number
  bool flipped = false;
  std::vector<float> x, y;  // per map, image pixels of the unflipped image
};

struct TrainingSet {
  std::vector<Experiment> experiments;
  std::vector<TrainingExample> examples;
};

// Where the labels of an experiment are, first found wins: `labels` if given; truth/points2d.csv
// (the synthetic fly's truth, whose `visible` column is honoured); df3d/labels/labels.csv
// (manual annotations, or `df3d labels` from corrected 3D).
std::filesystem::path FindLabels(const std::filesystem::path& experiment,
                                 const std::filesystem::path& labels = {});

// Reads labels in points2d.csv's format. Dropped: rows with a `visible` column of 0, and joints
// the rig says the camera does not see (the network is never asked for them). Throws InputError
// naming the file and line.
std::vector<Detection2D> ReadLabels(const std::filesystem::path& path, const RigSetup& setup);

// Adds every (camera, side) pass of every labelled frame of `experiment` that the camera sees.
void AddExamples(TrainingSet& set, const Experiment& experiment, const std::vector<Detection2D>& labels,
                 const RigSetup& setup, int network_joints);

struct AugmentOptions {
  double scale_min = 0.8, scale_max = 1.2;  // zoom about the image centre
  double rotation_deg = 15.0;               // uniform in +-this
  double gamma_min = 0.7, gamma_max = 1.4;  // brightness: grey^gamma
  bool enabled = true;
};

// The network input of an example (input_width x input_height, 8-bit grey) and its maps' positions
// in heatmap pixels (NaN: unlabelled or pushed out of the image), after augmentation when `rng`
// is given.
struct PreparedExample {
  cv::Mat input;
  std::vector<float> map_x, map_y;
};
PreparedExample PrepareExample(const cv::Mat& grey, const TrainingExample& example, const ModelInfo& info,
                               const AugmentOptions& augment, std::mt19937* rng);

// Gaussian heatmaps (joints, height, width), sigma in heatmap pixels, peak 1; zero maps where
// unlabelled. `weights` gets 1 per labelled map, 0 otherwise.
void GaussianTargets(const PreparedExample& example, int height, int width, double sigma, float* targets,
                     float* weights);

}  // namespace df3d
