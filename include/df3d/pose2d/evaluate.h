// Accuracy of 2D detections against labels: PCK (the fraction within a distance) and RMSE, over
// the joints the paper evaluates (not body_coxa and coxa_femur, which sit inside the body).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "df3d/geometry/skeleton.h"
#include "df3d/io/points2d.h"

namespace df3d {

// False for *body_coxa and *coxa_femur joints.
bool EvaluatedJoint(std::string_view joint_name);

// Pixel errors, per joint.
class PoseErrors {
 public:
  // An infinite error is a missed joint: beyond every PCK threshold, not in the RMSE.
  void Add(int joint, double error_px);
  std::size_t count() const { return errors_.size(); }
  double Pck(double threshold_px) const;  // 0 when empty
  double Rmse() const;                    // of the finite errors; 0 when none
  double Median() const;
  // The same for one joint.
  PoseErrors OfJoint(int joint) const;

 private:
  std::vector<std::pair<int, double>> errors_;
};

struct Evaluation2D {
  PoseErrors errors;
  int labels = 0;   // evaluated labels
  int missing = 0;  // evaluated labels without a detection (counted as beyond every threshold)
};

// Each evaluated label against the detection of the same (frame, camera, joint).
Evaluation2D Evaluate2D(const std::vector<Detection2D>& detections, const std::vector<Detection2D>& labels,
                        const Skeleton& skeleton);

}  // namespace df3d
