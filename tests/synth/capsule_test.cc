// The ray-capsule intersection against a reference made by sphere tracing the capsule's distance
// function, for straight and tapered capsules in every orientation, nearly along the ray too.
#include "capsule.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

namespace df3d::synth {
namespace {

// Signed distance to the hull of the spheres at a and b: the nearest of the spheres whose
// centres and radii are interpolated along the segment (a convex function of where along it:
// ternary search).
double Distance(const RayCapsule& c, const Eigen::Vector3d& p) {
  const auto at = [&](double f) {
    return (p - (c.a() + f * (c.b() - c.a()))).norm() - (c.radius_a() + f * (c.radius_b() - c.radius_a()));
  };
  double low = 0.0, high = 1.0;
  for (int i = 0; i < 100; ++i) {
    const double m1 = low + (high - low) / 3.0, m2 = high - (high - low) / 3.0;
    if (at(m1) < at(m2)) {
      high = m2;
    } else {
      low = m1;
    }
  }
  return at(0.5 * (low + high));
}

// The reference: where the ray t d, marched by the distance, first comes within 1e-11; -1 if never.
double Trace(const RayCapsule& c, const Eigen::Vector3d& d) {
  double t = 0.0;
  for (int i = 0; i < 20000 && t < 20.0; ++i) {
    const double distance = Distance(c, t * d);
    if (distance < 1e-11) return t;
    t += distance;
  }
  return -1.0;
}

TEST(RayCapsule, MeetsTheRayWhereTheDistanceToItVanishesWithItsGradientAsNormal) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  int hits = 0, misses = 0, disagreements = 0;
  for (int k = 0; k < 600; ++k) {
    // The rig's scale: limbs of 0.1-0.6 units, 0.03-0.12 thick, 5 units from the camera.
    const Eigen::Vector3d a(0.3 * unit(rng), 0.3 * unit(rng), 5.0 + 0.3 * unit(rng));
    const Eigen::Vector3d along = k % 4 == 0 ? Eigen::Vector3d(0.01 * unit(rng), 0.01 * unit(rng), 1.0)
                                             : Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d b = a + (0.1 + 0.25 * (unit(rng) + 1.0)) * along.normalized();
    const double radius = 0.03 + 0.045 * (unit(rng) + 1.0);
    const double taper = k % 3 == 0 ? 1.0 : 0.3 + 0.35 * (unit(rng) + 1.0);
    const RayCapsule capsule(a, b, radius, radius * taper);
    const Eigen::Vector3d aim = a + 0.5 * (unit(rng) + 1.0) * (b - a) +
                                1.3 * radius * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d d = aim.normalized();
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // (set by a hit)
    const double t = capsule.Intersect(d, &normal), reference = Trace(capsule, d);
    if ((t < 0.0) != (reference < 0.0)) {
      ++disagreements;  // only a ray that grazes the surface may be one of these
      continue;
    }
    if (t < 0.0) {
      ++misses;
      continue;
    }
    ++hits;
    ASSERT_NEAR(t, reference, 1e-8) << "ray " << k;
    EXPECT_NEAR(capsule.Intersect(d, nullptr), t, 0.0) << "the same without the normal";
    constexpr double h = 1e-6;
    const Eigen::Vector3d p = t * d;
    Eigen::Vector3d gradient;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(i);
      gradient[i] = Distance(capsule, p + step) - Distance(capsule, p - step);
    }
    EXPECT_LT((gradient.normalized() - normal).norm(), 1e-4) << "ray " << k;
  }
  EXPECT_GT(hits, 250);
  EXPECT_GT(misses, 50);
  EXPECT_LE(disagreements, 3) << hits << " hits, " << misses << " misses";
}

TEST(RayCapsule, NoRayEntersNearerThanItsNearestZ) {
  // NearestZ lets the renderer skip a pixel where something nearer is already drawn: no hit may
  // lie nearer, and the bound is tight (a ray at the nearest point comes within its margin).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  double closest = std::numeric_limits<double>::infinity();  // over the rays aimed at the nearest point
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d a(0.3 * unit(rng), 0.3 * unit(rng), 5.0 + 0.3 * unit(rng));
    const Eigen::Vector3d b =
        a + (0.1 + 0.25 * (unit(rng) + 1.0)) * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
    const double radius = 0.03 + 0.045 * (unit(rng) + 1.0);
    const RayCapsule capsule(a, b, radius, radius * (0.3 + 0.35 * (unit(rng) + 1.0)));
    const double nearest = capsule.NearestZ();
    for (int r = 0; r < 50; ++r) {
      const Eigen::Vector3d aim = a + 0.5 * (unit(rng) + 1.0) * (b - a) +
                                  1.2 * radius * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      const Eigen::Vector3d d = aim.normalized();
      const double t = capsule.Intersect(d, nullptr);
      if (t > 0.0) {
        ASSERT_GT(t * d.z(), nearest) << "capsule " << k << ", ray " << r;
      }
    }
    // At the end sphere nearer the camera, its point of least z.
    const bool at_a = a.z() - capsule.radius_a() < b.z() - capsule.radius_b();
    const Eigen::Vector3d tip = at_a ? Eigen::Vector3d(a - capsule.radius_a() * Eigen::Vector3d::UnitZ())
                                     : Eigen::Vector3d(b - capsule.radius_b() * Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d d = tip.normalized();
    const double t = capsule.Intersect(d, nullptr);
    if (t > 0.0) closest = std::min(closest, t * d.z() - nearest);
  }
  EXPECT_LT(closest, 1e-3);  // of a unit: the bound is not loose
}

}  // namespace
}  // namespace df3d::synth
