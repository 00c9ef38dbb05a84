// The renderer's silhouettes: every pixel whose ray meets a primitive lies in its row spans, and
// the spans are close to the primitive's image, checked against rays cast at every pixel.
#include "silhouette.h"

#include "capsule.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

namespace df3d::synth {
namespace {

// The rig's lenses: about 16,000 px at 118 mm, so that a 1 mm limb spans about 130 px.
Camera RigLikeCamera() {
  Camera camera;
  camera.width = 960;
  camera.height = 480;
  camera.intrinsics = Eigen::Vector4d(16000.0, 16100.0, 470.0, 250.0);
  return camera;
}

Eigen::Vector3d RayThrough(const Camera& camera, int x, int y) {
  return Eigen::Vector3d((x - camera.intrinsics[2]) / camera.intrinsics[0],
                         (y - camera.intrinsics[3]) / camera.intrinsics[1], 1.0)
      .normalized();
}

// Pixels hit, and pixels in the spans outside the hits, over the whole image.
struct Coverage {
  int hits = 0;
  int missed_hits = 0;  // hit but outside the spans: must be none
  int spare = 0;        // in the spans, not hit
  int rows = 0;         // rows with a hit
};

// `hit` is asked only inside `region`, which must hold the primitive's whole image.
template <typename Silhouette, typename Hit>
Coverage Compare(const Camera& camera, const Silhouette& silhouette, const cv::Rect& region, const Hit& hit) {
  const cv::Rect image(0, 0, camera.width, camera.height);
  Coverage coverage;
  for (int y = 0; y < camera.height; ++y) {
    const ColumnSpan span = silhouette.Row(y, image);
    bool row_hit = false;
    for (int x = 0; x < camera.width; ++x) {
      const bool inside = x >= span.begin && x < span.end;
      if (region.contains(cv::Point(x, y)) && hit(RayThrough(camera, x, y))) {
        row_hit = true;
        ++coverage.hits;
        if (!inside) ++coverage.missed_hits;
      } else if (inside) {
        ++coverage.spare;
      }
    }
    coverage.rows += row_hit;
  }
  return coverage;
}

// A fly's body part, about 0.1-1 mm, turned at random, near the image centre: its centre and the
// matrix that maps it onto the unit sphere.
struct BodyPart {
  Eigen::Vector3d centre;
  Eigen::Matrix3d inverse;
};
BodyPart RandomBodyPart(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::Vector3d centre(0.3 * unit(rng), 0.15 * unit(rng), 118.0 + 2.0 * unit(rng));
  const Eigen::Matrix3d turn = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  const Eigen::Vector3d semi(0.6 + 0.4 * unit(rng), 0.3 + 0.2 * unit(rng), 0.1 + 0.05 * unit(rng));
  return {centre, (turn * semi.asDiagonal()).inverse()};
}

TEST(Silhouette, EllipsoidSpansHoldEveryHitAndLittleElse) {
  const Camera camera = RigLikeCamera();
  std::mt19937 rng(3);
  for (int trial = 0; trial < 12; ++trial) {
    const auto [centre, inverse] = RandomBodyPart(rng);
    const EllipsoidSilhouette silhouette(camera, centre, inverse);
    const cv::Rect image(0, 0, camera.width, camera.height);
    const Coverage c = Compare(camera, silhouette, image, [&](const Eigen::Vector3d& d) {
      // |inverse (t d - centre)| = 1 has a root.
      const Eigen::Vector3d md = inverse * d, mc = inverse * centre;
      const double a = md.squaredNorm(), b = -2.0 * md.dot(mc), k = mc.squaredNorm() - 1.0;
      return b * b - 4.0 * a * k >= 0.0;
    });
    ASSERT_GT(c.hits, 500) << "trial " << trial;
    EXPECT_EQ(c.missed_hits, 0) << "trial " << trial;
    // Exact but for the margin: a few pixels at each end of a row.
    EXPECT_LE(c.spare, 6 * (c.rows + 2)) << "trial " << trial;
  }
}

TEST(Silhouette, EllipsoidInsideSpansHoldHitsOnlyAndNearlyAll) {
  const Camera camera = RigLikeCamera();
  std::mt19937 rng(4);
  const cv::Rect image(0, 0, camera.width, camera.height);
  for (int trial = 0; trial < 12; ++trial) {
    const auto [centre, inverse] = RandomBodyPart(rng);
    const EllipsoidSilhouette silhouette(camera, centre, inverse);
    const Eigen::Vector3d mc = inverse * centre;
    int hits = 0, inside = 0, rows = 0;
    for (int y = 0; y < camera.height; ++y) {
      const ColumnSpan span = silhouette.Inside(y, image);
      bool row_hit = false;
      for (int x = 0; x < camera.width; ++x) {
        // The ray's closest approach to the centre, in the unit sphere's coordinates.
        const Eigen::Vector3d md = inverse * RayThrough(camera, x, y);
        const double closest = (md.dot(mc) / md.squaredNorm() * md - mc).norm();
        const bool in_span = x >= span.begin && x < span.end;
        if (in_span) {
          ++inside;
          // Inside the outline, not on it (rounding cannot put it out).
          EXPECT_LT(closest, 1.0 - 1e-6) << "trial " << trial << " pixel " << x << ", " << y;
        }
        if (closest <= 1.0) ++hits, row_hit = true;
      }
      rows += row_hit;
    }
    ASSERT_GT(hits, 500) << "trial " << trial;
    // All hits but about a pixel at each end of a row.
    EXPECT_GE(inside, hits - 4 * (rows + 2)) << "trial " << trial;
  }
}

TEST(Silhouette, CapsuleSpansHoldEveryHitAndLittleElse) {
  const Camera camera = RigLikeCamera();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int spare_tapered = 0, spare_untapered = 0;
  for (int trial = 0; trial < 24; ++trial) {
    // A leg segment: 0.2-0.8 mm long, 0.02-0.07 mm thick, any direction; from the 13th on,
    // tapering to 0.3-1 of that (the hull of the two end spheres, as the renderer's capsules).
    const Eigen::Vector3d a(0.5 * unit(rng), 0.2 * unit(rng), 118.0 + unit(rng));
    const Eigen::Vector3d b = a + (0.5 + 0.3 * unit(rng)) * Eigen::Vector3d::Random().normalized();
    const double radius = 0.045 + 0.025 * unit(rng);
    const double radius_b = trial < 12 ? radius : radius * (0.65 + 0.35 * unit(rng));
    const CapsuleSilhouette silhouette(camera, a, b, radius, radius_b);
    const RayCapsule capsule(a, b, radius, radius_b);
    // Rays are cast within a wide margin around the projected ends.
    const auto pixel = [&](const Eigen::Vector3d& p) {
      return cv::Point2d(16000.0 * p.x() / p.z() + 470.0, 16100.0 * p.y() / p.z() + 250.0);
    };
    const cv::Rect region = cv::Rect(cv::Point(pixel(a)), cv::Point(pixel(b))) + cv::Size(1, 1);
    const int margin = static_cast<int>(3.0 * 16100.0 * radius / 117.0) + 10;
    const cv::Rect wide(region.x - margin, region.y - margin, region.width + 2 * margin,
                        region.height + 2 * margin);
    const Coverage c = Compare(camera, silhouette, wide,
                               [&](const Eigen::Vector3d& d) { return capsule.Intersect(d, nullptr) > 0.0; });
    ASSERT_GT(c.hits, 100) << "trial " << trial;
    EXPECT_EQ(c.missed_hits, 0) << "trial " << trial;
    // The bounding rectangles the renderer used before were several times the capsule's area.
    EXPECT_LT(c.spare, 1.5 * c.hits) << "trial " << trial;
    if (radius_b < radius) {
      // A tapered one's silhouette narrows with it: fewer spare pixels than the silhouette of
      // the untapered capsule around it.
      const CapsuleSilhouette untapered(camera, a, b, radius, radius);
      spare_tapered += c.spare;
      spare_untapered += Compare(camera, untapered, wide, [&](const Eigen::Vector3d& d) {
                           return capsule.Intersect(d, nullptr) > 0.0;
                         }).spare;
    }
  }
  EXPECT_LT(spare_tapered, 0.85 * spare_untapered);
}

TEST(Silhouette, PrimitivesBehindTheCameraHaveNoFootprint) {
  const Camera camera = RigLikeCamera();
  EXPECT_TRUE(Footprint(camera, Eigen::Vector3d(0.0, 0.0, -5.0), 1.0).empty());
  EXPECT_TRUE(Footprint(camera, Eigen::Vector3d(0.0, 0.0, 0.5), 1.0).empty());
  const cv::Rect box = Footprint(camera, Eigen::Vector3d(0.0, 0.0, 118.0), 0.5);
  EXPECT_TRUE(box.contains(cv::Point(470, 250)));
  EXPECT_NEAR(box.width, 2 * 16000.0 * 0.5 / 117.5, 8.0);
}

}  // namespace
}  // namespace df3d::synth
