#include "df3d/geometry/ring.h"

#include <cmath>
#include <string>

#include "df3d/util/error.h"

namespace df3d {
namespace {

constexpr double kDegree = M_PI / 180.0;

}  // namespace

Camera RingCamera(int id, int width, int height, double focal, const Eigen::Vector2d& principal_point,
                  double yaw_deg, double distance, double tilt_deg, double roll_deg,
                  const Eigen::Vector2d& origin_pixel) {
  Camera camera;
  camera.id = id;
  camera.name = std::to_string(id);
  camera.width = width;
  camera.height = height;
  camera.intrinsics = {focal, focal, principal_point.x(), principal_point.y()};
  const Eigen::Matrix3d rotation = RodriguesToMatrix(Eigen::Vector3d::UnitZ() * roll_deg * kDegree) *
                                   RodriguesToMatrix(Eigen::Vector3d::UnitX() * tilt_deg * kDegree) *
                                   RodriguesToMatrix(Eigen::Vector3d::UnitY() * yaw_deg * kDegree);
  camera.rotation = MatrixToRodrigues(rotation);
  // The origin's camera coordinates are t: choose them so that it projects to origin_pixel.
  camera.translation = {distance * (origin_pixel.x() - principal_point.x()) / focal,
                        distance * (origin_pixel.y() - principal_point.y()) / focal, distance};
  return camera;
}

CameraGroup NominalCameras(const Rig& rig) {
  if (!(rig.focal_length_px > 0.0)) {
    ThrowInputError("rig '{}' has no focal_length_px: needed for a calibration from the rig", rig.name);
  }
  const Eigen::Vector2d centre(0.5 * (rig.image_width - 1), 0.5 * (rig.image_height - 1));
  CameraGroup group;
  for (const RigCamera& rc : rig.cameras) {
    if (!std::isfinite(rc.yaw_deg) || !(rc.distance_mm > 0.0)) {
      ThrowInputError("rig '{}': camera {} needs yaw_deg and distance_mm for a calibration from the rig",
                      rig.name, rc.id);
    }
    group.cameras.push_back(RingCamera(rc.id, rig.image_width, rig.image_height, rig.focal_length_px,
                                       rig.principal_point, rc.yaw_deg, rc.distance_mm, 0.0, 0.0, centre));
  }
  group.metadata.push_back({"source", "\"df3d: the nominal ring of rig " + rig.name + "\""});
  return group;
}

}  // namespace df3d
