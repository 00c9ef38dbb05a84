#include "df3d/synth/fly.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace df3d::synth {
namespace {

constexpr double kDegree = M_PI / 180.0;
constexpr std::array<const char*, 6> kLegNames = {"RF", "RM", "RH", "LF", "LM", "LH"};
constexpr std::array<const char*, 5> kJointNames = {"body_coxa", "coxa_femur", "femur_tibia", "tibia_tarsus",
                                                    "tarsus_tip"};
// Segment radii (coxa, femur, tibia, tarsus) at their proximal and distal ends, millimetres,
// times the body scale. The femur, a club thickest a third of the way down (below; the coxa's
// end, as thick, covers its narrower start), tapers most towards the knee, as in the sample,
// where the legs' widths at half their peak grey over the background are 24-28 px for femora,
// 14-20 for tibiae and 12-14 for tarsi (bench/RESULTS.md, "synth: how close").
constexpr std::array<double, 4> kRadii = {0.072, 0.058, 0.040, 0.031};
constexpr std::array<double, 4> kDistalRadii = {0.068, 0.048, 0.034, 0.026};
// The femur is thickest this far along it, with this radius (times the body scale).
constexpr double kFemurSwell = 0.35;
constexpr double kFemurThickest = 0.068;
// Their albedos: the thin distal segments are dimmer, as in the sample, whose femora, tibiae and
// tarsi peak at grey 146, 129 and 91 half way along (bench/RESULTS.md, "synth: how close").
constexpr std::array<double, 4> kLegAlbedo = {0.60, 0.58, 0.49, 0.40};
// The front legs' coxae are paler still: the sample's brightest parts (around them grey 171 of
// 255, the middle and hind legs' 149; bench/synth_realism.py, "the coxae"; ours 171 and 150).
constexpr double kFrontCoxaAlbedo = 0.76;
// And thicker: broad lobes under the head, narrowing to the trochanter (in the sample's side
// views ~50 px across at the body, by eye; at the other coxae's radii ~30), proximal and distal
// radii as kRadii's. Drawn as lobes (Capsule::lobe), they round off from their middles: drawn as
// the thin segments are, flat to near their outlines, they read as pale slabs. No thicker at the
// body: a joint counts as seen through 0.18 units of surface (synth.cc), and at 0.115 the coxa's
// own surface hid its body-coxa joint from every camera.
constexpr std::array<double, 2> kFrontCoxaRadii = {0.10, 0.07};

Eigen::Matrix3d Rotation(const Eigen::Vector3d& axis, double degrees) {
  return Eigen::AngleAxisd(degrees * kDegree, axis.normalized()).toRotationMatrix();
}

// Head and abdomen pivots, body frame. The head sits deep in the thorax's front, where the
// sample's antennae triangulate (bench/synth_stance.py: 1.34 forward of the coxae's centre).
const Eigen::Vector3d kNeck(0.46, 0.0, 0.05);
const Eigen::Vector3d kWaist(-0.35, 0.0, -0.07);

// Body parts that both the keypoints and the geometry need, in the body frame.
Eigen::Matrix3d HeadRotation(const FlyPose& pose) {
  return Rotation(Eigen::Vector3d::UnitZ(), -pose.head_yaw) *
         Rotation(Eigen::Vector3d::UnitY(), pose.head_pitch);
}

// A point of the head given in head coordinates (origin at the neck, scaled).
Eigen::Vector3d OnHead(const FlyPose& pose, double scale, const Eigen::Vector3d& p) {
  return kNeck * scale + HeadRotation(pose) * (p * scale);
}

// The abdomen's segments (tergites), front to back, in units of the body scale: the centre's
// distance behind the waist along the abdomen's axis, and the half length, width and height.
// Each overlaps the next a little, which notches the outline between them; the abdomen is widest
// at its second and third segments and narrows towards its blunt tip, as the sample's does
// (bench/synth_vs_real.png).
struct AbdomenSegment {
  double along, half_length, half_width, half_height;
};
constexpr std::array<AbdomenSegment, 6> kAbdomenSegments = {{{0.10, 0.34, 0.42, 0.38},
                                                             {0.29, 0.33, 0.45, 0.40},
                                                             {0.48, 0.32, 0.44, 0.38},
                                                             {0.67, 0.30, 0.40, 0.33},
                                                             {0.86, 0.27, 0.36, 0.25},
                                                             {1.00, 0.17, 0.26, 0.17}}};
// The axis bends down this much from the waist to the tip (degrees, not 0); the pose's
// abdomen_pitch is its direction half way.
constexpr double kAbdomenBend = -32.0;
static_assert(kAbdomenBend != 0.0, "Abdomen() divides by the bend");
// Where a stripe keypoint lies on its segment: on the dark band near the segment's back edge
// (in the segment's unit coordinates, +1 its front; render.cc darkens x from -0.58 to -0.02) and
// how far up the side (degrees): near the top, just inside the dorsal outline of a side view,
// where the sample's detections are as grey (median 55-76 in cameras 1 and 5, 73-99 in 0 and 6;
// these 55-91). The sample's triangulate nearer the midline still: 0.04-0.06 from it, these 0.18-0.21.
constexpr double kStripeAlong = -0.25;
constexpr double kStripeElevation = 72.0;
// The segments the three stripe keypoints lie on.
constexpr std::array<int, 3> kStripeSegments = {0, 2, 4};

// The abdomen's segments in the body frame: each an ellipsoid on the bent axis, turned with it,
// so that changing abdomen_pitch turns the whole abdomen rigidly about the waist. The axis is an
// arc: its pitch changes at a constant rate along it, so that a point's distance `along` from
// the waist integrates (-cos, sin) of the pitch in closed form.
std::vector<Ellipsoid> Abdomen(const FlyPose& pose, double scale) {
  const double start = (pose.abdomen_pitch - 0.5 * kAbdomenBend * kAbdomenSegments.back().along) * kDegree;
  const double rate = kAbdomenBend * kDegree;  // radians per unit along
  std::vector<Ellipsoid> segments;
  for (const AbdomenSegment& segment : kAbdomenSegments) {
    const double pitch = start + rate * segment.along;
    const Eigen::Vector3d on_axis(-(std::sin(pitch) - std::sin(start)) / rate, 0.0,
                                  -(std::cos(pitch) - std::cos(start)) / rate);
    const Eigen::Matrix3d turn = Rotation(Eigen::Vector3d::UnitY(), pitch / kDegree);
    const Eigen::Matrix3d size =
        Eigen::Vector3d(segment.half_length, segment.half_width, segment.half_height).asDiagonal() * scale;
    segments.push_back({kWaist * scale + on_axis * scale, turn * size, Part::kAbdomen, 0.60});
  }
  return segments;
}

// The distance from a point outside an ellipsoid to its surface (whose axes must be
// orthogonal): the closest point is x_i = a_i^2 y_i / (t + a_i^2) in the ellipsoid's frame, with
// t >= 0 the root of sum_i (a_i y_i / (t + a_i^2))^2 = 1, which is convex and decreasing in t, so
// that Newton's method from t = 0 converges to it from below.
double DistanceToEllipsoid(const Ellipsoid& e, const Eigen::Vector3d& point) {
  const Eigen::Array3d semi = e.axes.colwise().norm().transpose().array();
  const Eigen::Array3d y = (e.axes.colwise().normalized().transpose() * (point - e.centre)).array();
  const Eigen::Array3d semi2 = semi * semi;
  double t = 0.0;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Array3d q = semi * y / (t + semi2);
    const double f = q.square().sum() - 1.0;
    if (f < 1e-12) break;
    t += f / (2.0 * (q.square() / (t + semi2)).sum());
  }
  return (semi2 * y / (t + semi2) - y).matrix().norm();
}

// How far the nearest surface point of the ellipsoids lies outside the ball.
double BallClearance(const std::vector<Ellipsoid>& ellipsoids, const Ball& ball) {
  double nearest = std::numeric_limits<double>::infinity();
  for (const Ellipsoid& e : ellipsoids)
    nearest = std::min(nearest, DistanceToEllipsoid(e, ball.centre) - ball.radius);
  return nearest;
}

// The antenna's base and tip, head coordinates; y = +1 right, -1 left. The tips splay out to
// the eyes' inner edges, as the sample's do (0.31 from the midline).
Eigen::Vector3d AntennaBase(double y) { return {0.39, 0.09 * y, 0.08}; }
Eigen::Vector3d AntennaTip(double y) { return {0.44, 0.18 * y, 0.10}; }

// `count` bristles of `length` on an ellipsoid from its top down to `lowest` (the unit sphere's
// height; -0.3: a third below the middle), each leaning backwards from the surface normal and
// bending further back towards its tip (two segments; `bend`, how far back the tip half turns: 0
// as far as the base half), thin and tapering; the same pattern on every fly, as a fly's
// bristles are. They are scattered (a golden angle spiral, each place moved by a fixed
// pseudo-random amount), not in rows.
void AddBristles(const Ellipsoid& part, int count, double length, double bend, double lowest,
                 std::vector<Capsule>* bristles) {
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const Eigen::Matrix3d normals = part.axes.inverse().transpose();
  // A fixed pseudo-random number in [0, 1) per bristle and use.
  const auto jitter = [](int k, double salt) {
    const double v = std::sin(12.9898 * k + 78.233 * salt) * 43758.5453;
    return v - std::floor(v);
  };
  for (int k = 0; k < count; ++k) {
    const double z = std::clamp(1.0 - (1.0 - lowest) * (k + jitter(k, 1.0)) / count, lowest, 0.999);
    const double ring = std::sqrt(1.0 - z * z);
    const double angle = golden * k + 0.8 * (jitter(k, 2.0) - 0.5);
    const Eigen::Vector3d unit(ring * std::cos(angle), ring * std::sin(angle), z);
    const Eigen::Vector3d base = part.centre + part.axes * unit;
    const Eigen::Vector3d normal = (normals * unit).normalized();
    const Eigen::Vector3d rising = (normal - 1.0 * Eigen::Vector3d::UnitX()).normalized();
    const Eigen::Vector3d bent = (normal - (1.0 + bend) * Eigen::Vector3d::UnitX()).normalized();
    const double half = 0.5 * length * (0.6 + 0.4 * jitter(k, 3.0));  // lengths differ
    const double radius = 0.028 * length;
    const Eigen::Vector3d middle = base + half * rising;
    // Dark against the body, as the recordings' bristles are, and faint against the background;
    // 70 % opaque, thinner than a pixel (the renderer draws them by the share they cover).
    bristles->push_back({base, middle, radius, Part::kBristle, 0.30, 0.7, 0.7});
    bristles->push_back({middle, middle + half * bent, 0.7 * radius, Part::kBristle, 0.30, 0.7, 0.4});
  }
}

}  // namespace

// The stance of the sample: the planar legs nearest to its triangulated joints, in least squares
// (`bench/synth_stance.py --fit`), the middle coxa held pointing down enough to leave the thorax
// and the front tarsus 10 degrees higher, so that all six tips meet the ball alike. The coxae
// point down, the femora out and up, the tibiae steeply down, the tarsi on the ball's shoulders.
FlyPose StandingPose() {
  FlyPose pose;
  const std::array<LegAngles, 3> pairs = {LegAngles{0.0, -100.0, 95.0, -49.0, 22.0},
                                          LegAngles{0.0, -100.0, 140.0, -126.0, 50.0},
                                          LegAngles{0.0, -111.0, 155.0, -126.0, 54.0}};
  for (int leg = 0; leg < kNumLegs; ++leg) pose.legs[leg] = pairs[leg % 3];
  return pose;
}

FlyModel::FlyModel(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double variation = 1.0 + 0.03 * std::clamp(normal(rng), -2.0, 2.0);
  dimensions_.scale *= variation;
  for (auto& pair : dimensions_.segments) {
    for (auto& length : pair) length *= variation * (1.0 + 0.02 * std::clamp(normal(rng), -2.0, 2.0));
  }
  for (auto& attachment : dimensions_.attachments) attachment *= variation;
  // The ball, centred a little behind the thorax, as high as it can be with every standing
  // tarsus tip kClearance above it: a tip in the ball, however little, would be hidden from the
  // cameras that see it at a grazing angle.
  constexpr double kClearance = 0.06;
  const double r = ball_.radius + kClearance;
  ball_.centre = Eigen::Vector3d(-0.15, 0.0, std::numeric_limits<double>::infinity());
  for (const auto& leg : LegJoints(StandingPose())) {
    const Eigen::Vector3d d = leg[4] - ball_.centre;
    ball_.centre.z() =
        std::min(ball_.centre.z(), leg[4].z() - std::sqrt(r * r - d.x() * d.x() - d.y() * d.y()));
  }
  std::uniform_real_distribution<double> tilt(-1.0, 1.0);
  const double roll = 4.0 * tilt(rng), pitch = 3.0 * tilt(rng);
  holder_.edge = Eigen::Vector3d(0.1, 0.0, 0.46 * dimensions_.scale);
  holder_.normal = Rotation(Eigen::Vector3d::UnitX(), roll) * Rotation(Eigen::Vector3d::UnitY(), pitch) *
                   Eigen::Vector3d::UnitZ();
  // The front part comes down over the head's front at rest (its centre 0.18 ahead of the neck,
  // half as long as 0.22), behind which the head hides its step; its rim reaches about as low as
  // the eyes' middle (the sample's side views).
  holder_.face = (kNeck.x() + 0.30) * dimensions_.scale - holder_.edge.x();
  holder_.drop = 0.45 * dimensions_.scale * (1.0 + 0.15 * tilt(rng));
}

FlyPose FlyModel::OnBall(FlyPose pose) const {
  constexpr double kLowest = 0.01;  // clearance of a raised tip above the ball's surface
  // Finds the least of `most` degrees added to `angle` that leaves clearance() >= kLowest.
  const auto raise = [&](double& angle, double most, const auto& clearance) {
    if (clearance(angle) >= kLowest) return;
    double low = 0.0, high = most;  // bisection on the added angle
    for (int k = 0; k < 30; ++k)
      (clearance(angle + 0.5 * (low + high)) >= kLowest ? high : low) = 0.5 * (low + high);
    angle += high;
  };
  for (int leg = 0; leg < kNumLegs; ++leg) {
    raise(pose.legs[leg].tarsus, 60.0, [&](double tarsus) {
      LegAngles angles = pose.legs[leg];
      angles.tarsus = tarsus;
      return (LegChain(leg, angles)[4] - ball_.centre).norm() - ball_.radius;
    });
  }
  // The abdomen's tip, drooping onto the ball, rests on it.
  raise(pose.abdomen_pitch, 20.0, [&](double pitch) {
    FlyPose raised = pose;
    raised.abdomen_pitch = pitch;
    return BallClearance(Abdomen(raised, dimensions_.scale), ball_);
  });
  return pose;
}

std::array<Eigen::Vector3d, 5> FlyModel::LegChain(int leg, const LegAngles& a) const {
  const int pair = leg % 3;
  const double side = leg < 3 ? 1.0 : -1.0;  // right: +y
  Eigen::Vector3d attachment = dimensions_.attachments[pair];
  attachment.y() *= side;
  // Outward horizontal direction of the leg plane, turned towards the head by base + yaw.
  const double yaw = (dimensions_.base_yaw[pair] + a.yaw) * kDegree;
  const Eigen::Vector3d out(std::sin(yaw), side * std::cos(yaw), 0.0);
  const Eigen::Vector3d up(0.0, 0.0, 1.0);
  const std::array<double, 4> flex = {a.coxa, a.femur, a.tibia, a.tarsus};
  std::array<Eigen::Vector3d, 5> joints;
  joints[0] = attachment;
  double elevation = 0.0;
  for (int s = 0; s < 4; ++s) {
    elevation += flex[s] * kDegree;
    const Eigen::Vector3d direction = std::cos(elevation) * out + std::sin(elevation) * up;
    joints[s + 1] = joints[s] + dimensions_.segments[pair][s] * direction;
  }
  return joints;
}

std::array<std::array<Eigen::Vector3d, 5>, kNumLegs> FlyModel::LegJoints(const FlyPose& pose) const {
  std::array<std::array<Eigen::Vector3d, 5>, kNumLegs> legs;
  for (int leg = 0; leg < kNumLegs; ++leg) legs[leg] = LegChain(leg, pose.legs[leg]);
  return legs;
}

std::vector<std::pair<std::string, Eigen::Vector3d>> FlyModel::Keypoints(const FlyPose& pose) const {
  std::vector<std::pair<std::string, Eigen::Vector3d>> points;
  const auto legs = LegJoints(pose);
  const double s = dimensions_.scale;
  const std::vector<Ellipsoid> abdomen = Abdomen(pose, s);
  for (int side = 0; side < 2; ++side) {
    const double y = side == 0 ? 1.0 : -1.0;
    const std::string prefix = side == 0 ? "R" : "L";
    for (int leg = 0; leg < 3; ++leg) {
      for (int j = 0; j < 5; ++j) {
        points.emplace_back(std::string(kLegNames[side * 3 + leg]) + "_" + kJointNames[j],
                            legs[side * 3 + leg][j]);
      }
    }
    points.emplace_back(prefix + "_antenna", OnHead(pose, s, AntennaTip(y)));
    // Stripes: on the dark bands of three segments, up the side of the abdomen.
    for (int k = 0; k < 3; ++k) {
      const Ellipsoid& segment = abdomen[kStripeSegments[k]];
      const double ring = std::sqrt(1.0 - kStripeAlong * kStripeAlong);
      const Eigen::Vector3d unit(kStripeAlong, y * ring * std::cos(kStripeElevation * kDegree),
                                 ring * std::sin(kStripeElevation * kDegree));
      points.emplace_back(prefix + "_stripe_" + std::to_string(k + 1), segment.centre + segment.axes * unit);
    }
  }
  return points;
}

// The arista: the feathery bristle on each antenna's last segment, from `base` along `along`
// for `length`, with short branches to either side in the plane of `along` and `across`,
// leaning towards its tip (the sample's oblique views show it as a fine fan ahead of the face).
void AddArista(const Eigen::Vector3d& base, const Eigen::Vector3d& along, const Eigen::Vector3d& across,
               double length, std::vector<Capsule>* bristles) {
  constexpr int kBranches = 12;
  const double radius = 0.012 * length;
  bristles->push_back({base, base + length * along, radius, Part::kBristle, 0.30, 0.6, 0.5});
  for (int k = 0; k < kBranches; ++k) {
    // Unevenly spaced, of uneven lengths, as hairs are (a fixed pattern).
    const double jitter = std::sin(7.31 * k) * 0.5;
    const double at = (0.2 + 0.75 * (k + 0.4 * jitter) / (kBranches - 1.0)) * length;
    const double side = k % 2 == 0 ? 1.0 : -1.0;
    const Eigen::Vector3d from = base + at * along;
    const Eigen::Vector3d to =
        from + (0.14 + 0.05 * jitter) * length * (0.8 * along + side * across).normalized();
    bristles->push_back({from, to, 0.7 * radius, Part::kBristle, 0.30, 0.5, 0.5});
  }
}

FlyGeometry FlyModel::Geometry(const FlyPose& pose) const {
  FlyGeometry g;
  const double s = dimensions_.scale;
  const auto diagonal = [s](double a, double b, double c) -> Eigen::Matrix3d {
    return Eigen::Vector3d(a * s, b * s, c * s).asDiagonal();
  };
  const Ellipsoid thorax{Eigen::Vector3d(0.10, 0.0, 0.05) * s, diagonal(0.55, 0.42, 0.45), Part::kThorax,
                         0.62};
  g.ellipsoids.push_back(thorax);
  const Eigen::Matrix3d head = HeadRotation(pose);
  const auto on_head = [&](const Eigen::Vector3d& p) { return OnHead(pose, s, p); };
  // The head: short from front to back, as tall as it is wide, and as wide as the thorax with its
  // eyes, which cover most of its sides and bulge out at its upper corners, level with the top of
  // the thorax (the sample's front and oblique views). It reaches up to the holder, as the
  // sample's does (no black gap between them in the side views; in the front view the holder's
  // edge cuts the head's top flat), the antennae half way down its front. Its back reaches into
  // the thorax's front, leaving no notch between them above the neck in the side views (the
  // sample's show none; 0.06 shorter behind, it left a dark V there, under the holder).
  const Ellipsoid head_shape{on_head({0.15, 0.0, 0.07}), head * diagonal(0.25, 0.34, 0.34), Part::kHead,
                             0.60};
  g.ellipsoids.push_back(head_shape);
  // The proboscis, folded under the head: a small blunt lobe below its front, pointing down and
  // forward, most of it tucked in (the sample's side views show a little of it below the eyes,
  // the front view below the face; no knob as wide as the face, nor a round one standing out).
  g.ellipsoids.push_back({on_head({0.22, 0.0, -0.25}),
                          head * Rotation(Eigen::Vector3d::UnitY(), 35.0) * diagonal(0.12, 0.08, 0.075),
                          Part::kHead, 0.58});
  for (const double y : {1.0, -1.0}) {
    g.ellipsoids.push_back(
        {on_head({0.17, 0.25 * y, 0.14}), head * diagonal(0.17, 0.18, 0.28), Part::kEye, 0.62});
    // The antenna: its second segment out to the keypoint, and from there its third hanging
    // down in front of the face, a blunt lobe (the sample's front view shows two below the eyes'
    // inner corners; its side views a dim bulge ahead of the face), both about as grey as the
    // head and rounded off as lobes (drawn as the legs are, they showed a dark outline over the
    // face); and the arista.
    g.capsules.push_back({.a = on_head(AntennaBase(y)),
                          .b = on_head(AntennaTip(y)),
                          .radius = 0.036 * s,
                          .part = Part::kAntenna,
                          .albedo = 0.56,
                          .lobe = true});
    g.capsules.push_back({.a = on_head(AntennaTip(y)),
                          .b = on_head(AntennaTip(y) + Eigen::Vector3d(-0.03, -0.02 * y, -0.13)),
                          .radius = 0.045 * s,
                          .part = Part::kAntenna,
                          .albedo = 0.56,
                          .taper = 0.75,
                          .lobe = true});
    AddArista(on_head(AntennaTip(y)), head * Eigen::Vector3d(0.9, 0.3 * y, 0.25).normalized(),
              head * Eigen::Vector3d(-0.25, 0.0, 0.9).normalized(), 0.30 * s, &g.bristles);
  }
  const std::vector<Ellipsoid> abdomen = Abdomen(pose, s);
  g.ellipsoids.insert(g.ellipsoids.end(), abdomen.begin(), abdomen.end());
  // The wings, folded flat over the abdomen's back side by side from its front to near its tip,
  // turned down with its fifth segment, so that their tips lie on its bent back instead of
  // standing out behind it (the sample's side views show no wing beyond the abdomen's outline).
  const Ellipsoid &third = abdomen[2], &fifth = abdomen[4];
  const Eigen::Matrix3d turn = fifth.axes * fifth.axes.colwise().norm().cwiseInverse().asDiagonal();
  const Eigen::Vector3d size = third.axes.colwise().norm();
  for (const double y : {1.0, -1.0}) {
    const Eigen::Vector3d centre = third.centre + third.axes * Eigen::Vector3d(0.3, 0.30 * y, 0.85);
    g.wings.push_back(
        {centre, turn * size.cwiseProduct(Eigen::Vector3d(1.3, 0.48, 0.10)).asDiagonal(), Part::kWing, 0.62});
  }
  // The thorax's bristles are few long, nearly straight macrochaetae (the sample's side views
  // show a dozen or so, none curling); the head's and abdomen's shorter hair bends back.
  AddBristles(thorax, 14, 0.36 * s, 0.3, -0.3, &g.bristles);
  // The head's only on its top, between and behind the eyes (the sample's front view shows them
  // fanning up from there; the face is bare).
  AddBristles(head_shape, 12, 0.22 * s, 1.5, 0.3, &g.bristles);
  for (const Ellipsoid& segment : abdomen) AddBristles(segment, 10, 0.06 * s, 1.5, -0.3, &g.bristles);
  const auto legs = LegJoints(pose);
  for (std::size_t l = 0; l < legs.size(); ++l) {
    const bool front = l % 3 == 0;  // legs in kLegNames' order: RF RM RH LF LM LH
    // A capsule of limb l from its thick end a (radius r_a) to b (radius r_b).
    const auto add = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r_a, double r_b,
                         int seg) {
      // The coxae, thick and pale against the thorax, let more of it show through.
      const double albedo = seg == 0 && front ? kFrontCoxaAlbedo : kLegAlbedo[seg];
      g.capsules.push_back({a, b, r_a * s, Part::kLeg, albedo, seg == 0 ? 0.85 : 1.0, r_b / r_a,
                            static_cast<int>(l), seg == 3, seg == 0 && front});
    };
    for (int seg = 0; seg < 4; ++seg) {
      const Eigen::Vector3d &from = legs[l][seg], &to = legs[l][seg + 1];
      if (seg != 1) {
        const bool front_coxa = seg == 0 && front;
        add(from, to, front_coxa ? kFrontCoxaRadii[0] : kRadii[seg],
            front_coxa ? kFrontCoxaRadii[1] : kDistalRadii[seg], seg);
        continue;
      }
      // The femur is a club: it swells from the trochanter to its thickest a third of the way
      // down and tapers from there to the knee (two capsules, each from its thick end).
      const Eigen::Vector3d thickest = from + kFemurSwell * (to - from);
      add(thickest, from, kFemurThickest, kRadii[seg], seg);
      add(thickest, to, kFemurThickest, kDistalRadii[seg], seg);
    }
  }
  return g;
}

}  // namespace df3d::synth
