#include "df3d/synth/render.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "capsule.h"
#include "silhouette.h"

namespace df3d::synth {
namespace {

constexpr float kBackground = 0.0f;  // the recordings' background is black
// How far a body surface must face the camera to hide what is behind it (|cos| of the angle
// between its normal and the ray); nearer its outline it is translucent.
constexpr double kSoftOutline = 0.35;
// A leg's opacity at its outline, relative to its core.
constexpr double kLegRimOpacity = 0.3;

// The lattice point's 24-bit hash (as a double), from its coordinates' hashes summed.
inline double Hash(std::uint32_t h) {
  h = (h ^ (h >> 13)) * 1274126177u;
  return static_cast<double>((h ^ (h >> 16)) & 0xffffff);
}

// std::floor for values well inside int's range, without a library call.
inline int FloorToInt(double v) {
  const int i = static_cast<int>(v);
  return v < i ? i - 1 : i;
}

// Smooth value noise in [0, 1] on a lattice of unit spacing, from a hash of lattice points:
// the hashes interpolated with smoothstep weights, then scaled once (it is a tenth of a render).
double ValueNoise(const Eigen::Vector3d& p) {
  const int x = FloorToInt(p.x()), y = FloorToInt(p.y()), z = FloorToInt(p.z());
  const auto smooth = [](double w) { return w * w * (3.0 - 2.0 * w); };
  const double u = smooth(p.x() - x), v = smooth(p.y() - y), w = smooth(p.z() - z);
  const std::uint32_t hx0 = static_cast<std::uint32_t>(x) * 374761393u, hx1 = hx0 + 374761393u;
  const std::uint32_t hy0 = static_cast<std::uint32_t>(y) * 668265263u, hy1 = hy0 + 668265263u;
  const std::uint32_t hz0 = static_cast<std::uint32_t>(z) * 2147483647u, hz1 = hz0 + 2147483647u;
  const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
  const double x00 = lerp(Hash(hx0 + hy0 + hz0), Hash(hx1 + hy0 + hz0), u);
  const double x10 = lerp(Hash(hx0 + hy1 + hz0), Hash(hx1 + hy1 + hz0), u);
  const double x01 = lerp(Hash(hx0 + hy0 + hz1), Hash(hx1 + hy0 + hz1), u);
  const double x11 = lerp(Hash(hx0 + hy1 + hz1), Hash(hx1 + hy1 + hz1), u);
  return lerp(lerp(x00, x10, v), lerp(x01, x11, v), w) * (1.0 / 0xffffff);
}

// Primitives in camera coordinates, with what shading needs.
struct CamEllipsoid {
  Eigen::Vector3d centre;
  Eigen::Matrix3d inverse;  // maps a point to the unit sphere's coordinates
  Part part;
  double albedo;
  Eigen::Vector3d unit_centre;  // inverse * centre
};

struct CamCapsule {
  RayCapsule shape;
  double albedo;
  double opacity;
  int limb;
};

// Nearest t > 0 with |inverse (t d - c)| = 1, or -1. (`inline` here and below: called per pixel
// from two places, where GCC would otherwise stop inlining them, 20 % of the render time.)
inline double IntersectEllipsoid(const CamEllipsoid& e, const Eigen::Vector3d& d, Eigen::Vector3d* unit) {
  const Eigen::Vector3d md = e.inverse * d;
  const Eigen::Vector3d& mc = e.unit_centre;
  const double a = md.squaredNorm(), b = -2.0 * md.dot(mc), c = mc.squaredNorm() - 1.0;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return -1.0;
  const double t = (-b - std::sqrt(disc)) / (2.0 * a);
  *unit = t * md - mc;
  return t;
}

double Shade(double albedo, const Eigen::Vector3d& normal, const Eigen::Vector3d& view,
             const Eigen::Vector3d& up) {
  // Diffuse infrared light from the cameras' side and from above, and a translucent glow.
  const double facing = std::abs(normal.dot(view));
  const double top = std::max(0.0, normal.dot(up));
  return albedo * (0.50 + 0.35 * facing + 0.15 * top);
}

// The rays through a camera's pixels, with z = 1 (synthetic cameras have no distortion); the
// focal lengths inverted once, as a division per pixel is a tenth of the time a pixel takes.
class PixelRays {
 public:
  explicit PixelRays(const Camera& camera)
      : cx_(camera.intrinsics[2]),
        cy_(camera.intrinsics[3]),
        inverse_fx_(1.0 / camera.intrinsics[0]),
        inverse_fy_(1.0 / camera.intrinsics[1]) {}
  Eigen::Vector3d operator()(int x, int y) const {
    return Eigen::Vector3d((x - cx_) * inverse_fx_, (y - cy_) * inverse_fy_, 1.0);
  }

 private:
  double cx_, cy_, inverse_fx_, inverse_fy_;
};

// The holder's lower edge in a camera: per image column, the row above which the holder is. The
// edge is the line through scene.holder_edge in the holder's plane, across the camera's
// horizontal direction to the fly (`towards_camera`), bowed up by kHolderBow times the square of
// the distance from the fly, as the rim of a shallow dish; so that the plate's tilt, the bow and
// the perspective curve and tilt it differently in each camera.
std::vector<double> HolderEdgeRows(const Camera& camera, const Scene& scene,
                                   const Eigen::Vector3d& towards_camera) {
  constexpr double kHolderBow = 0.008;  // per unit of the calibration
  constexpr double kReach = 12.0;       // the edge is followed this far to either side (units)
  const Eigen::Vector3d& normal = scene.holder_normal;
  const Eigen::Vector3d along = towards_camera.cross(normal).normalized();
  // The projected edge, as (column, row) pairs in the order of the columns.
  std::vector<Eigen::Vector2d> curve;
  for (double s = -kReach; s <= kReach; s += 0.02) {
    const Eigen::Vector3d p = scene.holder_edge + s * along + kHolderBow * s * s * normal;
    if (camera.WorldToCamera(p).z() <= 0.1) continue;
    curve.push_back(camera.Project(p));
  }
  if (curve.size() < 2) return std::vector<double>(camera.width, -1.0);  // not in view: no holder
  if (curve.front().x() > curve.back().x()) std::reverse(curve.begin(), curve.end());
  std::vector<double> rows(camera.width);
  std::size_t k = 0;
  for (int x = 0; x < camera.width; ++x) {
    while (k + 2 < curve.size() && curve[k + 1].x() < x) ++k;
    const Eigen::Vector2d &a = curve[k], &b = curve[k + 1];
    const double w = b.x() > a.x() ? std::clamp((x - a.x()) / (b.x() - a.x()), 0.0, 1.0) : 0.0;
    rows[x] = a.y() + w * (b.y() - a.y());
  }
  return rows;
}

// Draws what does not move: the tether holder and the ball. Returns the holder as the camera sees
// it, for the fly's reflection in it.
HolderView DrawBackground(const Camera& camera, const Scene& scene, cv::Mat& shade, cv::Mat& depth) {
  const int width = camera.width, height = camera.height;
  const Eigen::Matrix3d rotation = camera.RotationMatrix();
  const auto to_camera = [&](const Eigen::Vector3d& p) { return camera.WorldToCamera(p); };
  const PixelRays ray(camera);

  // The tether holder: glossy plastic above the fly, filling the image above its edge. Its sheen
  // reflects the rig's lights into the cameras that see the fly obliquely or from the front; to
  // those that see it from the side it is dark, as in the sample (grey 0.4-0.56 and 0.08-0.2).
  // A faint bright line runs along the edge itself.
  const Eigen::Vector3d up = scene.up, forward = scene.forward;
  Eigen::Vector3d towards_camera = camera.Center() - scene.holder_edge;
  towards_camera = (towards_camera - towards_camera.dot(up) * up).normalized();
  const double obliquity = std::abs(towards_camera.dot(forward));  // 0 from the side, 1 from the front
  const double shine = std::min(1.0, obliquity / 0.4) * (1.0 - 0.35 * std::pow(obliquity, 4));
  const double sheen = 0.42 * shine;
  std::vector<double> edge = HolderEdgeRows(camera, scene, towards_camera);
  // The rig's lights mirrored in the glossy plate: one to three long bright wedges along the
  // edge, each tapering to its ends and streaked along its length, saturating at its core, as in
  // the sample's oblique views; where they lie is the camera's (the lights do not move).
  struct Highlight {
    double centre, half_length;  // columns
    double height, thickness;    // rows above the edge; half-thickness at the middle
    double peak;
  };
  std::vector<Highlight> highlights;
  cv::RNG lights(0x5eed + 7919 * static_cast<std::uint64_t>(camera.id));
  for (int count = 1 + lights.uniform(0, 3), k = 0; k < count; ++k) {
    highlights.push_back({lights.uniform(0.0, static_cast<double>(width)), lights.uniform(80.0, 300.0),
                          lights.uniform(8.0, 60.0), lights.uniform(4.0, 28.0), lights.uniform(0.5, 1.3)});
  }
  const int lowest = static_cast<int>(std::ceil(*std::max_element(edge.begin(), edge.end())));
  for (int y = 0; y < std::min(height, lowest); ++y) {
    float* row = shade.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const double above_edge = edge[x] - y;
      if (above_edge <= 0.0) continue;
      const double rim = std::exp(-std::pow((above_edge - 2.0) / 1.5, 2)) *
                         std::pow(ValueNoise(Eigen::Vector3d(x / 60.0, 0.5, camera.id)), 2.0);
      double highlight = 0.0;
      for (const Highlight& h : highlights) {
        const double along = (x - h.centre) / h.half_length;
        if (std::abs(along) >= 1.0) continue;
        const double taper = 1.0 - along * along;
        const double across = (above_edge - h.height) / (h.thickness * taper + 0.5);
        highlight += h.peak * taper * std::exp(-across * across);
      }
      highlight *= shine * (0.75 + 0.25 * ValueNoise(Eigen::Vector3d(x / 60.0, y / 6.0, 5.0 + camera.id)));
      // Faint long reflections on the holder's underside, brightest near its edge.
      const double streak = std::pow(ValueNoise(Eigen::Vector3d(x / 200.0, y / 9.0, 3.0 + camera.id)), 4.0) *
                            std::exp(-above_edge / 35.0);
      row[x] = static_cast<float>(
          0.08 + 0.12 * ValueNoise(Eigen::Vector3d(x / 120.0, y / 60.0, 1.5)) +
          sheen * (0.7 + 0.3 * ValueNoise(Eigen::Vector3d(x / 150.0, y / 60.0, 11.0 + camera.id))) +
          0.25 * rim + 1.1 * highlight + 0.15 * streak);
    }
  }

  const auto write = [&](int x, int y, double z, double value) {
    float& d = depth.at<float>(y, x);
    if (z < d) {
      d = static_cast<float>(z);
      shade.at<float>(y, x) = static_cast<float>(value);
    }
  };

  // The ball: foam, a sphere whose radius the foam's grain roughens by up to kGrain, which
  // makes its outline ragged; speckled, with sparse bright flecks and dark pits. (Its grain is a
  // function of the surface point under the ray's closest approach, in world coordinates, so
  // that the cameras see the same ball.)
  {
    constexpr double kGrain = 0.04;  // units of the calibration
    const Eigen::Vector3d centre = to_camera(scene.ball_centre);
    const double r = scene.ball_radius;
    const cv::Rect box = Footprint(camera, centre, r + kGrain) & cv::Rect(0, 0, width, height);
    const auto to_world = [&](const Eigen::Vector3d& p) {
      return rotation.transpose() * (p - camera.translation);
    };
    for (int y = box.y; y < box.y + box.height; ++y) {
      for (int x = box.x; x < box.x + box.width; ++x) {
        const Eigen::Vector3d d = ray(x, y);
        const Eigen::Vector3d closest = (d.dot(centre) / d.squaredNorm()) * d;
        const Eigen::Vector3d off_axis = closest - centre;
        const double miss = off_axis.norm();
        if (miss > r + kGrain) continue;
        const Eigen::Vector3d under = centre + off_axis * (r / std::max(miss, 1e-9));
        const Eigen::Vector3d grain = to_world(under);
        const double radius =
            r + kGrain * (1.2 * ValueNoise(grain / 0.07) + 0.8 * ValueNoise(grain / 0.023) - 1.0);
        if (miss > radius) continue;
        const Eigen::Vector3d p = closest - std::sqrt(radius * radius - miss * miss) * d.normalized();
        const Eigen::Vector3d n = (p - centre) / radius;
        const Eigen::Vector3d world = to_world(p);
        double value = 0.80 + 0.35 * (0.75 * ValueNoise(world / 0.035) + 0.25 * ValueNoise(world / 0.012));
        const double fleck = ValueNoise(world / 0.015 + Eigen::Vector3d(17.0, 0.0, 0.0));
        if (fleck > 0.8) value += 2.5 * (fleck - 0.8);
        const double pit = ValueNoise(world / 0.02 + Eigen::Vector3d(0.0, 31.0, 0.0));
        if (pit < 0.12) value *= 0.6 + 0.4 * pit / 0.12;
        const double light = 0.45 + 0.55 * std::max(0.0, n.dot(-d.normalized()));
        write(x, y, p.z(), 0.80 * light * value);
      }
    }
  }
  // The fly shows in the holder where the holder is dark, to the side cameras; in the oblique and
  // front ones the sheen outshines it.
  return {edge, 0.7 * (1.0 - shine)};
}

CamEllipsoid InCamera(const Camera& camera, const Eigen::Matrix3d& rotation, const Ellipsoid& e) {
  const Eigen::Vector3d centre = camera.WorldToCamera(e.centre);
  const Eigen::Matrix3d inverse = (rotation * e.axes).inverse();
  return {centre, inverse, e.part, e.albedo, inverse * centre};
}

CamCapsule InCamera(const Camera& camera, const Capsule& c) {
  return {RayCapsule(camera.WorldToCamera(c.a), camera.WorldToCamera(c.b), c.radius, c.radius * c.taper),
          c.albedo, c.opacity, c.limb};
}

cv::Rect EllipsoidFootprint(const Camera& camera, const Ellipsoid& e, const CamEllipsoid& ce) {
  return Footprint(camera, ce.centre, e.axes.colwise().norm().maxCoeff());
}

cv::Rect CapsuleFootprint(const Camera& camera, const CamCapsule& cc) {
  return Footprint(camera, cc.shape.a(), cc.shape.radius_a()) |
         Footprint(camera, cc.shape.b(), cc.shape.radius_b());
}

// Calls f(x, y) for the pixels of `box` in the silhouette's spans.
template <typename Silhouette, typename F>
void ForEachPixel(const Silhouette& silhouette, const cv::Rect& box, F&& f) {
  for (int y = box.y; y < box.y + box.height; ++y) {
    const ColumnSpan span = silhouette.Row(y, box);
    for (int x = span.begin; x < span.end; ++x) f(x, y);
  }
}

// Where a pixel's ray meets an ellipsoid: the ray d (z = 1), its unit direction towards the
// camera, the ray's t there, the point in the unit sphere's coordinates and the surface normal.
struct EllipsoidHit {
  Eigen::Vector3d d, view;
  double t;
  Eigen::Vector3d unit, normal;
};

// The grey level of an ellipsoid's surface point (up_local: `up` in the unit sphere's
// coordinates, normalised): shading, the abdomen's bands, hair and bristles.
double ShadeEllipsoid(const Camera& camera, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& up_cam,
                      const CamEllipsoid& ce, const Eigen::Vector3d& up_local, const EllipsoidHit& hit) {
  const Eigen::Vector3d& unit = hit.unit;
  // An abdominal segment is shaded as part of the whole abdomen, a smooth tube: its normal mostly
  // across its axis, so that the segments do not show as separate rings.
  const Eigen::Vector3d normal =
      ce.part == Part::kAbdomen
          ? Eigen::Vector3d(
                (ce.inverse.transpose() * Eigen::Vector3d(0.3 * unit.x(), unit.y(), unit.z())).normalized())
          : hit.normal;
  double albedo = ce.albedo;
  if (ce.part == Part::kAbdomen) {
    // A segment: a dark tergite band near its back edge (unit x = +1 is its front), soft-edged,
    // across the back and the sides, fading towards the belly; the stripe keypoints lie on it.
    const double core = std::clamp(1.0 - std::abs(unit.x() + 0.3) / 0.2, 0.0, 1.0);
    const double dorsal = std::clamp((unit.dot(up_local) + 0.2) / 0.4, 0.0, 1.0);
    albedo *= 1.0 - 0.42 * dorsal * core * core * (3.0 - 2.0 * core);
  }
  const Eigen::Vector3d world = rotation.transpose() * (hit.t * hit.d - camera.translation);
  // The cuticle's hair, and the compound eye's facets: a finer, deeper mottle.
  double hair = ce.part == Part::kEye ? 0.84 + 0.28 * ValueNoise(world / 0.012)
                                      : 0.92 + 0.16 * ValueNoise(world / 0.02);
  if (ce.part == Part::kThorax || ce.part == Part::kHead) {
    // Bristles seen end-on: short dark marks where a fine noise peaks.
    const double bristle =
        ValueNoise(world.cwiseProduct(Eigen::Vector3d(1.0 / 0.012, 1.0 / 0.05, 1.0 / 0.012)));
    if (bristle > 0.78) hair *= 1.0 - 2.0 * (bristle - 0.78);
  }
  return Shade(albedo, normal, hit.view, up_cam) * hair;
}

// Blends a wing over what lies behind it: a faint, even membrane with a few dark veins along it
// and a darker rim, hiding nothing and leaving the depth as it is.
void DrawWing(const Camera& camera, const Eigen::Matrix3d& rotation, const Ellipsoid& sheet, cv::Mat& shade,
              const cv::Mat& depth) {
  constexpr double kOpacity = 0.18;
  const CamEllipsoid wing = InCamera(camera, rotation, sheet);
  const cv::Rect box = EllipsoidFootprint(camera, sheet, wing);
  const EllipsoidSilhouette silhouette(camera, wing.centre, wing.inverse);
  const PixelRays ray(camera);
  ForEachPixel(silhouette, box, [&](int x, int y) {
    const Eigen::Vector3d d = ray(x, y);
    Eigen::Vector3d unit;
    const double t = IntersectEllipsoid(wing, d, &unit);
    if (t <= 0.0 || t * d.z() >= depth.at<float>(y, x)) return;
    // unit: x along the wing, y across it; veins at fixed places across, the rim near the edge.
    const double across = unit.y();
    double value = wing.albedo;
    for (const double vein : {-0.55, -0.1, 0.35})
      value *= 1.0 - 0.35 * std::exp(-std::pow((across - vein) / 0.05, 2));
    value *= 1.0 - 0.3 * std::clamp((unit.head<2>().norm() - 0.85) / 0.15, 0.0, 1.0);
    float& s = shade.at<float>(y, x);
    s = static_cast<float>((1.0 - kOpacity) * s + kOpacity * value);
  });
}

// Draws the fly over what is there: the nearest of the body's ellipsoids at each pixel (in `b`:
// `surface`, the primitive's index, ellipsoids then capsules, -1 for none; `ray_length`, the
// ray's t there; `layers`), then the body's shading where it is nearest, so that its costly
// texture is computed once per pixel, then the legs over it, then the hair and the wings.
void DrawFly(const Camera& camera, const FlyGeometry& fly, const Eigen::Vector3d& up, RenderBuffers& b) {
  cv::Mat &shade = b.shade, &depth = b.depth, &surface = b.surface, &ray_length = b.ray_length;
  const PixelRays ray(camera);
  const Eigen::Matrix3d rotation = camera.RotationMatrix();
  const Eigen::Vector3d up_cam = rotation * up;
  surface.create(depth.rows, depth.cols, CV_16SC1);
  surface.setTo(-1);
  ray_length.create(depth.rows, depth.cols, CV_64FC1);  // t of the nearest ellipsoid, where one is
  b.layers.create(depth.rows, depth.cols, CV_8UC1);
  b.layers.setTo(0);
  const auto nearer = [&](int x, int y, double z, int index) {
    float& d = depth.at<float>(y, x);
    if (!(z < d)) return false;
    d = static_cast<float>(z);
    surface.at<std::int16_t>(y, x) = static_cast<std::int16_t>(index);
    return true;
  };

  std::vector<CamEllipsoid> ellipsoids;
  std::vector<cv::Rect> ellipsoid_boxes;
  std::vector<EllipsoidSilhouette> ellipsoid_silhouettes;
  for (const Ellipsoid& e : fly.ellipsoids) {
    ellipsoids.push_back(InCamera(camera, rotation, e));
    ellipsoid_boxes.push_back(EllipsoidFootprint(camera, e, ellipsoids.back()));
    ellipsoid_silhouettes.emplace_back(camera, ellipsoids.back().centre, ellipsoids.back().inverse);
  }
  std::vector<CamCapsule> capsules;
  std::vector<cv::Rect> capsule_boxes;
  std::vector<CapsuleSilhouette> capsule_silhouettes;
  for (const Capsule& c : fly.capsules) {
    capsules.push_back(InCamera(camera, c));
    capsule_boxes.push_back(CapsuleFootprint(camera, capsules.back()));
    capsule_silhouettes.emplace_back(camera, capsules.back().shape.a(), capsules.back().shape.b(),
                                     c.radius);  // the wider end
  }
  const int first_capsule = static_cast<int>(ellipsoids.size());

  for (int k = 0; k < first_capsule; ++k) {
    ForEachPixel(ellipsoid_silhouettes[k], ellipsoid_boxes[k], [&](int x, int y) {
      const Eigen::Vector3d d = ray(x, y);
      Eigen::Vector3d unit;
      const double t = IntersectEllipsoid(ellipsoids[k], d, &unit);
      if (t <= 0.0) return;
      ++b.layers.at<std::uint8_t>(y, x);
      if (nearer(x, y, t * d.z(), k)) ray_length.at<double>(y, x) = t;
    });
  }
  // The body, where it is nearest: shaded and textured once per pixel. Its outline is soft:
  // where the surface turns away from the camera it lets what is behind show through, as the
  // translucent cuticle and its hair do. Behind it is the background, or the next of the body's
  // parts along the ray, which is shaded there too (only at these few pixels), so that the head
  // merges into the thorax and the abdomen's segments into each other.
  std::vector<Eigen::Vector3d> up_local;
  for (const CamEllipsoid& e : ellipsoids) up_local.push_back((e.inverse * up_cam).normalized());
  const auto hit_at = [&](int k, const Eigen::Vector3d& d, double t) {
    EllipsoidHit hit;
    hit.d = d;
    hit.view = -d.normalized();
    hit.t = t;
    hit.unit = t * (ellipsoids[k].inverse * d) - ellipsoids[k].unit_centre;  // as intersected
    hit.normal = (ellipsoids[k].inverse.transpose() * hit.unit).normalized();
    return hit;
  };
  const auto opacity_of = [](const EllipsoidHit& hit) {
    return std::min(1.0, std::abs(hit.normal.dot(hit.view)) / kSoftOutline);
  };
  // The grey level behind the outline of ellipsoid `front` (met at t) at a pixel whose ray meets
  // `layers` ellipsoids, over the background `background`.
  const auto behind = [&](int front, int x, int y, const Eigen::Vector3d& d, double t, int layers,
                          double background) {
    int next = -1;
    double next_t = std::numeric_limits<double>::infinity();
    for (int j = 0; j < first_capsule; ++j) {
      if (j == front || !ellipsoid_boxes[j].contains(cv::Point(x, y))) continue;
      Eigen::Vector3d unit;
      const double tj = IntersectEllipsoid(ellipsoids[j], d, &unit);
      if (tj >= t && tj < next_t) next = j, next_t = tj;
    }
    if (next < 0) return background;
    const EllipsoidHit hit = hit_at(next, d, next_t);
    const double opacity = layers > 2 ? 1.0 : opacity_of(hit);  // a third part behind is not shaded
    return opacity * ShadeEllipsoid(camera, rotation, up_cam, ellipsoids[next], up_local[next], hit) +
           (1.0 - opacity) * background;
  };
  for (int k = 0; k < first_capsule; ++k) {
    ForEachPixel(ellipsoid_silhouettes[k], ellipsoid_boxes[k], [&](int x, int y) {
      if (surface.at<std::int16_t>(y, x) != k) return;
      const EllipsoidHit hit = hit_at(k, ray(x, y), ray_length.at<double>(y, x));
      const double opacity = opacity_of(hit);
      float& s = shade.at<float>(y, x);
      const int layers = b.layers.at<std::uint8_t>(y, x);
      const double back = opacity < 1.0 && layers > 1 ? behind(k, x, y, hit.d, hit.t, layers, s) : s;
      s = static_cast<float>(opacity *
                                 ShadeEllipsoid(camera, rotation, up_cam, ellipsoids[k], up_local[k], hit) +
                             (1.0 - opacity) * back);
    });
  }
  // Legs are translucent: a bright core and dimmer rims that let what is behind show through, so
  // that a leg over the body shows as a faint outline and one over the background as a soft
  // bright line. Nearly flat shading, cheap enough to compute at every pixel nearer than what is
  // there. A limb's segments are drawn as one body: each pixel takes the most opaque of them, so
  // that at a joint, where two overlap, their rims do not add up to a bright knob.
  const cv::Vec3f kNoLimb(0.0f, 0.0f, std::numeric_limits<float>::infinity());
  if (b.limb.size() != depth.size()) {  // kept at kNoLimb between limbs
    b.limb.create(depth.rows, depth.cols, CV_32FC3);
    b.limb.setTo(kNoLimb);
  }
  for (std::size_t first = 0; first < capsules.size();) {
    std::size_t end = first + 1;
    while (end < capsules.size() && capsules[first].limb >= 0 && capsules[end].limb == capsules[first].limb)
      ++end;
    for (std::size_t k = first; k < end; ++k) {
      ForEachPixel(capsule_silhouettes[k], capsule_boxes[k], [&](int x, int y) {
        const Eigen::Vector3d unit_d = ray(x, y).normalized();
        Eigen::Vector3d normal;
        const double t = capsules[k].shape.Intersect(unit_d, &normal);
        const double z = t * unit_d.z();
        if (t <= 0.0 || !(z < depth.at<float>(y, x))) return;
        const double facing = std::abs(normal.dot(unit_d));
        const double opacity =
            capsules[k].opacity * std::min(1.0, kLegRimOpacity + (1.0 - kLegRimOpacity) * 1.4 * facing);
        cv::Vec3f& limb = b.limb.at<cv::Vec3f>(y, x);
        if (opacity > limb[0]) limb[0] = opacity, limb[1] = capsules[k].albedo * (0.62 + 0.38 * facing);
        limb[2] = std::min(limb[2], static_cast<float>(z));
      });
    }
    // Drawn over what is there, and b.limb reset where it was written.
    for (std::size_t k = first; k < end; ++k) {
      ForEachPixel(capsule_silhouettes[k], capsule_boxes[k], [&](int x, int y) {
        cv::Vec3f& limb = b.limb.at<cv::Vec3f>(y, x);
        if (limb[0] <= 0.0f) return;
        depth.at<float>(y, x) = limb[2];
        surface.at<std::int16_t>(y, x) = static_cast<std::int16_t>(first_capsule + first);
        float& s = shade.at<float>(y, x);
        s = limb[0] * limb[1] + (1.0f - limb[0]) * s;
        limb = kNoLimb;
      });
    }
    first = end;
  }
  for (const Capsule& bristle : fly.bristles) {
    const CamCapsule hair = InCamera(camera, bristle);
    ForEachPixel(CapsuleSilhouette(camera, hair.shape.a(), hair.shape.b(), hair.shape.radius_a()),
                 CapsuleFootprint(camera, hair), [&](int x, int y) {
                   const Eigen::Vector3d unit_d = ray(x, y).normalized();
                   const double t = hair.shape.Intersect(unit_d, nullptr);
                   if (t > 0.0 && t * unit_d.z() < depth.at<float>(y, x)) shade.at<float>(y, x) = hair.albedo;
                 });
  }
  for (const Ellipsoid& wing : fly.wings) DrawWing(camera, rotation, wing, shade, depth);
}

// The fly mirrored in the holder's glossy underside: above the edge, each pixel takes the fly's
// grey as far below the edge as it is above, dimmer further up, blurred by the gloss. In the
// sample the holder above the fly glows nearly as bright as the fly in the side cameras, where
// the holder is otherwise dark.
void ReflectFly(const HolderView& holder, RenderBuffers& b) {
  const std::vector<double>& edge = holder.edge;
  constexpr double kFadePx = 80.0;  // e-folding distance above the edge
  constexpr int kGlossPx = 13;      // the blur of the reflection: twice a box this wide (sigma 5.3 px)
  const int lowest =
      std::min(b.shade.rows, static_cast<int>(std::ceil(*std::max_element(edge.begin(), edge.end()))));
  if (lowest <= 0 || holder.reflectance <= 0.0) return;
  b.reflection.create(lowest, b.shade.cols, CV_32FC1);
  b.reflection.setTo(0.0f);
  int first = b.shade.cols, last = -1;  // the columns the fly is mirrored in
  for (int y = 0; y < lowest; ++y) {
    float* row = b.reflection.ptr<float>(y);
    for (int x = 0; x < b.shade.cols; ++x) {
      const double above_edge = edge[x] - y;
      if (above_edge <= 0.0) continue;
      const int source = static_cast<int>(std::lround(edge[x] + above_edge));
      if (source >= b.shade.rows || b.surface.at<std::int16_t>(source, x) < 0) continue;
      row[x] = static_cast<float>(holder.reflectance * std::exp(-above_edge / kFadePx) *
                                  b.shade.at<float>(source, x));
      first = std::min(first, x), last = std::max(last, x);
    }
  }
  if (last < 0) return;
  // Blurred and added over those columns only, and as far as the blur spreads them.
  const int margin = kGlossPx;
  first = std::max(0, first - margin), last = std::min(b.shade.cols - 1, last + margin);
  cv::Mat columns = b.reflection.colRange(first, last + 1);
  for (int pass = 0; pass < 2; ++pass) cv::blur(columns, columns, cv::Size(kGlossPx, kGlossPx));
  for (int y = 0; y < lowest; ++y) {
    const float* r = b.reflection.ptr<float>(y);
    float* s = b.shade.ptr<float>(y);
    for (int x = first; x <= last; ++x)
      if (edge[x] - y > 0.0) s[x] += r[x];
  }
}

}  // namespace

CameraRenderer::CameraRenderer(const Camera& camera, const Scene& scene, const RenderOptions& options)
    : camera_(camera), up_(scene.up), options_(options) {
  background_shade_ = cv::Mat(camera.height, camera.width, CV_32FC1, cv::Scalar(kBackground));
  background_depth_ =
      cv::Mat(camera.height, camera.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  holder_ = DrawBackground(camera_, scene, background_shade_, background_depth_);
}

View CameraRenderer::Render(const FlyGeometry& fly, std::uint64_t seed, RenderBuffers* buffers) const {
  RenderBuffers& b = *buffers;
  background_shade_.copyTo(b.shade);
  background_depth_.copyTo(b.depth);
  DrawFly(camera_, fly, up_, b);
  ReflectFly(holder_, b);
  if (options_.blur_sigma_px > 0.0) {
    cv::GaussianBlur(b.shade, b.blurred, cv::Size(0, 0), options_.blur_sigma_px);
  } else {
    b.shade.copyTo(b.blurred);
  }
  b.noise.create(b.shade.rows, b.shade.cols, CV_32FC1);
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  rng.fill(b.noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma / 255.0);
  cv::add(b.blurred, b.noise, b.blurred);
  b.blurred.convertTo(b.image, CV_8UC1, 255.0);
  return {b.image, b.depth};
}

std::vector<float> CameraRenderer::DepthAt(const FlyGeometry& fly,
                                           const std::vector<cv::Point>& pixels) const {
  std::vector<float> depth;
  depth.reserve(pixels.size());
  for (const cv::Point& p : pixels) depth.push_back(background_depth_.at<float>(p.y, p.x));
  // As DrawFly, at the given pixels only: the nearest surface whose footprint holds the pixel.
  const PixelRays ray(camera_);
  const Eigen::Matrix3d rotation = camera_.RotationMatrix();
  for (const Ellipsoid& e : fly.ellipsoids) {
    const CamEllipsoid ce = InCamera(camera_, rotation, e);
    const cv::Rect box = EllipsoidFootprint(camera_, e, ce);
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      if (!box.contains(pixels[k])) continue;
      const Eigen::Vector3d d = ray(pixels[k].x, pixels[k].y);
      Eigen::Vector3d unit;
      const double t = IntersectEllipsoid(ce, d, &unit);
      if (t > 0.0 && t * d.z() < depth[k]) depth[k] = static_cast<float>(t * d.z());
    }
  }
  for (const Capsule& c : fly.capsules) {
    const CamCapsule cc = InCamera(camera_, c);
    const cv::Rect box = CapsuleFootprint(camera_, cc);
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      if (!box.contains(pixels[k])) continue;
      const Eigen::Vector3d unit_d = ray(pixels[k].x, pixels[k].y).normalized();
      const double t = cc.shape.Intersect(unit_d, nullptr);
      if (t > 0.0 && t * unit_d.z() < depth[k]) depth[k] = static_cast<float>(t * unit_d.z());
    }
  }
  return depth;
}

View RenderView(const Camera& camera, const Scene& scene, const RenderOptions& options, std::uint64_t seed) {
  RenderBuffers buffers;
  View view = CameraRenderer(camera, scene, options).Render(scene.fly, seed, &buffers);
  return {view.image.clone(), view.depth.clone()};
}

std::optional<cv::Point> VisibilityPixel(const Camera& camera, const Eigen::Vector3d& point) {
  if (camera.WorldToCamera(point).z() <= 0.0) return std::nullopt;
  const Eigen::Vector2d pixel = camera.Project(point);
  const int x = static_cast<int>(std::lround(pixel.x())), y = static_cast<int>(std::lround(pixel.y()));
  if (x < 0 || y < 0 || x >= camera.width || y >= camera.height) return std::nullopt;
  return cv::Point(x, y);
}

bool IsVisible(const Camera& camera, float depth, const Eigen::Vector3d& point, double tolerance) {
  return depth >= camera.WorldToCamera(point).z() - tolerance;
}

bool IsVisible(const Camera& camera, const cv::Mat& depth, const Eigen::Vector3d& point, double tolerance) {
  const std::optional<cv::Point> pixel = VisibilityPixel(camera, point);
  return pixel && IsVisible(camera, depth.at<float>(pixel->y, pixel->x), point, tolerance);
}

}  // namespace df3d::synth
