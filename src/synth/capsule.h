// Rays from a camera's centre against a capsule, tapered or not (a round cone): the hull of a
// sphere at each end. What does not change from pixel to pixel is computed once, when it is made.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "raster.h"

namespace df3d::synth {

class RayCapsule {
 public:
  // Ends and radii in camera coordinates (the rays start at the origin); radius_b <= radius_a.
  RayCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_a, double radius_b);

  // Where the ray t d (d a unit vector) enters the capsule: t > 0, or -1 when it does not; and
  // the surface normal there, when `normal` is not null.
  double Intersect(const Eigen::Vector3d& d, Eigen::Vector3d* normal) const;

  const Eigen::Vector3d& a() const { return a_; }
  const Eigen::Vector3d& b() const { return b_; }
  double radius_a() const { return radius_a_; }
  double radius_b() const { return radius_b_; }
  // The least depth (z) of its points, less a margin for Intersect's rounding (1e-6 of the
  // calibration's units, mm, far below what an image shows): a ray whose pixel holds a surface
  // at this depth or nearer cannot meet it in front of that surface.
  double NearestZ() const { return std::min(a_.z() - radius_a_, b_.z() - radius_b_) - 1e-6; }

 private:
  Eigen::Vector3d a_, b_;
  double radius_a_, radius_b_;
  // The hull's side is the cone that touches both spheres, of half-angle asin(sine) about the
  // axis u: a point at axial distance y from a and distance q from the axis is on it where
  // q cos = radius_a - y sine, between y_low and y_high, where it touches the spheres.
  bool sphere_only_;  // the sphere at a holds the one at b: there is no side
  Eigen::Vector3d u_;
  double sine_, cos2_, tangent_, y_low_, y_high_;
  // The rays' origin: its axial y, radius_a - sine y there, and the constant term of the cone's
  // quadratic along a ray.
  double origin_y_, reach_, qc_;
};

// Where the ray t d (d a unit vector) enters a sphere: t > 0, or +inf when it does not.
inline double EnterSphere(const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& d) {
  const double along = d.dot(centre), h = along * along - centre.squaredNorm() + radius * radius;
  if (h < 0.0) return std::numeric_limits<double>::infinity();
  const double t = along - std::sqrt(h);
  return t > 0.0 ? t : std::numeric_limits<double>::infinity();
}

inline RayCapsule::RayCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_a,
                              double radius_b)
    : a_(a), b_(b), radius_a_(radius_a), radius_b_(radius_b) {
  const Eigen::Vector3d axis = b - a;
  const double length = axis.norm(), shrink = radius_a - radius_b;
  sphere_only_ = length <= shrink;
  u_ = sphere_only_ ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(axis / length);
  sine_ = sphere_only_ ? 0.0 : shrink / length;
  cos2_ = 1.0 - sine_ * sine_;
  tangent_ = sine_ / std::sqrt(cos2_);
  y_low_ = radius_a * sine_;
  y_high_ = length + radius_b * sine_;
  origin_y_ = -a.dot(u_);
  reach_ = radius_a - sine_ * origin_y_;
  qc_ = cos2_ * (a.squaredNorm() - origin_y_ * origin_y_) - reach_ * reach_;
}

// (Always inline: it is called per pixel, where GCC would otherwise keep it a call.)
[[gnu::always_inline]] inline double RayCapsule::Intersect(const Eigen::Vector3d& d,
                                                           Eigen::Vector3d* normal) const {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  double best = kNone;
  bool entered = false;
  const double du = d.dot(u_);
  if (!sphere_only_) {
    // The cone along the ray: A t^2 + 2 B t + C = 0. Its nearer crossing wins where both are
    // on the side.
    const double qa = cos2_ - du * du;
    const double qb = cos2_ * (-a_.dot(d) - origin_y_ * du) + sine_ * du * reach_;
    const double h = qb * qb - qa * qc_;
    // A ray that never crosses the cone's surface misses the spheres inside it too (from a
    // camera outside them).
    if (h < 0.0) return -1.0;
    if (qa != 0.0) {
      const double root = std::sqrt(h);
      const double inverse_qa = 1.0 / qa;  // (one division, not two)
      const double t0 = (-qb - root) * inverse_qa, t1 = (-qb + root) * inverse_qa;
      const double near = std::min(t0, t1), far = std::max(t0, t1);
      for (const double t : {far, near}) {
        const double y = origin_y_ + t * du;
        if (t > 0.0 && y >= y_low_ && y <= y_high_) best = t;
      }
      entered = best == near && qa > 0.0;
    }
  }
  // Where the ray first crosses the cone, when that is on the side, it enters the hull (which the
  // solid cone holds); otherwise it may enter through a sphere first.
  int sphere = -1;  // 0: a's, 1: b's
  if (!entered) {
    const double ta = EnterSphere(a_, radius_a_, d), tb = EnterSphere(b_, radius_b_, d);
    if (ta < best) best = ta, sphere = 0;
    if (tb < best) best = tb, sphere = 1;
  }
  if (best == kNone) return -1.0;
  if (normal == nullptr) return best;
  if (sphere == 0) {
    *normal = (best * d - a_) / radius_a_;
  } else if (sphere == 1) {
    *normal = (best * d - b_) / radius_b_;
  } else {
    // From the centre of the sphere (of the radius interpolated along the axis) that touches the
    // cone there.
    const Eigen::Vector3d p = best * d - a_;
    const double y = origin_y_ + best * du, q = std::sqrt(std::max(0.0, p.squaredNorm() - y * y));
    *normal = Unit(p - (y - q * tangent_) * u_);
  }
  return best;
}

}  // namespace df3d::synth
