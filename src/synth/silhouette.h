// Where in an image a primitive of the synthetic fly can appear: the pixel rectangle of a sphere,
// and for each row the columns an ellipsoid or a capsule may cover. The renderer casts rays only
// there; both are supersets of the pixels whose rays meet the primitive.
#pragma once

#include <Eigen/Core>
#include <opencv2/core/types.hpp>

#include "df3d/geometry/camera.h"

namespace df3d::synth {

// Columns [begin, end) of one row; empty when begin >= end.
struct ColumnSpan {
  int begin = 0;
  int end = 0;
};

// Pixel rectangle covered by a sphere (camera coordinates), clipped to the image; empty when
// the sphere reaches behind the camera. Synthetic cameras have no distortion.
cv::Rect Footprint(const Camera& camera, const Eigen::Vector3d& centre, double radius);

// The silhouette of the ellipsoid {p : |inverse (p - centre)| <= 1} (camera coordinates): the
// pixels whose ray meets it are those where a quadratic form of the ray is >= 0, solved per row.
class EllipsoidSilhouette {
 public:
  EllipsoidSilhouette(const Camera& camera, const Eigen::Vector3d& centre, const Eigen::Matrix3d& inverse);
  // The columns of row y inside `box` whose rays can meet the ellipsoid (a pixel of margin).
  ColumnSpan Row(int y, const cv::Rect& box) const;
  // The columns of row y inside `box` whose rays certainly meet it: a pixel inside its outline
  // (empty for an unbounded silhouette).
  ColumnSpan Inside(int y, const cv::Rect& box) const;

 private:
  // Row y's outline, [lo, hi] in columns; false where the row misses it or it is unbounded.
  bool Outline(int y, double* lo, double* hi) const;

  Eigen::Matrix3d form_;  // ray d = ((x - cx) / fx, (y - cy) / fy, 1) meets it iff d' form d >= 0
  double fx_, fy_, cx_, cy_;
};

// The silhouette of the capsule around the segment a-b (camera coordinates) whose radius goes
// from radius_a at a to radius_b at b (the hull of the two end spheres): each end sphere's image
// lies inside a disc around its projected centre, and the capsule's image inside the hull of the
// two discs.
class CapsuleSilhouette {
 public:
  CapsuleSilhouette(const Camera& camera, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius_a,
                    double radius_b);
  ColumnSpan Row(int y, const cv::Rect& box) const;

 private:
  Eigen::Vector2d a_, b_;             // the ends in pixels
  double radius_a_px_, radius_b_px_;  // their discs'
  bool bounded_;                      // false when an end reaches behind the camera: every column of the box
};

}  // namespace df3d::synth
