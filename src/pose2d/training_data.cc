#include "df3d/pose2d/training_data.h"

#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>
#include <tuple>

#include "df3d/io/csv.h"
#include "df3d/pose2d/peaks.h"
#include "df3d/pose2d/pose2d.h"
#include "df3d/util/error.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

fs::path FindLabels(const fs::path& experiment, const fs::path& labels) {
  if (!labels.empty()) {
    if (!fs::exists(labels)) ThrowInputError("{}: no such labels file", labels.string());
    return labels;
  }
  for (const fs::path& candidate :
       {experiment / "truth" / "points2d.csv", experiment / "df3d" / "labels" / "labels.csv"}) {
    if (fs::exists(candidate)) return candidate;
  }
  ThrowInputError("{}: no labels (expected truth/points2d.csv or df3d/labels/labels.csv, or give --labels)",
                  experiment.string());
}

std::vector<Detection2D> ReadLabels(const fs::path& path, const RigSetup& setup) {
  Points2DReadOptions read;
  read.rig = &setup.rig;
  std::vector<Detection2D> labels = ReadPoints2D(path, setup.skeleton, read);
  std::map<int, int> camera_index;
  for (std::size_t c = 0; c < setup.rig.cameras.size(); ++c) camera_index[setup.rig.cameras[c].id] = c;
  std::erase_if(labels,
                [&](const Detection2D& d) { return !setup.visible(camera_index.at(d.camera), d.joint); });
  CsvReader csv(path);
  const int visible = csv.Column("visible");
  if (visible < 0) return labels;
  const int frame = csv.RequireColumn("frame"), camera = csv.RequireColumn("camera"),
            joint = csv.RequireColumn("joint");
  std::set<std::tuple<int, int, int>> hidden;
  while (csv.Next()) {
    if (csv.Int(visible) == 0) {
      hidden.emplace(static_cast<int>(csv.Int(frame)), static_cast<int>(csv.Int(camera)),
                     setup.skeleton.JointIndex(csv.Field(joint)));
    }
  }
  std::erase_if(labels, [&](const Detection2D& d) { return hidden.contains({d.frame, d.camera, d.joint}); });
  return labels;
}

void AddExamples(TrainingSet& set, const Experiment& experiment, const std::vector<Detection2D>& labels,
                 const RigSetup& setup, int network_joints) {
  const int index = static_cast<int>(set.experiments.size());
  set.experiments.push_back(experiment);
  std::map<int, int> camera_index;
  for (std::size_t c = 0; c < experiment.camera_ids.size(); ++c) camera_index[experiment.camera_ids[c]] = c;
  // (camera index, frame) -> joint positions.
  std::map<std::pair<int, int>, std::vector<const Detection2D*>> frames;
  const int last = experiment.first_frame + experiment.num_frames - 1;
  for (const Detection2D& d : labels) {
    if (d.frame < experiment.first_frame || d.frame > last) continue;
    frames[{camera_index.at(d.camera), d.frame}].push_back(&d);
  }
  const std::vector<int>& mirror = setup.skeleton.mirror();
  for (const auto& [key, points] : frames) {
    const auto [c, frame] = key;
    for (const bool flipped : {false, true}) {
      TrainingExample ex;
      ex.experiment = index;
      ex.camera = c;
      ex.frame = frame;
      ex.flipped = flipped;
      ex.x.assign(network_joints, kNaN);
      ex.y.assign(network_joints, kNaN);
      int labelled = 0;
      for (const Detection2D* d : points) {
        if (!setup.visible(c, d->joint)) continue;
        // Which map shows this joint in this pass: the joint itself as it is, its mirror image flipped.
        const int map = flipped ? mirror[d->joint] : d->joint;
        if (map < 0 || map >= network_joints) continue;
        ex.x[map] = static_cast<float>(d->x);
        ex.y[map] = static_cast<float>(d->y);
        ++labelled;
      }
      if (labelled == 0) continue;
      set.examples.push_back(std::move(ex));
    }
  }
}

PreparedExample PrepareExample(const cv::Mat& grey, const TrainingExample& example, const ModelInfo& info,
                               const AugmentOptions& augment, std::mt19937* rng) {
  const int in_w = info.input_width, in_h = info.input_height, map_w = in_w / 4, map_h = in_h / 4;
  PreparedExample out;
  out.input = NetworkInput(grey, info, example.flipped);
  // Label (image pixels) -> input pixels, then the augmentation's rotation and zoom about the centre.
  cv::Matx23d warp(1, 0, 0, 0, 1, 0);
  const bool augmenting = augment.enabled && rng != nullptr;
  if (augmenting) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double scale = augment.scale_min + (augment.scale_max - augment.scale_min) * u(*rng);
    const double angle = augment.rotation_deg * (2 * u(*rng) - 1);
    const double gamma = augment.gamma_min + (augment.gamma_max - augment.gamma_min) * u(*rng);
    const cv::Mat m =
        cv::getRotationMatrix2D(cv::Point2f((in_w - 1) / 2.0f, (in_h - 1) / 2.0f), angle, scale);
    warp = cv::Matx23d(m.ptr<double>());
    cv::warpAffine(out.input, out.input, m, out.input.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                   cv::Scalar(0));
    cv::Mat lut(1, 256, CV_8U);
    for (int v = 0; v < 256; ++v) {
      lut.at<std::uint8_t>(v) = cv::saturate_cast<std::uint8_t>(255.0 * std::pow(v / 255.0, gamma));
    }
    cv::LUT(out.input, lut, out.input);
  }
  const int joints = static_cast<int>(example.x.size());
  out.map_x.assign(joints, kNaN);
  out.map_y.assign(joints, kNaN);
  for (int j = 0; j < joints; ++j) {
    if (!std::isfinite(example.x[j])) continue;
    double x = ImageToMap(example.x[j], grey.cols, in_w), y = ImageToMap(example.y[j], grey.rows, in_h);
    if (example.flipped) x = in_w - 1 - x;
    const double wx = warp(0, 0) * x + warp(0, 1) * y + warp(0, 2),
                 wy = warp(1, 0) * x + warp(1, 1) * y + warp(1, 2);
    const double mx = ImageToMap(wx, in_w, map_w), my = ImageToMap(wy, in_h, map_h);
    if (mx < 0 || my < 0 || mx > map_w - 1 || my > map_h - 1) continue;
    out.map_x[j] = static_cast<float>(mx);
    out.map_y[j] = static_cast<float>(my);
  }
  return out;
}

void GaussianTargets(const PreparedExample& example, int height, int width, double sigma, float* targets,
                     float* weights) {
  const int joints = static_cast<int>(example.map_x.size());
  const double k = -1.0 / (2 * sigma * sigma);
  for (int j = 0; j < joints; ++j) {
    float* map = targets + static_cast<std::size_t>(j) * height * width;
    std::fill(map, map + static_cast<std::size_t>(height) * width, 0.0f);
    weights[j] = std::isfinite(example.map_x[j]) ? 1.0f : 0.0f;
    if (weights[j] == 0) continue;
    const double cx = example.map_x[j], cy = example.map_y[j];
    const int r = static_cast<int>(std::ceil(4 * sigma));
    for (int y = std::max(0, static_cast<int>(cy) - r);
         y <= std::min(height - 1, static_cast<int>(cy) + r + 1); ++y) {
      for (int x = std::max(0, static_cast<int>(cx) - r);
           x <= std::min(width - 1, static_cast<int>(cx) + r + 1); ++x) {
        map[y * width + x] = static_cast<float>(std::exp(k * ((x - cx) * (x - cx) + (y - cy) * (y - cy))));
      }
    }
  }
}

}  // namespace df3d
