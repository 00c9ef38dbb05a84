// A ring of cameras around the animal, as read from configs/rig_*.toml.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "df3d/geometry/skeleton.h"

namespace df3d {

struct RigCamera {
  // Camera id: the c of camera_{c}_img_{i}.jpg and cam_{c} in calibration files.
  int id = 0;
  // Serial number, for df3d capture; empty if not assigned.
  std::string serial;
  // Flipped horizontally before the 2D network.
  bool mirrored = false;
  // Names of the skeleton's limbs this camera sees.
  std::vector<std::string> sees;
  // Nominal direction around the vertical axis through the animal, degrees (NaN: unknown).
  double yaw_deg = std::numeric_limits<double>::quiet_NaN();
  // Nominal distance from the animal, millimetres (NaN: unknown).
  double distance_mm = std::numeric_limits<double>::quiet_NaN();
};

struct Rig {
  std::string name;
  // File of the skeleton this rig films, as the rig file names it.
  std::string skeleton_file;
  // Image size of every camera, pixels.
  int image_width = 0;
  int image_height = 0;
  // Frame rate of recordings, Hz.
  double fps = 100.0;
  // Nominal intrinsics, for calibrations started from the rig description.
  double focal_length_px = 0.0;
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  // Which way the animal faces and where its right side (the R joints) is, as yaw angles of the
  // ring (degrees, same convention as the cameras' yaw_deg); NaN if not given.
  double animal_forward_yaw_deg = std::numeric_limits<double>::quiet_NaN();
  double animal_right_yaw_deg = std::numeric_limits<double>::quiet_NaN();
  // Cameras, ids ascending.
  std::vector<RigCamera> cameras;

  int num_cameras() const { return static_cast<int>(cameras.size()); }
  std::vector<int> CameraIds() const;
  // Position of camera `id` in `cameras`, or -1.
  int CameraIndex(int id) const;
};

// visible(c, j): camera index c (rig order) sees joint j, from each camera's `sees` limbs.
using VisibilityMask = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic>;

// Throws InputError if a camera names a limb the skeleton does not have.
VisibilityMask ComputeVisibility(const Rig& rig, const Skeleton& skeleton);

}  // namespace df3d
