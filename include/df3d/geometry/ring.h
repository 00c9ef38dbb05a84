// Cameras on a ring around the animal, from a rig's nominal geometry: where a rough
// calibration starts when no calibration file is at hand.
#pragma once

#include <Eigen/Core>

#include "df3d/geometry/camera.h"
#include "df3d/geometry/rig.h"

namespace df3d {

// A camera on the ring looking at the world origin: yaw about the vertical axis (world y points
// down, as in DeepFly3D's calibrations: the camera sits at distance * (sin yaw, 0, -cos yaw)),
// distance, tilt and roll in degrees, and the pixel the origin projects to.
Camera RingCamera(int id, int width, int height, double focal, const Eigen::Vector2d& principal_point,
                  double yaw_deg, double distance, double tilt_deg, double roll_deg,
                  const Eigen::Vector2d& origin_pixel);

// Every camera of the rig at its nominal yaw_deg and distance_mm, with the rig's focal length
// and principal point, level, the origin (the animal) at the image centre. Throws InputError
// naming the rig and camera if a camera lacks yaw_deg or distance_mm, or the rig its focal length.
CameraGroup NominalCameras(const Rig& rig);

}  // namespace df3d
