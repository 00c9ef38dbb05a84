#include "df3d/pose2d/evaluate.h"

#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "df3d/util/stats.h"

namespace df3d {

bool EvaluatedJoint(std::string_view name) {
  return !name.ends_with("body_coxa") && !name.ends_with("coxa_femur");
}

void PoseErrors::Add(int joint, double error_px) { errors_.emplace_back(joint, error_px); }

double PoseErrors::Pck(double threshold_px) const {
  if (errors_.empty()) return 0.0;
  std::size_t within = 0;
  for (const auto& [joint, e] : errors_) within += e <= threshold_px ? 1 : 0;
  return static_cast<double>(within) / errors_.size();
}

double PoseErrors::Rmse() const {
  double sum = 0;
  std::size_t n = 0;
  for (const auto& [joint, e] : errors_) {
    if (!std::isfinite(e)) continue;
    sum += e * e;
    ++n;
  }
  return n == 0 ? 0.0 : std::sqrt(sum / n);
}

double PoseErrors::Median() const {
  std::vector<double> values;
  for (const auto& [joint, e] : errors_) values.push_back(e);
  return values.empty() ? 0.0 : df3d::Median(values);
}

PoseErrors PoseErrors::OfJoint(int joint) const {
  PoseErrors out;
  for (const auto& [j, e] : errors_) {
    if (j == joint) out.Add(j, e);
  }
  return out;
}

Evaluation2D Evaluate2D(const std::vector<Detection2D>& detections, const std::vector<Detection2D>& labels,
                        const Skeleton& skeleton) {
  std::map<std::tuple<int, int, int>, const Detection2D*> found;
  for (const Detection2D& d : detections) found[{d.frame, d.camera, d.joint}] = &d;
  Evaluation2D result;
  for (const Detection2D& l : labels) {
    if (!EvaluatedJoint(skeleton.joint_name(l.joint))) continue;
    ++result.labels;
    const auto it = found.find({l.frame, l.camera, l.joint});
    if (it == found.end()) {
      ++result.missing;
      result.errors.Add(l.joint, std::numeric_limits<double>::infinity());
      continue;
    }
    result.errors.Add(l.joint, std::hypot(it->second->x - l.x, it->second->y - l.y));
  }
  return result;
}

}  // namespace df3d
