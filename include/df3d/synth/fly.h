// A kinematic Drosophila: body, head, abdomen and six legs with a real fly's proportions.
//
// Body frame: x forward, y toward the fly's right side (the side of the R joints), z up (a
// left-handed frame); millimetres, origin at the centre of the thorax.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace df3d::synth {

// Legs in skeleton order.
enum Leg { kRF = 0, kRM, kRH, kLF, kLM, kLH, kNumLegs };

// Joint angles of one leg, degrees. The leg lies in a vertical plane turned about the body's
// vertical axis by `yaw`; the other angles are in that plane.
struct LegAngles {
  double yaw = 0.0;      // protraction (+, towards the head) about the vertical axis
  double coxa = -60.0;   // coxa's elevation from horizontal (negative: pointing down)
  double femur = 80.0;   // coxa-femur flexion
  double tibia = -95.0;  // femur-tibia flexion
  double tarsus = 25.0;  // tibia-tarsus flexion
};

struct FlyPose {
  std::array<LegAngles, kNumLegs> legs;
  double head_pitch = 0.0;  // degrees, nose down positive
  double head_yaw = 0.0;    // degrees, towards the left side (-y) positive
  // Degrees, tip up positive: the abdomen's axis half way along (it bends down 32 degrees from
  // the waist to the tip). A tethered fly's abdomen hangs down behind the thorax: -35 puts the
  // stripes within 0.08 units of where the sample's triangulate (bench/synth_stance.py).
  double abdomen_pitch = -35.0;
};

// A fly standing on the ball.
FlyPose StandingPose();

// What the renderer draws: ellipsoids and capsules in the body frame.
enum class Part { kThorax, kHead, kEye, kAbdomen, kLeg, kAntenna, kWing, kBristle };

struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Matrix3d axes;  // columns: the three semi-axes
  Part part;
  double albedo;  // 0..1 brightness under the rig's infrared light
};

// A capsule, or a tapered one (a round cone): the hull of a sphere at a and a smaller one at b.
struct Capsule {
  Eigen::Vector3d a, b;
  double radius;  // at a
  Part part;
  double albedo;
  double opacity = 1.0;  // at its core; 1 hides what is behind (a leg is translucent at its rims)
  double taper = 1.0;    // the radius at b over the radius at a, in (0, 1]
  // Consecutive capsules of the same limb (>= 0; -1: none) are drawn as one translucent body,
  // so that where two of them overlap, at a joint, their rims do not add up.
  int limb = -1;
  // A tarsus: its five tarsomeres show, the joints between them darker.
  bool tarsomeres = false;
  // A broad lobe (a coxa, an antenna): its grey and opacity fall off from its middle to its
  // outline gradually, not only near the outline as a thin segment's do.
  bool lobe = false;
};

struct FlyGeometry {
  std::vector<Ellipsoid> ellipsoids;
  std::vector<Capsule> capsules;
  // Translucent sheets (the folded wings): blended over what is behind them, so they hide
  // nothing and take no part in the depth test.
  std::vector<Ellipsoid> wings;
  // Bristles: hairs too thin to hide anything, drawn where nothing is in front of them but
  // taking no part in the depth test either.
  std::vector<Capsule> bristles;
};

// Sizes of one fly in the units of DeepFly3D's calibrations (its "millimetres"): the leg segments
// are the medians triangulated from the real sample with its calibration, and the body is in
// proportion. A fly measured in these units is about 1.5 times its size in millimetres, so that
// at the rig's nominal 16,000 px and 118 units it images as large as in the recordings; the body
// is a little larger still (1.7), as large as the sample's fly images.
struct FlyDimensions {
  double scale = 1.7;  // body size, relative to the proportions in fly.cc
  // Per leg (F, M, H): coxa, femur, tibia, tarsus lengths.
  std::array<std::array<double, 4>, 3> segments = {
      {{0.52, 0.95, 0.77, 0.86}, {0.39, 1.12, 1.03, 1.13}, {0.38, 1.12, 1.06, 1.17}}};
  // Body-coxa attachment of the right leg of each pair (the left is its mirror image).
  // Heights as the sample's detections place the body_coxa joints (bench/synth_realism.py), on
  // the thorax's side. The sample's triangulate 0.2-0.35 nearer the midline (bench/synth_stance.py),
  // where these would lie inside the thorax and be hidden in every camera.
  std::array<Eigen::Vector3d, 3> attachments = {Eigen::Vector3d(0.51, 0.565, 0.06),
                                                Eigen::Vector3d(0.14, 0.59, -0.14),
                                                Eigen::Vector3d(-0.20, 0.51, -0.25)};
  // Base direction of each leg pair's plane, degrees from lateral towards the head.
  std::array<double, 3> base_yaw = {78.0, 8.0, -53.0};
};

// The treadmill ball, body frame.
struct Ball {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 9.0;  // units of the calibration, as the sample's ball images
};

// The tether holder above the fly, as this fly is mounted under it, body frame: a plate whose
// underside passes just below the top of the thorax, tilted a few degrees from level, with a
// clear front part that comes down ahead of the face.
struct Holder {
  Eigen::Vector3d edge = Eigen::Vector3d::Zero();     // where its lower edge passes over the thorax
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // its underside's normal, pointing up
  double face = 0.0;  // how far ahead of `edge` the front part comes down, over the face (units)
  double drop = 0.0;  // how far below `edge` the front part's rim reaches (units)
};

class FlyModel {
 public:
  // An average fly with a few % of variation between seeds, left and right mirror images.
  explicit FlyModel(std::uint64_t seed);

  const FlyDimensions& dimensions() const { return dimensions_; }

  // The 38 keypoints of DeepFly3D's skeleton, by name (see configs/skeleton_fly.toml).
  std::vector<std::pair<std::string, Eigen::Vector3d>> Keypoints(const FlyPose& pose) const;
  // Where the legs' joints are: per leg, body_coxa .. tarsus_tip.
  std::array<std::array<Eigen::Vector3d, 5>, kNumLegs> LegJoints(const FlyPose& pose) const;
  FlyGeometry Geometry(const FlyPose& pose) const;
  // The pose with each tarsus that would reach into the ball raised onto its surface (the
  // least extra tarsus flexion that does), as a real tarsus stays on the ball in stance, and
  // the abdomen likewise (the least extra pitch) where its tip would droop into it. The
  // behaviours' swings and drifts know nothing of the ball.
  FlyPose OnBall(FlyPose pose) const;

  // The ball the fly stands on, as high as the standing tarsi let it be: they all rest on its
  // shoulders, 0.06-0.15 units above its surface (the lowest 0.06), as the sample's do.
  const Ball& ball() const { return ball_; }
  // The holder: rolled within 4 and pitched within 3 degrees of level (seed), as no two flies are
  // mounted alike (the sample's edge tilts by a few degrees in its oblique views).
  const Holder& holder() const { return holder_; }

 private:
  // One leg's joints, body_coxa .. tarsus_tip.
  std::array<Eigen::Vector3d, 5> LegChain(int leg, const LegAngles& angles) const;

  FlyDimensions dimensions_;
  Ball ball_;
  Holder holder_;
};

}  // namespace df3d::synth
