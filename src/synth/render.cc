#include "df3d/synth/render.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "background.h"
#include "capsule.h"
#include "raster.h"
#include "silhouette.h"

namespace df3d::synth {
namespace {

constexpr float kBackground = 0.0f;  // the recordings' background is black
// How far a body surface must face the camera to hide what is behind it (|cos| of the angle
// between its normal and the ray); nearer its outline it is translucent: with the optics' blur,
// the outline then ramps up over 5-6 px as the sample's does (grey 30 to 100).
constexpr double kSoftOutline = 0.22;
// The compound eye, which bulges from the head's side, fades into the head behind it over all
// its face but the middle: the recordings show no outline of it.
constexpr double kEyeOutline = 1.2;
// A leg's opacity at its outline, relative to its core.
constexpr double kLegRimOpacity = 0.3;
// The fine hair that stands out of a body part's outline: as far as `reach` beyond its surface (a
// fraction of its axes), in radial streaks about 1 / `streaks` of a turn apart, `density` the
// opacity of the densest where they leave the surface.
struct Fringe {
  double reach, streaks, density;
};
// The thorax and head bristle with hair; the abdomen's outline is a soft, fine fuzz (the
// recordings show no spikes along it).
Fringe FringeOf(Part part) {
  return part == Part::kAbdomen ? Fringe{0.05, 110.0, 0.4} : Fringe{0.12, 45.0, 1.0};
}
// The least width a bristle is drawn with, px.
constexpr double kBristleWidth = 1.5;

// Primitives in camera coordinates, with what shading needs.
struct CamEllipsoid {
  Eigen::Vector3d centre;
  Eigen::Matrix3d inverse;  // maps a point to the unit sphere's coordinates
  Part part;
  double albedo;
  Eigen::Vector3d unit_centre;  // inverse * centre
  double reach;                 // its largest semi-axis: a sphere this large around the centre holds it
};

struct CamCapsule {
  RayCapsule shape;
  double albedo;
  double opacity;
  int limb;
  bool tarsomeres = false;
  bool lobe = false;
};

// A tarsus's grey relative to its own at `along` (0 at its base, 1 at its tip): the joints
// between its five tarsomeres are a little darker; the first, the basitarsus, is nearly as long
// as the other four together. (Along the sample's tarsi the grey departs from a 15 px running
// mean by 2.9 % of it, bench/synth_realism.py; by 2.8 % with these joints, 1.9 % without, 6.5 %
// with joints 0.45 darker.)
double TarsomereJoints(double along) {
  constexpr std::array<double, 4> kJoints = {0.42, 0.62, 0.76, 0.88};
  double nearest = std::numeric_limits<double>::infinity();  // the distance to the nearest joint
  for (const double joint : kJoints) nearest = std::min(nearest, std::abs(along - joint));
  const double u = nearest / 0.022;
  return 1.0 - 0.15 * std::exp(-u * u);
}

// Nearest t > 0 with |inverse (t d - c)| = 1, or -1. (Always inlined, as HitAt below: called per
// pixel from several places, where GCC would otherwise keep some calls, 7-20 % of a render.)
[[gnu::always_inline]] inline double IntersectEllipsoid(const CamEllipsoid& e, const Eigen::Vector3d& d,
                                                        Eigen::Vector3d* unit) {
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
  // Diffuse infrared light from the cameras' side, a little from above, and what the bright ball
  // reflects up onto the fly's underside: the sample's side and rear views are darkest along the
  // back and brightest two thirds of the way down (bench/synth_realism.py, "the body from back to
  // belly"; with most of the light from above, as before, the back was the brightest).
  const double facing = std::abs(normal.dot(view));
  const double up_facing = normal.dot(up);
  const double top = std::max(0.0, up_facing), bottom = std::max(0.0, -up_facing);
  return albedo * (0.47 + 0.38 * facing + 0.08 * top + 0.15 * bottom);
}

CamEllipsoid InCamera(const Camera& camera, const Eigen::Matrix3d& rotation, const Ellipsoid& e) {
  const Eigen::Vector3d centre = camera.WorldToCamera(e.centre);
  const Eigen::Matrix3d inverse = (rotation * e.axes).inverse();
  return {centre, inverse, e.part, e.albedo, inverse * centre, e.axes.colwise().norm().maxCoeff()};
}

CamCapsule InCamera(const Camera& camera, const Capsule& c) {
  const RayCapsule shape(camera.WorldToCamera(c.a), camera.WorldToCamera(c.b), c.radius, c.radius * c.taper);
  return {shape, c.albedo, c.opacity, c.limb, c.tarsomeres, c.lobe};
}

cv::Rect EllipsoidFootprint(const Camera& camera, const CamEllipsoid& ce) {
  return Footprint(camera, ce.centre, ce.reach);
}

cv::Rect CapsuleFootprint(const Camera& camera, const RayCapsule& shape) {
  return Footprint(camera, shape.a(), shape.radius_a()) | Footprint(camera, shape.b(), shape.radius_b());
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

// The thorax's side below the notum is a few plates (the pleura) parted by sutures, each seen as
// a dark groove, the plates between them faintly brighter where they bulge (the sample's side
// views). In the thorax's unit coordinates (x forward, y to the right, z up), as lines over the
// side's x and z: the notopleural suture under the notum, the one from the wing's base down to
// between the fore and middle coxae, and the one from behind it down to between the middle and
// hind coxae (each from x, z to x, z; the coxae attach at about (0.36, -0.03), (-0.03, -0.29) and
// (-0.40, -0.44) of the thorax's unit coordinates).
constexpr std::array<std::array<double, 4>, 3> kSutures = {
    {{0.70, 0.30, -0.35, 0.38}, {-0.20, 0.38, 0.17, -0.16}, {-0.45, 0.28, -0.22, -0.36}}};
constexpr double kSutureWidth = 0.045;  // of the unit sphere: 4-5 px in the rig's side views
constexpr double kSutureDarkening = 0.18;
constexpr double kPlateBulge = 0.07;  // brightening of a plate's middle

// The factor a point of the thorax's surface (unit coordinates) is shaded by for the sutures.
double PleuralPlates(const Eigen::Vector3d& unit) {
  // On the sides only, fading out over the back and belly.
  const double side = std::clamp((std::abs(unit.y()) - 0.35) / 0.25, 0.0, 1.0);
  if (side <= 0.0) return 1.0;
  const Eigen::Vector2d p(unit.x(), unit.z());
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& s : kSutures) {
    const Eigen::Vector2d a(s[0], s[1]), ab = Eigen::Vector2d(s[2], s[3]) - a;
    const double along = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    nearest = std::min(nearest, (p - a - along * ab).norm());
  }
  const double groove = std::exp(-std::pow(nearest / kSutureWidth, 2));
  const double bulge = 1.0 - std::exp(-std::pow(nearest / (4.0 * kSutureWidth), 2));
  return 1.0 + side * (kPlateBulge * bulge - kSutureDarkening * groove);
}

// The grey level of an ellipsoid's surface point (up_local: `up` in the unit sphere's
// coordinates, normalised): shading, the abdomen's bands, hair and bristles.
double ShadeEllipsoid(const Camera& camera, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& up_cam,
                      const CamEllipsoid& ce, const Eigen::Vector3d& up_local, const EllipsoidHit& hit) {
  const Eigen::Vector3d& unit = hit.unit;
  // An abdominal segment is shaded as part of the whole abdomen, a smooth tube: its normal mostly
  // across its axis, so that the segments do not show as separate rings.
  const Eigen::Vector3d normal =
      ce.part == Part::kAbdomen ? Eigen::Vector3d(Unit(ce.inverse.transpose() *
                                                       Eigen::Vector3d(0.3 * unit.x(), unit.y(), unit.z())))
                                : hit.normal;
  double albedo = ce.albedo;
  if (ce.part == Part::kAbdomen) {
    // A segment: a dark tergite band near its back edge (unit x = +1 is its front), broad and
    // soft-edged, across the back and down the sides as wide as on the back (the sample's bands
    // do not narrow to wedges), fading from a little above the sides' middle to well below it; the
    // stripe keypoints lie on it. Along the back the bands spread the grey by 0.33-0.40 of it, as
    // the sample's do (0.30-0.40), and half way down by 0.26-0.35 (0.22-0.49; fading from lower
    // down, as before, 0.39-0.42; bench/synth_realism.py).
    const double core = std::clamp(1.0 - std::abs(unit.x() + 0.3) / 0.28, 0.0, 1.0);
    const double side = std::clamp((unit.dot(up_local) + 0.45) / 0.6, 0.0, 1.0);
    const double dorsal = side * side * (3.0 - 2.0 * side);
    albedo *= 1.0 - 0.31 * dorsal * core * core * (3.0 - 2.0 * core);
  }
  if (ce.part == Part::kThorax) {
    // Its front, where the head meets it, paler (up to 1.25 times from half way to its front),
    // as the sample's, whose side views show no darker band between them.
    albedo *= PleuralPlates(unit);
    const double front = std::clamp((unit.x() - 0.5) / 0.4, 0.0, 1.0);
    albedo *= 1.0 + 0.25 * front * front * (3.0 - 2.0 * front);
  }
  const Eigen::Vector3d world = rotation.transpose() * (hit.t * hit.d - camera.translation);
  // The cuticle's hair, and the compound eye's facets: a finer, fainter mottle (the recordings
  // show the eyes smooth).
  double hair = ce.part == Part::kEye ? 0.95 + 0.10 * ValueNoise(world * (1.0 / 0.012))
                                      : 0.93 + 0.14 * ValueNoise(world * (1.0 / 0.026));
  if (ce.part == Part::kThorax) {
    // The thorax's bristles seen end-on: short dark marks where a fine noise peaks.
    const double bristle =
        ValueNoise(world.cwiseProduct(Eigen::Vector3d(1.0 / 0.012, 1.0 / 0.05, 1.0 / 0.012)));
    if (bristle > 0.78) hair *= 1.0 - 2.0 * (bristle - 0.78);
  }
  return Shade(albedo, normal, hit.view, up_cam) * hair;
}

// The ray d's hit on e, which it meets at t.
[[gnu::always_inline]] inline EllipsoidHit HitAt(const CamEllipsoid& e, const Eigen::Vector3d& d, double t) {
  EllipsoidHit hit;
  hit.d = d;
  hit.view = -Unit(d);
  hit.t = t;
  hit.unit = t * (e.inverse * d) - e.unit_centre;  // as intersected
  hit.normal = Unit(e.inverse.transpose() * hit.unit);
  return hit;
}

// A body surface's opacity: it lets what is behind show through where it turns away.
double OpacityOf(const CamEllipsoid& e, const EllipsoidHit& hit) {
  return std::min(1.0, std::abs(hit.normal.dot(hit.view)) *
                           (e.part == Part::kEye ? 1.0 / kEyeOutline : 1.0 / kSoftOutline));
}

// The still ellipsoid of `still` that is exactly `e`, or null.
const StillEllipsoid* FindStill(const std::vector<StillEllipsoid>& still, const Ellipsoid& e) {
  for (const StillEllipsoid& s : still) {
    const Ellipsoid& c = s.ellipsoid;
    if (c.part == e.part && c.albedo == e.albedo && c.centre == e.centre && c.axes == e.axes) return &s;
  }
  return nullptr;
}

// The hair standing out of a body part's outline: over the pixels near its outline where
// nothing of the fly is (`surface` -1), a fuzz of fine radial streaks, densest at the surface and
// thinning out to the part's reach beyond it, blended over what is there unless that is nearer.
// Returns the box it may have drawn in.
cv::Rect DrawFringe(const Camera& camera, const CamEllipsoid& e, const cv::Mat& surface, const cv::Mat& depth,
                    cv::Mat& shade) {
  const Fringe fringe = FringeOf(e.part);
  const Eigen::Matrix3d grown = e.inverse / (1.0 + fringe.reach);
  const cv::Rect box = Footprint(camera, e.centre, e.reach * (1.0 + fringe.reach));
  const EllipsoidSilhouette silhouette(camera, e.centre, grown), inside(camera, e.centre, e.inverse);
  const PixelRays ray(camera);
  const auto draw = [&](int x, int y) {
    if (surface.at<std::int16_t>(y, x) >= 0) return;
    // The ray's closest approach to the centre, in the unit sphere's coordinates.
    const Eigen::Vector3d d = ray(x, y), md = e.inverse * d;
    const double t = md.dot(e.unit_centre) / md.squaredNorm();
    const Eigen::Vector3d closest = t * md - e.unit_centre;
    const double beyond = (closest.norm() - 1.0) / fringe.reach;
    if (t <= 0.0 || beyond <= 0.0 || beyond >= 1.0 || t * d.z() >= depth.at<float>(y, x)) return;
    const double streak = ValueNoise(Unit(closest) * fringe.streaks);
    const double streak2 = streak * streak;
    const double opacity = std::min(1.0, fringe.density * streak2 * streak2 * (1.0 - beyond));
    float& s = shade.at<float>(y, x);
    s = static_cast<float>((1.0 - opacity) * s + opacity * 0.9 * e.albedo);
  };
  // Over the band between the two outlines only: a ray that meets the part has no fringe.
  for (int y = box.y; y < box.y + box.height; ++y) {
    const ColumnSpan span = silhouette.Row(y, box), hole = inside.Inside(y, box);
    const int hole_begin = std::clamp(hole.begin, span.begin, span.end);
    const int hole_end = hole.begin < hole.end ? std::clamp(hole.end, hole_begin, span.end) : hole_begin;
    for (int x = span.begin; x < hole_begin; ++x) draw(x, y);
    for (int x = hole_end; x < span.end; ++x) draw(x, y);
  }
  return box;
}

// Blends a wing over what lies behind it: a faint, even membrane with a few dark veins along it
// and a darker rim, hiding nothing and leaving the depth as it is.
// Returns the box it may have drawn in.
cv::Rect DrawWing(const Camera& camera, const Eigen::Matrix3d& rotation, const Ellipsoid& sheet,
                  cv::Mat& shade, const cv::Mat& depth) {
  constexpr double kOpacity = 0.18;
  const CamEllipsoid wing = InCamera(camera, rotation, sheet);
  const cv::Rect box = EllipsoidFootprint(camera, wing);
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
  return box;
}

// The body's ellipsoids as a camera sees them, with the pixels each may cover.
struct BodyInCamera {
  std::vector<CamEllipsoid> ellipsoids;
  std::vector<cv::Rect> boxes;
  std::vector<EllipsoidSilhouette> silhouettes;
  std::vector<const StillEllipsoid*> cached;  // those computed once (the same footprint), or null
  std::vector<Eigen::Vector3d> up_local;      // `up` in each one's unit sphere coordinates
};

// The legs' (and antennae's) capsules as a camera sees them.
struct LimbsInCamera {
  std::vector<CamCapsule> capsules;
  std::vector<cv::Rect> boxes;
  std::vector<CapsuleSilhouette> silhouettes;
};

// Draws the body's ellipsoids: the nearest at each pixel (in `b`: `surface`, its index, -1 for
// none; `ray_length`, the ray's t there; `layers`, how many the ray meets), then its shading
// where it is nearest, so that its costly texture is computed once per pixel (once per camera
// for one that is cached).
void DrawBody(const Camera& camera, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& up_cam,
              const BodyInCamera& body, RenderBuffers& b) {
  cv::Mat &shade = b.shade, &depth = b.depth, &surface = b.surface, &ray_length = b.ray_length;
  const PixelRays ray(camera);
  const std::vector<CamEllipsoid>& ellipsoids = body.ellipsoids;
  const int count = static_cast<int>(ellipsoids.size());
  ray_length.create(depth.rows, depth.cols, CV_64FC1);  // t of the nearest ellipsoid, where one is
  const auto at = [](const StillEllipsoid& c, const cv::Mat& values, int x, int y) {
    return values.at<double>(y - c.box.y, x - c.box.x);
  };
  for (int k = 0; k < count; ++k) {
    const StillEllipsoid* cached = body.cached[k];
    ForEachPixel(body.silhouettes[k], body.boxes[k], [&](int x, int y) {
      const Eigen::Vector3d d = ray(x, y);
      Eigen::Vector3d unit;
      const double t = cached ? at(*cached, cached->t, x, y) : IntersectEllipsoid(ellipsoids[k], d, &unit);
      if (t <= 0.0) return;
      ++b.layers.at<std::uint8_t>(y, x);
      float& nearest = depth.at<float>(y, x);
      const double z = t * d.z();
      if (!(z < nearest)) return;
      nearest = static_cast<float>(z);
      surface.at<std::int16_t>(y, x) = static_cast<std::int16_t>(k);
      ray_length.at<double>(y, x) = t;
    });
  }
  // The grey level behind the outline of ellipsoid `front` (met at t) at a pixel whose ray meets
  // `layers` ellipsoids, over the background `background`.
  const auto behind = [&](int front, int x, int y, const Eigen::Vector3d& d, double t, int layers,
                          double background) {
    int next = -1;
    double next_t = std::numeric_limits<double>::infinity();
    for (int j = 0; j < count; ++j) {
      if (j == front || !body.boxes[j].contains(cv::Point(x, y))) continue;
      Eigen::Vector3d unit;
      const double tj = IntersectEllipsoid(ellipsoids[j], d, &unit);
      if (tj >= t && tj < next_t) next = j, next_t = tj;
    }
    if (next < 0) return background;
    const EllipsoidHit hit = HitAt(ellipsoids[next], d, next_t);
    const double opacity =
        layers > 2 ? 1.0 : OpacityOf(ellipsoids[next], hit);  // a third part behind is not shaded
    return opacity * ShadeEllipsoid(camera, rotation, up_cam, ellipsoids[next], body.up_local[next], hit) +
           (1.0 - opacity) * background;
  };
  // The body, where it is nearest: shaded and textured once per pixel. Its outline is soft:
  // where the surface turns away from the camera it lets what is behind show through, as the
  // translucent cuticle and its hair do. Behind it is the background, or the next of the body's
  // parts along the ray, which is shaded there too (only at these few pixels), so that the head
  // merges into the thorax and the abdomen's segments into each other.
  for (int k = 0; k < count; ++k) {
    const StillEllipsoid* cached = body.cached[k];
    ForEachPixel(body.silhouettes[k], body.boxes[k], [&](int x, int y) {
      if (surface.at<std::int16_t>(y, x) != k) return;
      float& s = shade.at<float>(y, x);
      const int layers = b.layers.at<std::uint8_t>(y, x);
      const Eigen::Vector3d d = ray(x, y);
      const double t = ray_length.at<double>(y, x);
      double opacity, grey;
      if (cached) {
        opacity = at(*cached, cached->opacity, x, y), grey = at(*cached, cached->grey, x, y);
      } else {
        const EllipsoidHit hit = HitAt(ellipsoids[k], d, t);
        opacity = OpacityOf(ellipsoids[k], hit);
        grey = ShadeEllipsoid(camera, rotation, up_cam, ellipsoids[k], body.up_local[k], hit);
      }
      const double back = opacity < 1.0 && layers > 1 ? behind(k, x, y, d, t, layers, s) : s;
      s = static_cast<float>(opacity * grey + (1.0 - opacity) * back);
    });
  }
}

// Draws the legs over what is there (`surface` first_index plus the limb's first capsule).
// Legs are translucent: a bright core and dimmer rims that let what is behind show through, so
// that a leg over the body shows as a faint outline and one over the background as a soft
// bright line. Nearly flat shading, cheap enough to compute at every pixel nearer than what is
// there. A limb's segments are drawn as one body: each pixel takes the most opaque of them, so
// that at a joint, where two overlap, their rims do not add up to a bright knob.
void DrawLimbs(const Camera& camera, const Eigen::Matrix3d& rotation, const LimbsInCamera& limbs,
               int first_index, RenderBuffers& b) {
  cv::Mat &shade = b.shade, &depth = b.depth, &surface = b.surface;
  const PixelRays ray(camera);
  const std::vector<CamCapsule>& capsules = limbs.capsules;
  const cv::Vec3f kNoLimb(0.0f, 0.0f, std::numeric_limits<float>::infinity());
  if (b.limb.size() != depth.size()) {  // kept at kNoLimb between limbs
    b.limb.create(depth.rows, depth.cols, CV_32FC3);
    b.limb.setTo(kNoLimb);
  }
  std::vector<int>& touched = b.touched;
  for (std::size_t first = 0; first < capsules.size();) {
    std::size_t end = first + 1;
    while (end < capsules.size() && capsules[first].limb >= 0 && capsules[end].limb == capsules[first].limb)
      ++end;
    touched.clear();
    for (std::size_t k = first; k < end; ++k) {
      const CamCapsule& capsule = capsules[k];
      const double nearest_z = capsule.shape.NearestZ();
      ForEachPixel(limbs.silhouettes[k], limbs.boxes[k], [&](int x, int y) {
        if (nearest_z >= depth.at<float>(y, x)) return;  // behind what is there (often the body)
        const Eigen::Vector3d unit_d = Unit(ray(x, y));
        Eigen::Vector3d normal;
        const double t = capsule.shape.Intersect(unit_d, &normal);
        const double z = t * unit_d.z();
        if (t <= 0.0 || !(z < depth.at<float>(y, x))) return;
        // A thin segment is opaque and evenly grey wherever it faces the camera by more than
        // ~0.7 (the 1.4); a lobe rounds off from its middle, as |cos|^2 = 1 - (distance from the
        // axis / radius)^2, opaque on its axis only.
        const double facing = std::abs(normal.dot(unit_d));
        const double rounding = capsule.lobe ? facing * facing : facing;
        const double opacity =
            capsule.opacity *
            std::min(1.0, kLegRimOpacity + (1.0 - kLegRimOpacity) * (capsule.lobe ? 1.0 : 1.4) * rounding);
        cv::Vec3f& limb = b.limb.at<cv::Vec3f>(y, x);
        if (limb[0] <= 0.0f) touched.push_back(y * depth.cols + x);
        if (opacity > limb[0]) {
          // The cuticle's hair and bristles mottle it, on the leg (its coordinates from the
          // segment's start, turned into the world's, so that every camera sees the same).
          const Eigen::Vector3d from_base = t * unit_d - capsule.shape.a();
          const Eigen::Vector3d on_leg = rotation.transpose() * from_base;
          double hair = 0.90 + 0.20 * ValueNoise(on_leg * (1.0 / 0.025));
          if (capsule.tarsomeres) {
            const Eigen::Vector3d axis = capsule.shape.b() - capsule.shape.a();
            hair *= TarsomereJoints(from_base.dot(axis) / axis.squaredNorm());
          }
          limb[0] = static_cast<float>(opacity);
          limb[1] = static_cast<float>(capsule.albedo * (0.62 + 0.38 * rounding) * hair);
        }
        limb[2] = std::min(limb[2], static_cast<float>(z));
      });
    }
    // Drawn over what is there, and b.limb reset where it was written.
    for (const int i : touched) {
      cv::Vec3f& limb = b.limb.at<cv::Vec3f>(i);
      depth.at<float>(i) = limb[2];
      surface.at<std::int16_t>(i) = static_cast<std::int16_t>(first_index + first);
      float& s = shade.at<float>(i);
      s = limb[0] * limb[1] + (1.0f - limb[0]) * s;
      limb = kNoLimb;
    }
    first = end;
  }
}

// Draws a bristle, thinner than the pixels it crosses: kBristleWidth wide where it is thinner,
// as opaque as the share of that width it covers, so that it shows as a faint line, not a
// broken one. Returns the box it may have drawn in.
cv::Rect DrawBristle(const Camera& camera, const Capsule& bristle, cv::Mat& shade, const cv::Mat& depth) {
  const PixelRays ray(camera);
  const Eigen::Vector3d base = camera.WorldToCamera(bristle.a), tip = camera.WorldToCamera(bristle.b);
  const double pixels = camera.intrinsics[0] / base.z();  // per unit
  const double wide = std::max(bristle.radius, 0.5 * kBristleWidth / pixels);
  const RayCapsule hair(base, tip, wide, wide);
  const Eigen::Vector3d axis = tip - base;
  const double narrowing = 1.0 - bristle.taper;  // of its radius, from base to tip
  const cv::Rect box = CapsuleFootprint(camera, hair);
  const double nearest_z = hair.NearestZ();
  ForEachPixel(CapsuleSilhouette(camera, base, tip, wide, wide), box, [&](int x, int y) {
    if (nearest_z >= depth.at<float>(y, x)) return;  // behind what is there
    const Eigen::Vector3d unit_d = Unit(ray(x, y));
    const double t = hair.Intersect(unit_d, nullptr);
    if (t <= 0.0 || t * unit_d.z() >= depth.at<float>(y, x)) return;
    const double along = std::clamp((t * unit_d - base).dot(axis) / axis.squaredNorm(), 0.0, 1.0);
    const double opacity = bristle.opacity * bristle.radius * (1.0 - narrowing * along) / wide;
    float& s = shade.at<float>(y, x);
    s = static_cast<float>((1.0 - opacity) * s + opacity * bristle.albedo);
  });
  return box;
}

// Draws the fly over what is there: the body's ellipsoids (DrawBody), the hair standing out of
// its outline, the legs over it, then the bristles and the wings. In `b`, `surface` holds each
// pixel's nearest primitive, ellipsoids then capsules (-1 for none); on entry it is -1 and
// `layers` 0 everywhere. Returns a box that holds every pixel it drew (every pixel whose
// `surface` it set among them: ReflectFly looks for the fly there only).
cv::Rect DrawFly(const Camera& camera, const FlyGeometry& fly, const Eigen::Vector3d& up,
                 const std::vector<StillEllipsoid>& still, RenderBuffers& b) {
  const Eigen::Matrix3d rotation = camera.RotationMatrix();
  const Eigen::Vector3d up_cam = rotation * up;
  BodyInCamera body;
  for (const Ellipsoid& e : fly.ellipsoids) {
    const CamEllipsoid& ce = body.ellipsoids.emplace_back(InCamera(camera, rotation, e));
    body.boxes.push_back(EllipsoidFootprint(camera, ce));
    body.silhouettes.emplace_back(camera, ce.centre, ce.inverse);
    body.cached.push_back(FindStill(still, e));
    body.up_local.push_back((ce.inverse * up_cam).normalized());
  }
  LimbsInCamera limbs;
  for (const Capsule& c : fly.capsules) {
    const CamCapsule& cc = limbs.capsules.emplace_back(InCamera(camera, c));
    limbs.boxes.push_back(CapsuleFootprint(camera, cc.shape));
    limbs.silhouettes.emplace_back(camera, cc.shape.a(), cc.shape.b(), cc.shape.radius_a(),
                                   cc.shape.radius_b());
  }
  DrawBody(camera, rotation, up_cam, body, b);
  // Hair stands out of the body's outline (not the eyes', which are bare).
  cv::Rect drawn;
  for (const CamEllipsoid& e : body.ellipsoids) {
    if (e.part != Part::kThorax && e.part != Part::kHead && e.part != Part::kAbdomen) continue;
    drawn |= DrawFringe(camera, e, b.surface, b.depth, b.shade);
  }
  DrawLimbs(camera, rotation, limbs, static_cast<int>(body.ellipsoids.size()), b);
  for (const cv::Rect& box : body.boxes) drawn |= box;
  for (const cv::Rect& box : limbs.boxes) drawn |= box;
  for (const Capsule& bristle : fly.bristles) drawn |= DrawBristle(camera, bristle, b.shade, b.depth);
  for (const Ellipsoid& wing : fly.wings) drawn |= DrawWing(camera, rotation, wing, b.shade, b.depth);
  return drawn & cv::Rect(0, 0, b.depth.cols, b.depth.rows);
}

// The depth a camera is focused at: where its ray through the thorax's centre meets the nearest
// of the body's ellipsoids (the thorax's centre itself when none is there; 0, all behind the
// plane, for a scene without a thorax).
double FocusDepth(const Camera& camera, const FlyGeometry& fly) {
  const Eigen::Matrix3d rotation = camera.RotationMatrix();
  const auto thorax = std::find_if(fly.ellipsoids.begin(), fly.ellipsoids.end(),
                                   [](const Ellipsoid& e) { return e.part == Part::kThorax; });
  if (thorax == fly.ellipsoids.end()) return 0.0;
  const Eigen::Vector3d centre = camera.WorldToCamera(thorax->centre);
  const Eigen::Vector3d d = centre / centre.z();
  double depth = centre.z();
  for (const Ellipsoid& e : fly.ellipsoids) {
    Eigen::Vector3d unit;
    const double t = IntersectEllipsoid(InCamera(camera, rotation, e), d, &unit);
    if (t > 0.0) depth = std::min(depth, t * d.z());
  }
  return depth;
}

// The scene's thorax as StillEllipsoid (none for a scene without one), as DrawFly would
// intersect and shade it.
std::vector<StillEllipsoid> ShadeStill(const Camera& camera, const Scene& scene) {
  std::vector<StillEllipsoid> still;
  const Eigen::Matrix3d rotation = camera.RotationMatrix();
  const Eigen::Vector3d up_cam = rotation * scene.up;
  const PixelRays ray(camera);
  for (const Ellipsoid& e : scene.fly.ellipsoids) {
    if (e.part != Part::kThorax) continue;  // (the head and abdomen move)
    const CamEllipsoid ce = InCamera(camera, rotation, e);
    StillEllipsoid s{e, EllipsoidFootprint(camera, ce), {}, {}, {}};
    s.t = cv::Mat(s.box.size(), CV_64FC1, cv::Scalar(-1.0));
    s.opacity = cv::Mat(s.box.size(), CV_64FC1, cv::Scalar(0.0));
    s.grey = cv::Mat(s.box.size(), CV_64FC1, cv::Scalar(0.0));
    const Eigen::Vector3d up_local = (ce.inverse * up_cam).normalized();
    ForEachPixel(EllipsoidSilhouette(camera, ce.centre, ce.inverse), s.box, [&](int x, int y) {
      const Eigen::Vector3d d = ray(x, y);
      Eigen::Vector3d unit;
      const double t = IntersectEllipsoid(ce, d, &unit);
      if (t <= 0.0) return;
      const EllipsoidHit hit = HitAt(ce, d, t);
      const cv::Point p(x - s.box.x, y - s.box.y);
      s.t.at<double>(p) = t;
      s.opacity.at<double>(p) = OpacityOf(ce, hit);
      s.grey.at<double>(p) = ShadeEllipsoid(camera, rotation, up_cam, ce, up_local, hit);
    });
    still.push_back(std::move(s));
  }
  return still;
}

}  // namespace

CameraRenderer::CameraRenderer(const Camera& camera, const Scene& scene, const RenderOptions& options)
    : camera_(camera),
      up_(scene.up),
      options_(options),
      sensor_(cv::Size(camera.width, camera.height), camera.id, options.noise) {
  background_shade_ = cv::Mat(camera.height, camera.width, CV_32FC1, cv::Scalar(kBackground));
  background_depth_ =
      cv::Mat(camera.height, camera.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::infinity()));
  holder_ = DrawBackground(camera_, scene, background_shade_, background_depth_);
  lens_ = {FocusDepth(camera_, scene.fly), options.defocus_px_per_unit, options.max_defocus_px,
           options.blur_sigma_px};
  still_ = ShadeStill(camera_, scene);
  background_blurred_.create(background_shade_.size(), CV_32FC1);
  DefocusBuffers buffers;
  BlurOutOfFocus(background_shade_, background_depth_, lens_, cv::Rect(0, 0, camera.width, camera.height),
                 buffers, background_blurred_);
}

View CameraRenderer::Render(const FlyGeometry& fly, std::uint64_t seed, RenderBuffers* buffers) const {
  RenderBuffers& b = *buffers;
  // The background, and no fly: restored where the last render changed it, when that was this
  // renderer's, or else everywhere.
  const bool mine = !b.background_of.owner_before(identity_) && !identity_.owner_before(b.background_of);
  const cv::Rect restore = mine ? b.dirty : cv::Rect(0, 0, camera_.width, camera_.height);
  if (!mine) {
    b.shade.create(background_shade_.size(), CV_32FC1);
    b.depth.create(background_shade_.size(), CV_32FC1);
    b.blurred.create(background_shade_.size(), CV_32FC1);
    b.surface.create(background_shade_.size(), CV_16SC1);
    b.layers.create(background_shade_.size(), CV_8UC1);
  }
  if (!restore.empty()) {
    background_shade_(restore).copyTo(b.shade(restore));
    background_depth_(restore).copyTo(b.depth(restore));
    background_blurred_(restore).copyTo(b.blurred(restore));
    b.surface(restore).setTo(-1);
    b.layers(restore).setTo(0);
  }
  b.background_of.reset();  // until this render is done: one that throws leaves them unknown
  b.dirty = cv::Rect();
  cv::Rect changed = DrawFly(camera_, fly, up_, still_, b);
  changed |= ReflectFly(holder_, changed, b);  // after the fly, which it mirrors
  // Blurred as the lens images it where the fly changed the background, and as far around as
  // that blur reaches; elsewhere the background's blur holds.
  if (!changed.empty()) {
    const int reach = DefocusReach(lens_);
    const cv::Rect region(changed.x - reach, changed.y - reach, changed.width + 2 * reach,
                          changed.height + 2 * reach);
    BlurOutOfFocus(b.shade, b.depth, lens_, region, b.defocus, b.blurred);
    b.dirty = region & cv::Rect(0, 0, camera_.width, camera_.height);
  }
  b.background_of = identity_;
  sensor_.ReadOut(b.blurred, seed, b.image);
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
    const cv::Rect box = EllipsoidFootprint(camera_, ce);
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
    const cv::Rect box = CapsuleFootprint(camera_, cc.shape);
    for (std::size_t k = 0; k < pixels.size(); ++k) {
      if (!box.contains(pixels[k])) continue;
      const Eigen::Vector3d unit_d = Unit(ray(pixels[k].x, pixels[k].y));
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
