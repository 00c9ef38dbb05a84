#include "background.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

#include "raster.h"
#include "silhouette.h"

namespace df3d::synth {
namespace {

constexpr double kLip = 0.12;  // the holder's front part's rim comes down over this far (units)

// How much of the holder's clear front part a camera that sees the fly from the side makes out
// at `ahead` units ahead of the edge over the thorax: 0 behind the face, 1 ahead of it, rising
// over kLip (`lead` units earlier than its rim comes down, FrontPart(ahead, 0)).
double FrontPart(double ahead, const Scene& scene, double lead) {
  const double t = std::clamp((ahead + lead - scene.holder_face + kLip) / kLip, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// How far that camera makes out the rim climbing away behind the thorax, over the abdomen
// (units), levelling off.
double ClimbBehind(double ahead) {
  constexpr double kBack = 1.1;          // the climb starts this far behind the edge (units)
  constexpr double kClimbBehind = 0.25;  // units up per unit behind, at first
  constexpr double kHighest = 0.45;      // and no higher than this (units)
  return kHighest * (1.0 - std::exp(-kClimbBehind / kHighest * std::max(0.0, -kBack - ahead)));
}

// How far the holder's rim is lifted above its plane (units, negative: below) there, as that
// camera makes it out: climbing behind the thorax and again ahead of the face, where the front
// part comes down as low as the eyes. (The sample's side views: rows 61-125 over the abdomen,
// the thorax's top at ~120, 204 just ahead of the face, climbing to 146 at the image's edge.)
double SideProfile(double ahead, const Scene& scene) {
  constexpr double kClimbAhead = 0.17;  // units up per unit ahead of the face
  return ClimbBehind(ahead) + kClimbAhead * std::max(0.0, ahead - scene.holder_face) -
         scene.holder_drop * FrontPart(ahead, scene, 0.0);
}

// The holder's lower edge in a camera, per image column: the row above which the holder is, how
// much of it is its front part there (FrontPart), and how much of the fly's reflection it shows
// (1 where it passes over the fly; less on the front part and where it climbs away behind).
struct HolderEdge {
  std::vector<double> rows, front, mirror;
};

// The edge is the line through scene.holder_edge in the holder's plane, across the camera's
// horizontal direction to the fly (`towards_camera`), bowed up by kHolderBow times the square of
// the distance from the fly, as the rim of a shallow dish; so that the plate's tilt, the bow and
// the perspective curve and tilt it differently in each camera. To a camera that sees the fly
// from the side (`side` 1; 0 from the front and obliquely), the rim follows SideProfile.
HolderEdge HolderEdgeRows(const Camera& camera, const Scene& scene, const Eigen::Vector3d& towards_camera,
                          double side) {
  constexpr double kHolderBow = 0.008;  // per unit of the calibration
  constexpr double kReach = 12.0;       // the edge is followed this far to either side (units)
  const Eigen::Vector3d& normal = scene.holder_normal;
  const Eigen::Vector3d along = towards_camera.cross(normal).normalized();
  // The projected edge, as (column, row, front part, mirror) in the order of the columns.
  std::vector<Eigen::Vector4d> curve;
  for (double s = -kReach; s <= kReach; s += 0.02) {
    const double ahead = s * along.dot(scene.forward);
    const double lift = kHolderBow * s * s + side * SideProfile(ahead, scene);
    const Eigen::Vector3d p = scene.holder_edge + s * along + lift * normal;
    if (camera.WorldToCamera(p).z() <= 0.1) continue;
    const Eigen::Vector2d q = camera.Project(p);
    // The front part's own grey spans the columns where its rim comes down, whose steep drop the
    // plate's bright rim would otherwise outline.
    const double front = side * FrontPart(ahead, scene, kLip);
    // Where the rim has climbed 0.25 units away from the fly, it mirrors as little of it.
    const double away = side * std::min(1.0, ClimbBehind(ahead) / 0.25);
    curve.emplace_back(q.x(), q.y(), front, 1.0 - 0.8 * std::max(front, away));
  }
  HolderEdge edge{std::vector<double>(camera.width, -1.0), std::vector<double>(camera.width, 0.0),
                  std::vector<double>(camera.width, 1.0)};
  if (curve.size() < 2) return edge;  // not in view: no holder
  if (curve.front().x() > curve.back().x()) std::reverse(curve.begin(), curve.end());
  std::size_t k = 0;
  for (int x = 0; x < camera.width; ++x) {
    while (k + 2 < curve.size() && curve[k + 1].x() < x) ++k;
    const Eigen::Vector4d &a = curve[k], &b = curve[k + 1];
    const double w = b.x() > a.x() ? std::clamp((x - a.x()) / (b.x() - a.x()), 0.0, 1.0) : 0.0;
    edge.rows[x] = a.y() + w * (b.y() - a.y());
    edge.front[x] = a.z() + w * (b.z() - a.z());
    edge.mirror[x] = a.w() + w * (b.w() - a.w());
  }
  return edge;
}

// The crazed glue film on the plate where the lights mirror in it: a network of fine cracks (the
// contour lines of a noise at two scales, each a few pixels wide), 1 on a crack, 0 between.
double Cracks(double x, double y, double salt) {
  double crack = 0.0;
  for (const auto& [scale, weight] : {std::pair(16.0, 1.0), std::pair(7.0, 0.6)}) {
    const double n = ValueNoise(Eigen::Vector3d(x / scale, y / (0.6 * scale), salt + scale));
    const double ridge = 1.0 - std::abs(2.0 * n - 1.0);
    crack = std::max(crack, weight * std::clamp((ridge - 0.84) / 0.10, 0.0, 1.0));
  }
  return crack;
}

// The holder of that edge and reflectance, with where and how much it mirrors the fly (each
// pixel above the edge the row as far below it, dimmer further up), for an image of `rows`.
HolderView Mirror(const HolderEdge& holder_edge, int rows, double reflectance) {
  constexpr double kFadePx = 80.0;  // e-folding distance above the edge
  const std::vector<double>& edge = holder_edge.rows;
  HolderView holder{edge, reflectance, {}, {}};
  const int cols = static_cast<int>(edge.size());
  const int lowest = std::min(rows, static_cast<int>(std::ceil(*std::max_element(edge.begin(), edge.end()))));
  if (lowest <= 0) return holder;
  holder.mirrored_row.create(lowest, cols, CV_32SC1);
  holder.strength.create(lowest, cols, CV_64FC1);
  for (int y = 0; y < lowest; ++y) {
    int* source = holder.mirrored_row.ptr<int>(y);
    double* strength = holder.strength.ptr<double>(y);
    for (int x = 0; x < cols; ++x) {
      const double above_edge = edge[x] - y;
      source[x] = above_edge <= 0.0 ? -1 : static_cast<int>(std::lround(edge[x] + above_edge));
      if (source[x] >= rows) source[x] = -1;
      strength[x] = reflectance * holder_edge.mirror[x] * std::exp(-above_edge / kFadePx);
    }
  }
  return holder;
}

}  // namespace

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
  // To the side cameras the plate is nearly black but for the fly's reflection and a few
  // lights, dimmer than to the others and not saturating (the sample's cameras 1 and 5).
  const double dark = 0.45 + 0.55 * shine, lit = std::max(shine, 0.55);
  // Seen from the front, the lights are mirrored at a grazing angle, all along the edge: a thin
  // bright line there instead of the bands above it (the sample's front camera).
  const double frontal = std::pow(obliquity, 8);
  const double side = std::max(0.0, 1.0 - std::pow(obliquity / 0.35, 2));
  const HolderEdge holder_edge = HolderEdgeRows(camera, scene, towards_camera, side);
  const std::vector<double>& edge = holder_edge.rows;
  // The rig's lights mirrored in the glossy plate: one to three long bright bands along the
  // edge, tilted to it, each tapering to its rounded ends, flat and saturating at its core with a
  // crisp rim on the side towards the edge and feathered into streaks on the other, and broken up
  // by the cracks of the glue film it lies on, which shows as a mottled strip on either side of
  // it, as in the sample's oblique views; where they lie is the camera's (the lights do not
  // move).
  struct Highlight {
    double centre, half_length;  // columns
    double height, thickness;    // rows above the edge; half-thickness at the middle
    double slope;                // rows it climbs per column
    double peak;
  };
  std::vector<Highlight> highlights;
  cv::RNG lights(0x5eed + 7919 * static_cast<std::uint64_t>(camera.id));
  double total = 0.0;  // their lengths, together
  for (int count = 1 + lights.uniform(0, 3), k = 0; k < count; ++k) {
    highlights.push_back({lights.uniform(0.0, static_cast<double>(width)), lights.uniform(80.0, 300.0),
                          lights.uniform(8.0, 60.0), lights.uniform(4.0, 28.0), lights.uniform(-0.25, 0.25),
                          lights.uniform(0.5, 1.3)});
    total += 2.0 * highlights.back().half_length;
  }
  // No more of them than the sample's cameras show: together at most kMostLit long (the sample's
  // camera 6 shows one short highlight; drawn freely, this rig's lights gave it three, 1,430 px).
  constexpr double kMostLit = 800.0;  // px
  if (total > kMostLit)
    for (Highlight& h : highlights) h.half_length *= kMostLit / total;
  const int lowest = static_cast<int>(std::ceil(*std::max_element(edge.begin(), edge.end())));
  for (int y = 0; y < std::min(height, lowest); ++y) {
    float* row = shade.ptr<float>(y);
    for (int x = 0; x < width; ++x) {
      const double above_edge = edge[x] - y;
      if (above_edge <= 0.0) continue;
      const double patches = std::pow(ValueNoise(Eigen::Vector3d(x / 60.0, 0.5, camera.id)), 2.0);
      const double rim = std::exp(-std::pow((above_edge - 2.0 - frontal) / (1.5 + frontal), 2)) *
                         (0.25 * patches + frontal * (0.6 + 0.3 * patches));
      double highlight = 0.0, film = 0.0, level = 0.0;  // level: rows above the band's axis
      for (const Highlight& h : highlights) {
        const double along = (x - h.centre) / h.half_length;
        if (std::abs(along) >= 1.0) continue;
        const double taper = 1.0 - along * along;
        const double offset = above_edge - h.height - h.slope * (x - h.centre);
        const double across = offset / (h.thickness * std::sqrt(taper) + 0.5);
        const double across2 = across * across;
        // Crisp on its side towards the edge, feathered on the other into streaks along it.
        const double profile =
            across <= 0.0
                ? std::exp(-across2 * std::abs(across))
                : std::exp(-1.2 * across) *
                      (0.3 +
                       0.7 * std::pow(ValueNoise(Eigen::Vector3d(x / 70.0, offset / 1.4, 21.0 + camera.id)),
                                      1.5));
        highlight += h.peak * taper * profile;
        const double f = taper * std::exp(-across2 * (1.0 / 5.0));
        if (f > film) film = f, level = offset;
      }
      double crack = 0.0, fibres = 1.0;
      if (film > 0.01) {
        // Cracked in patches, and streaked along the band by its fibres.
        const double patch = std::clamp(
            (ValueNoise(Eigen::Vector3d(x / 45.0, y / 25.0, 7.0 + camera.id)) - 0.4) / 0.25, 0.0, 1.0);
        crack = film * patch * Cracks(x, y, 5.0 + camera.id);
        fibres = 0.8 + 0.3 * ValueNoise(Eigen::Vector3d(x / 45.0, level / 1.6, 9.0 + camera.id));
      }
      film *= (1.0 - frontal) * lit;
      highlight *= (1.0 - frontal) * lit * (1.0 - 0.6 * crack) * fibres;
      // Faint long reflections on the holder's underside, brightest near its edge.
      const double streak = std::pow(ValueNoise(Eigen::Vector3d(x / 200.0, y / 9.0, 3.0 + camera.id)), 4.0) *
                            std::exp(-above_edge / 35.0);
      const double plate =
          dark * (0.08 + 0.12 * ValueNoise(Eigen::Vector3d(x / 120.0, y / 60.0, 1.5))) +
          sheen * (0.7 + 0.3 * ValueNoise(Eigen::Vector3d(x / 150.0, y / 60.0, 11.0 + camera.id))) + rim +
          film * 0.2 * (ValueNoise(Eigen::Vector3d(x / 8.0, y / 3.5, 13.0 + camera.id)) - 0.6 * crack) +
          1.1 * highlight + 0.15 * streak;
      // The front part, where there is one: a dim, even grey, darkening towards its rim and
      // fading into the black over its last 20 rows (the sample's camera 1: grey 20-55 ahead of
      // the face, ~60 at the top).
      const double front = holder_edge.front[x];
      const double clear =
          front <= 0.0
              ? 0.0
              : (0.07 + 0.10 * std::min(1.0, above_edge / 150.0)) * std::min(1.0, above_edge / 20.0) *
                    (0.75 + 0.5 * ValueNoise(Eigen::Vector3d(x / 50.0, y / 35.0, 17.0 + camera.id)));
      row[x] = static_cast<float>((1.0 - front) * plate + front * clear);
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
  // makes its outline ragged, and whose loose grain at the outline fades into the black over
  // kFoamEdge (the sample's side views show no sharper edge than that); speckled, with sparse
  // bright flecks and dark pits. (Its grain is a function of the surface point under the ray's
  // closest approach, in world coordinates, so that the cameras see the same ball.)
  {
    constexpr double kGrain = 0.04;     // units of the calibration
    constexpr double kFoamEdge = 0.05;  // units of the calibration, inwards from the outline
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
        const double fade = std::min(1.0, (radius - miss) * (1.0 / kFoamEdge));
        write(x, y, p.z(), 0.80 * light * value * fade);
      }
    }
  }
  // The fly shows in the holder where the holder is dark, to the side cameras; in the oblique and
  // front ones the sheen outshines it.
  return Mirror(holder_edge, height, 0.7 * (1.0 - shine));
}

// The fly mirrored in the holder's glossy underside: above the edge, each pixel takes the fly's
// grey as far below the edge as it is above, dimmer further up, blurred by the gloss. In the
// sample the holder above the fly glows nearly as bright as the fly in the side cameras, where
// the holder is otherwise dark.
cv::Rect ReflectFly(const HolderView& holder, const cv::Rect& fly, RenderBuffers& b) {
  constexpr int kGlossPx = 13;       // the blur of the reflection: twice a box this wide (sigma 5.3 px)
  constexpr int kMargin = kGlossPx;  // how far beyond the mirrored columns the blur spreads them
  const std::vector<double>& edge = holder.edge;
  const int lowest = holder.mirrored_row.rows;
  const cv::Rect columns_of_fly = fly & cv::Rect(0, 0, b.shade.cols, b.shade.rows);
  if (lowest <= 0 || holder.reflectance <= 0.0 || columns_of_fly.empty()) return {};
  b.reflection.create(lowest, b.shade.cols, CV_32FC1);
  // Zero over the fly's columns and as far beyond as the blur below writes (kMargin) and reads
  // (half its box further).
  const int reach = kMargin + kGlossPx / 2 + 1;
  const int clear_first = std::max(0, columns_of_fly.x - reach);
  b.reflection.colRange(clear_first, std::min(b.shade.cols, columns_of_fly.br().x + reach)).setTo(0.0f);
  int first = b.shade.cols, last = -1;  // the columns the fly is mirrored in
  for (int y = 0; y < lowest; ++y) {
    float* row = b.reflection.ptr<float>(y);
    const int* source = holder.mirrored_row.ptr<int>(y);
    const double* strength = holder.strength.ptr<double>(y);
    for (int x = columns_of_fly.x; x < columns_of_fly.br().x; ++x) {
      if (source[x] < 0 || b.surface.at<std::int16_t>(source[x], x) < 0) continue;
      row[x] = static_cast<float>(strength[x] * b.shade.at<float>(source[x], x));
      first = std::min(first, x), last = std::max(last, x);
    }
  }
  if (last < 0) return {};
  // Blurred and added over those columns only, and as far as the blur spreads them.
  first = std::max(0, first - kMargin), last = std::min(b.shade.cols - 1, last + kMargin);
  cv::Mat columns = b.reflection.colRange(first, last + 1);
  for (int pass = 0; pass < 2; ++pass) cv::blur(columns, columns, cv::Size(kGlossPx, kGlossPx));
  for (int y = 0; y < lowest; ++y) {
    const float* r = b.reflection.ptr<float>(y);
    float* s = b.shade.ptr<float>(y);
    const std::int16_t* fly_here = b.surface.ptr<std::int16_t>(y);
    for (int x = first; x <= last; ++x)
      if (edge[x] - y > 0.0 && fly_here[x] < 0) s[x] += r[x];  // behind the fly, not over it
  }
  return {first, 0, last - first + 1, lowest};
}

}  // namespace df3d::synth
