// The synthetic rig: where the fly sits in the world, the true and the roughly measured cameras,
// and the scene the renderer draws.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "df3d/geometry/camera.h"
#include "df3d/geometry/rig.h"
#include "df3d/geometry/ring.h"
#include "df3d/synth/fly.h"

namespace df3d::synth {

// The fly's body frame in the world (origin at the thorax, world y pointing down as in
// DeepFly3D's calibrations): forward towards the rig's animal_forward_yaw_deg, right side towards
// animal_right_yaw_deg, up = -y.
struct BodyFrame {
  Eigen::Matrix3d axes;  // columns: body x, y, z in world coordinates
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& body) const { return axes * body; }
};

// Throws InputError if the rig lacks the animal's orientation or a camera's yaw or distance.
BodyFrame AnimalFrame(const Rig& rig);

// The cameras as they are: the rig's ring with small errors of a real mount (tilt and roll
// within 1 degree, the fly up to 0.15 mm off the image centre, focal length within 1 %).
CameraGroup TrueCameras(const Rig& rig, std::uint64_t seed);

// The rig as a user measures it: each camera's yaw within 5 degrees and distance within 5 % of
// the true one, focal length and principal point as the manufacturer states, aimed at the fly.
CameraGroup RoughCameras(const Rig& rig, const CameraGroup& truth, std::uint64_t seed);

// Everything the renderer draws, in world coordinates.
struct Scene {
  FlyGeometry fly;
  Eigen::Vector3d ball_centre;
  double ball_radius = 0.0;
  // The lower edge of the tether holder above the thorax and its underside's normal (up), the
  // world's up direction and the direction the fly faces.
  Eigen::Vector3d holder_edge;
  Eigen::Vector3d holder_normal;
  double holder_face = 0.0;  // as Holder's face and drop
  double holder_drop = 0.0;
  Eigen::Vector3d up;
  Eigen::Vector3d forward;
};

Scene MakeScene(const FlyGeometry& body_geometry, const FlyModel& fly, const BodyFrame& frame);

}  // namespace df3d::synth
