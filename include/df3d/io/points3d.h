// points3d.csv in Anipose's pose-3d layout: one row per frame; for each joint
// `{joint}_x,{joint}_y,{joint}_z,{joint}_error,{joint}_ncams,{joint}_score`, then `fnum`.
// NaN where fewer than two cameras see a joint; `_error` is the mean reprojection error (px).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "df3d/geometry/skeleton.h"

namespace df3d {

struct Points3D {
  // Frame number of each row.
  std::vector<int> fnum;
  // frames x joints, millimetres (world frame); NaN where unknown.
  Eigen::ArrayXXd x, y, z;
  // frames x joints: mean reprojection error (px), score, cameras used (0 where unknown).
  Eigen::ArrayXXd error, score;
  Eigen::ArrayXXi ncams;

  // `frames` rows numbered 0.., every value NaN and ncams 0.
  static Points3D Unknown(int frames, int joints);
  int num_frames() const { return static_cast<int>(fnum.size()); }
  int num_joints() const { return static_cast<int>(x.cols()); }
  Eigen::Vector3d Position(int row, int joint) const { return {x(row, joint), y(row, joint), z(row, joint)}; }
  void SetPosition(int row, int joint, const Eigen::Vector3d& p);
};

// Reads every joint of `skeleton` (columns for other joints, and Anipose's extra M_*/center_*
// columns, are ignored; a column naming an unknown joint is an error). `_error`, `_ncams` and
// `_score` may be absent. Throws InputError naming file, line and column.
Points3D ReadPoints3D(const std::filesystem::path& path, const Skeleton& skeleton);
void WritePoints3D(const std::filesystem::path& path, const Points3D& points, const Skeleton& skeleton);

}  // namespace df3d
