// The fly's kinematics and behaviours, without rendering.
#include "df3d/synth/behaviour.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>

#include "df3d/synth/fly.h"
#include "df3d/util/error.h"

namespace df3d::synth {
namespace {

double LegLength(const std::array<Eigen::Vector3d, 5>& leg) {
  double length = 0.0;
  for (int k = 0; k < 4; ++k) length += (leg[k + 1] - leg[k]).norm();
  return length;
}

TEST(FlyModel, RealSizesMirrorSymmetryAndRigidBones) {
  const FlyModel fly(3);
  // The body as large as the sample's fly images (FlyDimensions), a few % between flies.
  EXPECT_NEAR(fly.dimensions().scale, 1.7, 0.1);
  const auto standing = fly.LegJoints(StandingPose());
  for (int leg = 0; leg < 3; ++leg) {
    const double length = LegLength(standing[leg]);
    EXPECT_GT(length, 2.3);
    EXPECT_LT(length, 4.5);
    // Left is the mirror image of right (y -> -y).
    for (int k = 0; k < 5; ++k) {
      const Eigen::Vector3d right = standing[leg][k], left = standing[leg + 3][k];
      EXPECT_NEAR(right.x(), left.x(), 1e-12);
      EXPECT_NEAR(right.y(), -left.y(), 1e-12);
      EXPECT_NEAR(right.z(), left.z(), 1e-12);
    }
  }
  // Bones keep their length whatever the pose.
  const auto poses = GeneratePoses(PlanBehaviour(Behaviour::kForward, 50, 100.0, 1), 100.0, 1);
  for (const auto& pose : poses) {
    const auto legs = fly.LegJoints(pose);
    for (int leg = 0; leg < kNumLegs; ++leg) {
      for (int k = 0; k < 4; ++k) {
        EXPECT_NEAR((legs[leg][k + 1] - legs[leg][k]).norm(), fly.dimensions().segments[leg % 3][k], 1e-12);
      }
    }
  }
  // Standing, every tarsus tip rests on the ball's shoulders: just above its surface (inside,
  // it would be hidden at grazing angles), well below its top and far out from the midline,
  // so that the ball fills the space under the legs as in the recordings.
  const Ball& ball = fly.ball();
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Eigen::Vector3d tip = standing[leg][4];
    EXPECT_GT((tip - ball.centre).norm(), ball.radius + 0.02) << "leg " << leg;
    EXPECT_LT((tip - ball.centre).norm(), ball.radius + 0.15) << "leg " << leg;
    EXPECT_GT(std::abs(tip.y()), 0.9) << "leg " << leg;
  }
  EXPECT_GT(ball.centre.z() + ball.radius, standing[kRM][4].z() + 0.15);
}

TEST(FlyModel, SeedsGiveDifferentFliesAndTheSameSeedTheSameFly) {
  EXPECT_EQ(FlyModel(5).dimensions().segments, FlyModel(5).dimensions().segments);
  EXPECT_NE(FlyModel(5).dimensions().segments, FlyModel(6).dimensions().segments);
  EXPECT_EQ(FlyModel(5).Keypoints(StandingPose()).size(), 38u);
}

// How far the nearest of `part`'s surface points, 7.5 degrees apart, lies outside the ball
// (negative: inside).
double BallClearance(const FlyModel& fly, const FlyPose& pose, Part part) {
  double nearest = 1e9;
  for (const Ellipsoid& e : fly.Geometry(pose).ellipsoids) {
    if (e.part != part) continue;
    for (int i = 0; i <= 24; ++i) {
      for (int k = 0; k < 48; ++k) {
        const double polar = M_PI * i / 24, azimuth = 2.0 * M_PI * k / 48;
        const Eigen::Vector3d unit(std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth),
                                   std::cos(polar));
        nearest =
            std::min(nearest, (e.centre + e.axes * unit - fly.ball().centre).norm() - fly.ball().radius);
      }
    }
  }
  return nearest;
}

TEST(FlyModel, TheAbdomenIsSegmentedNarrowsToItsTipAndClearsTheBall) {
  const FlyModel fly(3);
  std::vector<Ellipsoid> segments;
  for (const Ellipsoid& e : fly.Geometry(StandingPose()).ellipsoids) {
    if (e.part == Part::kAbdomen) segments.push_back(e);
  }
  ASSERT_GE(segments.size(), 5u);
  // Front to back, each segment behind and below the one before; the last, at the tip, much
  // narrower than the widest.
  double widest = 0.0;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    widest = std::max(widest, segments[k].axes.col(1).norm());
    if (k == 0) continue;
    EXPECT_LT(segments[k].centre.x(), segments[k - 1].centre.x()) << "segment " << k;
    EXPECT_LT(segments[k].centre.z(), segments[k - 1].centre.z()) << "segment " << k;
  }
  EXPECT_LT(segments.back().axes.col(1).norm(), 0.6 * widest);
  // Each stripe keypoint lies on a segment's surface, from front to back and downwards.
  std::vector<Eigen::Vector3d> stripes;
  for (const auto& [name, p] : fly.Keypoints(StandingPose())) {
    if (name.rfind("R_stripe_", 0) != 0) continue;
    stripes.push_back(p);
    double nearest = 1e9;
    for (const Ellipsoid& e : segments)
      nearest = std::min(nearest, std::abs((e.axes.inverse() * (p - e.centre)).norm() - 1.0));
    EXPECT_LT(nearest, 1e-9) << name;
  }
  ASSERT_EQ(stripes.size(), 3u);
  for (int k = 1; k < 3; ++k) {
    EXPECT_LT(stripes[k].x(), stripes[k - 1].x() - 0.3);
    EXPECT_LT(stripes[k].z(), stripes[k - 1].z());
  }
  // Standing, the tapered tip is clear of the ball. Where the slow drift lowers it into the
  // ball, OnBall raises it onto the surface, and leaves it alone elsewhere.
  EXPECT_GT(BallClearance(fly, StandingPose(), Part::kAbdomen), 0.05);
  const FlyModel drooping(21);  // a fly whose trial drifts the tip up to 0.06 into the ball
  int raised = 0;
  for (const FlyPose& generated : GeneratePoses(PlanTrial("MDN", -1, 100.0, 21), 100.0, 21)) {
    const FlyPose pose = drooping.OnBall(generated);
    const double clearance = BallClearance(drooping, generated, Part::kAbdomen);
    raised += clearance < 0.0;
    if (clearance > 0.02) {  // clear, with room for the two samplings of the surface to differ
      EXPECT_EQ(pose.abdomen_pitch, generated.abdomen_pitch);
    }
    EXPECT_GT(BallClearance(drooping, pose, Part::kAbdomen), 0.0);
  }
  EXPECT_GT(raised, 0) << "the drift alone lowers the tip into the ball";
}

// The radius of a limb's segments at a point of their axis: the largest of those of its
// capsules whose axis passes through it (0 for none).
double LimbRadiusAt(const std::vector<Capsule>& capsules, int limb, const Eigen::Vector3d& p) {
  double radius = 0.0;
  for (const Capsule& c : capsules) {
    if (c.limb != limb) continue;
    const Eigen::Vector3d axis = c.b - c.a;
    const double along = (p - c.a).dot(axis) / axis.squaredNorm();
    if (along < 0.0 || along > 1.0 || (c.a + along * axis - p).norm() > 1e-9) continue;
    radius = std::max(radius, c.radius * (1.0 - (1.0 - c.taper) * along));
  }
  return radius;
}

TEST(FlyModel, TheFemurIsAClubThickestAThirdOfTheWayDown) {
  // As the sample's femora: swelling from the trochanter, then tapering to the knee, which is
  // much thinner than the swelling.
  const FlyModel fly(3);
  const FlyGeometry geometry = fly.Geometry(StandingPose());
  const auto legs = fly.LegJoints(StandingPose());
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const Eigen::Vector3d hip = legs[leg][1], knee = legs[leg][2];
    for (const Capsule& c : geometry.capsules) {
      if (c.limb != leg) continue;
      EXPECT_GT(c.taper, 0.0) << "leg " << leg << ": each capsule from its thick end";
      EXPECT_LE(c.taper, 1.0) << "leg " << leg << ": each capsule from its thick end";
    }
    const auto radius = [&](double f) {
      return LimbRadiusAt(geometry.capsules, leg, hip + f * (knee - hip));
    };
    for (double f = 0.05; f < 0.3; f += 0.05)
      EXPECT_LT(radius(f), radius(f + 0.05)) << "leg " << leg << " at " << f;
    for (double f = 0.4; f < 0.95; f += 0.05)
      EXPECT_GT(radius(f), radius(f + 0.05)) << "leg " << leg << " at " << f;
    EXPECT_GT(radius(0.35), 1.1 * radius(0.02)) << "leg " << leg;
    EXPECT_GT(radius(0.35), 1.3 * radius(0.98)) << "leg " << leg;
  }
}

TEST(FlyModel, TheFoldedWingsLieWithinTheBodysSideOutline) {
  // Seen from the side (the body frame's x-z plane), every point of a wing's back half lies
  // within the outline of an abdominal segment: none stands out behind or above the abdomen,
  // which bends down towards its tip. (Its front end bridges the waist, as a wing's base on the
  // thorax does.)
  for (const std::uint64_t seed : {3u, 8u}) {
    const FlyModel fly(seed);
    for (const double pitch : {-6.0, 0.0, 6.0}) {
      FlyPose pose = StandingPose();
      pose.abdomen_pitch += pitch;
      const FlyGeometry geometry = fly.Geometry(pose);
      ASSERT_EQ(geometry.wings.size(), 2u);
      // Whether a point of the x-z plane lies within an ellipsoid's side view: its projection
      // M u, |u| <= 1, holds q where q^T (M M^T)^-1 q <= 1.
      const auto within = [&](const Eigen::Vector2d& q) {
        for (const Ellipsoid& e : geometry.ellipsoids) {
          if (e.part != Part::kAbdomen) continue;
          Eigen::Matrix<double, 2, 3> m;
          m << e.axes.row(0), e.axes.row(2);
          const Eigen::Vector2d d = q - Eigen::Vector2d(e.centre.x(), e.centre.z());
          if (d.dot((m * m.transpose()).inverse() * d) <= 1.0) return true;
        }
        return false;
      };
      for (const Ellipsoid& wing : geometry.wings) {
        // The wing's own side view, thickness included: the ellipse L (cos, sin), L L^T = M M^T.
        Eigen::Matrix<double, 2, 3> m;
        m << wing.axes.row(0), wing.axes.row(2);
        const Eigen::Matrix2d l = (m * m.transpose()).llt().matrixL();
        const Eigen::Vector2d centre(wing.centre.x(), wing.centre.z());
        const Eigen::Vector2d forward = Eigen::Vector2d(wing.axes(0, 0), wing.axes(2, 0)).normalized();
        int behind = 0;
        for (int k = 0; k < 144; ++k) {
          const double a = 2.0 * M_PI * k / 144;
          const Eigen::Vector2d q = centre + l * Eigen::Vector2d(std::cos(a), std::sin(a));
          if ((q - centre).dot(forward) >= 0.0) continue;
          ++behind;
          EXPECT_TRUE(within(q)) << "fly " << seed << ", pitch " << pitch << ": (" << q.x() << ", " << q.y()
                                 << ")";
        }
        EXPECT_GT(behind, 50);
      }
    }
  }
}

TEST(FlyModel, TheThoraxBearsAFewNearlyStraightBristles) {
  // Its macrochaetae: a dozen or so, each bending less than 25 degrees between its two halves;
  // the head's shorter hair bends back further.
  const FlyModel fly(3);
  const FlyGeometry geometry = fly.Geometry(StandingPose());
  const auto on = [&](Part part, const Eigen::Vector3d& p) {
    for (const Ellipsoid& e : geometry.ellipsoids)
      if (e.part == part && std::abs((e.axes.inverse() * (p - e.centre)).norm() - 1.0) < 1e-9) return true;
    return false;
  };
  const auto bend = [](const Capsule& base, const Capsule& tip) {
    return std::acos((base.b - base.a).normalized().dot((tip.b - tip.a).normalized())) * 180.0 / M_PI;
  };
  int thorax = 0, head = 0;
  double head_bend = 0.0;
  const std::vector<Capsule>& b = geometry.bristles;
  for (std::size_t k = 0; k + 1 < b.size(); ++k) {
    if ((b[k].b - b[k + 1].a).norm() > 1e-12) continue;  // not a base half and its tip half
    if (on(Part::kThorax, b[k].a)) {
      ++thorax;
      EXPECT_LT(bend(b[k], b[k + 1]), 25.0) << "thorax bristle " << thorax;
    } else if (on(Part::kHead, b[k].a)) {
      ++head, head_bend += bend(b[k], b[k + 1]);
    }
  }
  EXPECT_GE(thorax, 10);
  EXPECT_LE(thorax, 20);
  ASSERT_GT(head, 0);
  EXPECT_GT(head_bend / head, 25.0);
}

TEST(FlyModel, TheAntennaeHangBeforeABareFace) {
  // The head's bristles stand on its top only (the sample's front view shows them fanning up
  // between the eyes; its face is bare), and each antenna's last segment hangs down from the
  // antenna keypoint in front of the face, as the sample's front view shows two lobes below the
  // eyes' inner corners.
  const FlyModel fly(3);
  const FlyPose pose = StandingPose();
  const FlyGeometry geometry = fly.Geometry(pose);
  const Ellipsoid* head = nullptr;
  for (const Ellipsoid& e : geometry.ellipsoids)
    if (e.part == Part::kHead && (head == nullptr || e.axes.determinant() > head->axes.determinant()))
      head = &e;
  ASSERT_NE(head, nullptr);
  const Eigen::Matrix3d to_unit = head->axes.inverse();
  int on_head = 0;
  for (const Capsule& b : geometry.bristles) {
    const Eigen::Vector3d unit = to_unit * (b.a - head->centre);
    if (std::abs(unit.norm() - 1.0) > 1e-9) continue;
    ++on_head;
    EXPECT_GT(unit.z(), 0.25) << "a head bristle at height " << unit.z();
  }
  EXPECT_GE(on_head, 10);
  std::map<std::string, Eigen::Vector3d> at;
  for (const auto& [name, p] : fly.Keypoints(pose)) at[name] = p;
  for (const std::string side : {"R", "L"}) {
    const Eigen::Vector3d& tip = at.at(side + "_antenna");
    double lowest = tip.z();
    for (const Capsule& c : geometry.capsules)
      if (c.part == Part::kAntenna && (c.a - tip).norm() < 1e-9) lowest = std::min(lowest, c.b.z());
    const double hangs = (tip.z() - lowest) / fly.dimensions().scale;
    EXPECT_GT(hangs, 0.1) << side << " antenna";
    EXPECT_LT(hangs, 0.2) << side << " antenna";
  }
}

// Dominant frequency of a signal (Hz) by counting upward mean crossings.
double CrossingFrequency(const std::vector<double>& x, double fps) {
  double mean = 0.0;
  for (const double v : x) mean += v / x.size();
  int crossings = 0;
  for (std::size_t i = 1; i < x.size(); ++i) crossings += x[i - 1] < mean && x[i] >= mean;
  return crossings * fps / x.size();
}

TEST(Behaviour, ForwardWalkingIsATripodGaitAtEightToTwelveHertz) {
  const auto bouts = PlanBehaviour(Behaviour::kForward, 200, 100.0, 4);
  ASSERT_EQ(bouts.size(), 1u);
  EXPECT_GE(bouts[0].frequency_hz, 8.0);
  EXPECT_LE(bouts[0].frequency_hz, 12.0);
  const auto poses = GeneratePoses(bouts, 100.0, 4);
  std::vector<double> rf, lf, lm;
  for (const auto& pose : poses) {
    rf.push_back(pose.legs[kRF].yaw);
    lf.push_back(pose.legs[kLF].yaw);
    lm.push_back(pose.legs[kLM].yaw);
  }
  EXPECT_NEAR(CrossingFrequency(rf, 100.0), bouts[0].frequency_hz, 1.0);
  // RF and LM swing together, RF and LF in antiphase.
  double same = 0.0, opposite = 0.0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    same += rf[i] * lm[i];
    opposite += rf[i] * lf[i];
  }
  EXPECT_GT(same, 0.0);
  EXPECT_LT(opposite, 0.0);
}

TEST(Behaviour, WalkingTarsiStayOnTheBallAndLiftOffItInSwing) {
  // In stance a tip slides over the ball's surface; in swing it rises clear of it. A tip in the
  // ball would be hidden from the cameras that see it at a grazing angle: the swings and drifts
  // reach up to 0.16 into it, and OnBall raises those tarsi, and only those, onto it.
  const FlyModel fly(7);
  const auto clearance = [&](const FlyPose& pose, int leg) {
    return (fly.LegJoints(pose)[leg][4] - fly.ball().centre).norm() - fly.ball().radius;
  };
  for (const auto behaviour : {Behaviour::kForward, Behaviour::kBackward}) {
    std::array<double, kNumLegs> lowest, highest;
    lowest.fill(1e9);
    highest.fill(-1e9);
    int raised = 0;
    for (const FlyPose& generated : GeneratePoses({Bout{0, 200, behaviour, 10.0, false}}, 100.0, 7)) {
      const FlyPose pose = fly.OnBall(generated);
      for (int leg = 0; leg < kNumLegs; ++leg) {
        const bool clear = clearance(generated, leg) >= 0.01;
        EXPECT_EQ(pose.legs[leg].tarsus == generated.legs[leg].tarsus, clear) << "leg " << leg;
        raised += !clear;
        lowest[leg] = std::min(lowest[leg], clearance(pose, leg));
        highest[leg] = std::max(highest[leg], clearance(pose, leg));
      }
    }
    EXPECT_GT(raised, 0) << "the behaviours alone reach into the ball";
    for (int leg = 0; leg < kNumLegs; ++leg) {
      EXPECT_GT(lowest[leg], 0.0) << "leg " << leg;
      EXPECT_LT(lowest[leg], 0.1) << "leg " << leg << ": never touches the ball";
      EXPECT_GT(highest[leg], 0.15) << "leg " << leg << ": never lifts";
    }
  }
}

TEST(Behaviour, BackwardWalkingReversesTheStance) {
  // In stance the leg moves backward when walking forward (yaw decreasing), forward when
  // walking backward; compare the yaw velocity while the leg is down (no lift).
  for (const auto behaviour : {Behaviour::kForward, Behaviour::kBackward}) {
    const auto poses = GeneratePoses({Bout{0, 100, behaviour, 10.0, false}}, 100.0, 1);
    double stance_velocity = 0.0;
    for (std::size_t i = 1; i < poses.size(); ++i) {
      const bool stance = std::abs(poses[i].legs[kRM].tibia - StandingPose().legs[kRM].tibia) < 4.0;
      if (stance) stance_velocity += poses[i].legs[kRM].yaw - poses[i - 1].legs[kRM].yaw;
    }
    if (behaviour == Behaviour::kForward) {
      EXPECT_LT(stance_velocity, 0.0);
    } else {
      EXPECT_GT(stance_velocity, 0.0);
    }
  }
}

TEST(Behaviour, GroomingRaisesTheFrontLegsToTheHead) {
  const FlyModel fly(1);
  const auto poses = GeneratePoses(PlanBehaviour(Behaviour::kGroom, 100, 100.0, 2), 100.0, 2);
  Eigen::Vector3d antenna = Eigen::Vector3d::Zero();
  for (const auto& [name, p] : fly.Keypoints(poses[50])) {
    if (name == "R_antenna") antenna = p;
  }
  const auto grooming = fly.LegJoints(poses[50]);
  const auto standing = fly.LegJoints(StandingPose());
  // The tibia-tarsus joint of the front leg sweeps the antenna, far above where it stands.
  EXPECT_LT((grooming[kRF][3] - antenna).norm(), 0.7);
  EXPECT_GT(grooming[kRF][3].z(), standing[kRF][3].z() + 0.6);
  // The middle legs keep standing.
  EXPECT_LT((grooming[kRM][4] - standing[kRM][4]).norm(), 0.25);
}

TEST(Behaviour, OptogeneticTrialFollowsTheGenotype) {
  for (const auto& [genotype, expected] : std::vector<std::pair<std::string, Behaviour>>{
           {"MDN", Behaviour::kBackward}, {"aDN", Behaviour::kGroom}, {"control", Behaviour::kForward}}) {
    const auto labels = LabelFrames(PlanTrial(genotype, -1, 100.0, 9));
    ASSERT_EQ(labels.size(), 900u) << "2 s + 5 s + 2 s at 100 fps";
    for (int f = 0; f < 900; ++f) {
      const bool stimulated = f >= 200 && f < 700;
      EXPECT_EQ(labels[f].stimulation, stimulated) << f;
      if (stimulated) {
        EXPECT_EQ(labels[f].behaviour, expected) << genotype << " frame " << f;
      }
    }
  }
  EXPECT_THROW(PlanTrial("wildtype", -1, 100.0, 1), InputError);
}

TEST(Behaviour, TransitionsAreSmooth) {
  const std::vector<Bout> bouts = {{0, 50, Behaviour::kRest, 0.0, false},
                                   {50, 50, Behaviour::kGroom, 6.0, false}};
  const auto poses = GeneratePoses(bouts, 100.0, 3);
  double worst = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    worst = std::max(worst, std::abs(poses[i].legs[kRF].yaw - poses[i - 1].legs[kRF].yaw));
  }
  EXPECT_LT(worst, 15.0) << "no jump of the front leg between rest and grooming";
}

}  // namespace
}  // namespace df3d::synth
