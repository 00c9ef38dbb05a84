#include "silhouette.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace df3d::synth {
namespace {

// A sphere's projected centre and the half sizes of a rectangle around it that holds its image
// (two pixels of margin); none when it reaches behind the camera.
struct SphereImage {
  double u, v, half_width, half_height;
};

std::optional<SphereImage> ImageOfSphere(const Camera& camera, const Eigen::Vector3d& centre, double radius) {
  if (centre.z() - radius <= 1e-6) return std::nullopt;
  const double fx = camera.intrinsics[0], fy = camera.intrinsics[1];
  const double near = centre.z() - radius;
  return SphereImage{fx * centre.x() / centre.z() + camera.intrinsics[2],
                     fy * centre.y() / centre.z() + camera.intrinsics[3],
                     fx * (radius + std::abs(centre.x()) * radius / near) / near + 2.0,
                     fy * (radius + std::abs(centre.y()) * radius / near) / near + 2.0};
}

// Columns [lo, hi] (real) to whole columns, a pixel of margin, clipped to the box.
ColumnSpan ToColumns(double lo, double hi, const cv::Rect& box) {
  if (!(lo <= hi)) return {};
  const double first = std::max<double>(box.x, std::floor(lo) - 1.0);
  const double last = std::min<double>(box.x + box.width, std::ceil(hi) + 2.0);
  if (first >= last) return {};
  return {static_cast<int>(first), static_cast<int>(last)};
}

// The x with lo <= slope x + offset <= hi, as an interval (empty: lo > hi).
struct Interval {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  bool Empty() const { return lo > hi; }
  void Hull(const Interval& other) {
    if (other.Empty()) return;
    lo = std::min(lo, other.lo);
    hi = std::max(hi, other.hi);
  }
};

Interval Between(double slope, double offset, double lo, double hi) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (std::abs(slope) < 1e-12) return offset >= lo && offset <= hi ? Interval{-kInf, kInf} : Interval{};
  const double x0 = (lo - offset) / slope, x1 = (hi - offset) / slope;
  return {std::min(x0, x1), std::max(x0, x1)};
}

Interval Intersect(const Interval& a, const Interval& b) {
  return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)};
}

// Row y of the disc of `radius` around c.
Interval DiscRow(const Eigen::Vector2d& c, double radius, double y) {
  const double dy = y - c.y();
  if (dy * dy > radius * radius) return {};
  const double half = std::sqrt(radius * radius - dy * dy);
  return {c.x() - half, c.x() + half};
}

}  // namespace

cv::Rect Footprint(const Camera& camera, const Eigen::Vector3d& centre, double radius) {
  const std::optional<SphereImage> s = ImageOfSphere(camera, centre, radius);
  if (!s) return {};
  const int x0 = std::max(0, static_cast<int>(std::floor(s->u - s->half_width)));
  const int y0 = std::max(0, static_cast<int>(std::floor(s->v - s->half_height)));
  const int x1 = std::min(camera.width, static_cast<int>(std::ceil(s->u + s->half_width)) + 1);
  const int y1 = std::min(camera.height, static_cast<int>(std::ceil(s->v + s->half_height)) + 1);
  if (x1 <= x0 || y1 <= y0) return {};
  return {x0, y0, x1 - x0, y1 - y0};
}

EllipsoidSilhouette::EllipsoidSilhouette(const Camera& camera, const Eigen::Vector3d& centre,
                                         const Eigen::Matrix3d& inverse)
    : fx_(camera.intrinsics[0]),
      fy_(camera.intrinsics[1]),
      cx_(camera.intrinsics[2]),
      cy_(camera.intrinsics[3]) {
  // The ray t d meets it where |t M d - M c|^2 = 1 has a root: (Md.Mc)^2 - |Md|^2 (|Mc|^2 - 1) >= 0.
  const Eigen::Vector3d mc = inverse * centre;
  const Eigen::Vector3d w = inverse.transpose() * mc;
  form_ = w * w.transpose() - (mc.squaredNorm() - 1.0) * (inverse.transpose() * inverse);
}

bool EllipsoidSilhouette::Outline(int y, double* lo, double* hi) const {
  const double v = (y - cy_) / fy_;
  // In u = (x - cx) / fx: a u^2 + b u + c >= 0.
  const double a = form_(0, 0);
  const double b = 2.0 * (form_(0, 1) * v + form_(0, 2));
  const double c = form_(1, 1) * v * v + 2.0 * form_(1, 2) * v + form_(2, 2);
  if (a >= 0.0) return false;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return false;
  const double root = std::sqrt(disc);
  const double u0 = (-b + root) / (2.0 * a), u1 = (-b - root) / (2.0 * a);
  *lo = cx_ + fx_ * std::min(u0, u1);
  *hi = cx_ + fx_ * std::max(u0, u1);
  return true;
}

ColumnSpan EllipsoidSilhouette::Row(int y, const cv::Rect& box) const {
  if (form_(0, 0) >= 0.0) return ToColumns(box.x, box.x + box.width, box);  // not a bounded silhouette
  double lo, hi;
  return Outline(y, &lo, &hi) ? ToColumns(lo, hi, box) : ColumnSpan{};
}

ColumnSpan EllipsoidSilhouette::Inside(int y, const cv::Rect& box) const {
  double lo, hi;
  if (!Outline(y, &lo, &hi)) return {};
  // (Clipped before the conversion: an outline may reach far beyond the image.)
  const double first = std::max<double>(box.x, std::ceil(lo) + 1.0);
  const double last = std::min<double>(box.x + box.width, std::floor(hi));  // exclusive
  return first < last ? ColumnSpan{static_cast<int>(first), static_cast<int>(last)} : ColumnSpan{};
}

CapsuleSilhouette::CapsuleSilhouette(const Camera& camera, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     double radius_a, double radius_b) {
  const std::optional<SphereImage> sa = ImageOfSphere(camera, a, radius_a);
  const std::optional<SphereImage> sb = ImageOfSphere(camera, b, radius_b);
  bounded_ = sa && sb;
  if (!bounded_) return;
  a_ = {sa->u, sa->v};
  b_ = {sb->u, sb->v};
  // A point c + e of an end sphere (|e| <= r) projects within r (z + |c_xy|) / (z (z - r)) of
  // the projection of c (normalised coordinates, z = c.z): half a pixel of margin on top (the
  // columns take one or two more).
  const double f = std::max(camera.intrinsics[0], camera.intrinsics[1]);
  const auto image_radius = [&](const Eigen::Vector3d& c, double r) {
    return f * r * (c.z() + c.head<2>().norm()) / (c.z() * (c.z() - r)) + 0.5;
  };
  radius_a_px_ = image_radius(a, radius_a);
  radius_b_px_ = image_radius(b, radius_b);
}

ColumnSpan CapsuleSilhouette::Row(int y, const cv::Rect& box) const {
  if (!bounded_) return ToColumns(box.x, box.x + box.width, box);
  // The hull of the two end discs: the discs, and the band between their outer tangents.
  const double ra = radius_a_px_, rb = radius_b_px_;
  Interval row = DiscRow(a_, ra, y);
  row.Hull(DiscRow(b_, rb, y));
  const Eigen::Vector2d axis = b_ - a_;
  const double length = axis.norm();
  if (length > std::abs(ra - rb) + 1e-9) {  // else one disc holds the other
    // In coordinates along the axis (s, from a) and across it (q), both linear in x - a.x: the
    // tangents are q cos + s sin = +-ra (sin = (ra - rb) / length); they touch the discs at
    // s = ra sin and length + rb sin, between which (and the axis' ends) the band lies.
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const Eigen::Vector2d along = axis / length;
    const double sine = (ra - rb) / length, cosine = std::sqrt(1.0 - sine * sine);
    const double dy = y - a_.y();
    // s = along.x X + along.y dy, q = -along.y X + along.x dy, X = x - a.x.
    Interval band =
        Between(along.x(), along.y() * dy, std::min(0.0, ra * sine), length + std::max(0.0, rb * sine));
    for (const double side : {1.0, -1.0}) {
      band = Intersect(band, Between(-side * along.y() * cosine + along.x() * sine,
                                     (side * along.x() * cosine + along.y() * sine) * dy, -kInf, ra));
    }
    if (!band.Empty()) row.Hull({band.lo + a_.x(), band.hi + a_.x()});
  }
  return ToColumns(row.lo, row.hi, box);
}

}  // namespace df3d::synth
