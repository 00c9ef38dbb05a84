#include "df3d/synth/scene.h"

#include <cmath>
#include <random>

#include "df3d/util/error.h"

namespace df3d::synth {
namespace {

constexpr double kDegree = M_PI / 180.0;
// Where the rig is aimed: the thorax a little above the image centre, the ball below it.
const Eigen::Vector2d kAimOffsetPx(0.0, -45.0);

// Horizontal direction of the camera at `yaw_deg` as seen from the fly.
Eigen::Vector3d YawDirection(double yaw_deg) {
  return {std::sin(yaw_deg * kDegree), 0.0, -std::cos(yaw_deg * kDegree)};
}

}  // namespace

BodyFrame AnimalFrame(const Rig& rig) {
  if (!std::isfinite(rig.animal_forward_yaw_deg) || !std::isfinite(rig.animal_right_yaw_deg)) {
    ThrowInputError(
        "rig '{}' has no animal_forward_yaw_deg / animal_right_yaw_deg (needed to place the synthetic fly)",
        rig.name);
  }
  BodyFrame frame;
  frame.axes.col(0) = YawDirection(rig.animal_forward_yaw_deg);
  frame.axes.col(1) = YawDirection(rig.animal_right_yaw_deg);
  frame.axes.col(2) = Eigen::Vector3d(0.0, -1.0, 0.0);
  if (std::abs(frame.axes.col(0).dot(frame.axes.col(1))) > 1e-6) {
    ThrowInputError("rig '{}': animal_forward_yaw_deg and animal_right_yaw_deg must be 90 degrees apart",
                    rig.name);
  }
  return frame;
}

CameraGroup TrueCameras(const Rig& rig, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0xca11b7u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector2d centre =
      Eigen::Vector2d(0.5 * (rig.image_width - 1), 0.5 * (rig.image_height - 1)) + kAimOffsetPx;
  const double pixels_per_mm = rig.focal_length_px / 118.0;
  CameraGroup group;
  for (const auto& rc : rig.cameras) {
    if (!std::isfinite(rc.yaw_deg) || !std::isfinite(rc.distance_mm) || !(rig.focal_length_px > 0.0)) {
      ThrowInputError("rig '{}': camera {} needs yaw_deg and distance_mm, and the rig focal_length_px",
                      rig.name, rc.id);
    }
    const Eigen::Vector2d offset(unit(rng), unit(rng));
    group.cameras.push_back(RingCamera(
        rc.id, rig.image_width, rig.image_height, rig.focal_length_px * (1.0 + 0.01 * unit(rng)),
        rig.principal_point, rc.yaw_deg + 0.5 * unit(rng), rc.distance_mm * (1.0 + 0.01 * unit(rng)),
        unit(rng), unit(rng), centre + 0.15 * pixels_per_mm * offset));
  }
  group.metadata.push_back({"source", "\"df3d synth: the true cameras\""});
  return group;
}

CameraGroup RoughCameras(const Rig& rig, const CameraGroup& truth, std::uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x2046bu);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector2d centre =
      Eigen::Vector2d(0.5 * (rig.image_width - 1), 0.5 * (rig.image_height - 1)) + kAimOffsetPx;
  CameraGroup group;
  for (const auto& camera : truth.cameras) {
    const Eigen::Vector3d c = camera.Center();
    const double true_yaw = std::atan2(c.x(), -c.z()) / kDegree;
    group.cameras.push_back(RingCamera(camera.id, camera.width, camera.height, rig.focal_length_px,
                                       rig.principal_point, true_yaw + 5.0 * unit(rng),
                                       c.norm() * (1.0 + 0.05 * unit(rng)), 0.0, 0.0, centre));
  }
  group.metadata.push_back({"source", "\"df3d synth: the rig as measured (yaw +-5 deg, distance +-5 %)\""});
  return group;
}

Scene MakeScene(const FlyGeometry& body_geometry, const FlyModel& fly, const BodyFrame& frame) {
  Scene scene;
  scene.fly = body_geometry;
  for (auto* ellipsoids : {&scene.fly.ellipsoids, &scene.fly.wings}) {
    for (auto& e : *ellipsoids) {
      e.centre = frame.ToWorld(e.centre);
      e.axes = frame.axes * e.axes;
    }
  }
  for (auto* capsules : {&scene.fly.capsules, &scene.fly.bristles}) {
    for (auto& c : *capsules) {
      c.a = frame.ToWorld(c.a);
      c.b = frame.ToWorld(c.b);
    }
  }
  scene.ball_radius = fly.ball().radius;
  scene.ball_centre = frame.ToWorld(fly.ball().centre);
  scene.holder_edge = frame.ToWorld(fly.holder().edge);
  scene.holder_normal = frame.axes * fly.holder().normal;
  scene.holder_face = fly.holder().face;
  scene.holder_drop = fly.holder().drop;
  scene.up = frame.axes.col(2);
  scene.forward = frame.axes.col(0);
  return scene;
}

}  // namespace df3d::synth
