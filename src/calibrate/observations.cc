#include "df3d/calibrate/observations.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "df3d/util/error.h"
#include "df3d/util/parallel.h"
#include "df3d/util/stats.h"

namespace df3d {
namespace {

// Tracks are triangulated in chunks: one handed-out index per point would cost more than the work.
constexpr std::size_t kChunk = 512;

}  // namespace

ObservationSet GroupObservations(std::span<const Detection2D> detections, const CameraGroup& cameras,
                                 const std::string& origin, const std::string& calibration_origin) {
  std::unordered_map<int, int> camera_index;
  for (std::size_t i = 0; i < cameras.cameras.size(); ++i)
    camera_index[cameras.cameras[i].id] = static_cast<int>(i);

  std::vector<int> order(detections.size());
  std::iota(order.begin(), order.end(), 0);
  for (const Detection2D& d : detections) {
    if (!camera_index.contains(d.camera)) {
      ThrowInputError("{}: camera {} has detections (frame {}) but {} has no camera {}", origin, d.camera,
                      d.frame, calibration_origin, d.camera);
    }
    if (!std::isfinite(d.x) || !std::isfinite(d.y)) {
      ThrowInputError("{}: frame {}, camera {}, joint {}: the detection is not a finite pixel", origin,
                      d.frame, d.camera, d.joint);
    }
  }
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    const Detection2D& x = detections[a];
    const Detection2D& y = detections[b];
    if (x.frame != y.frame) return x.frame < y.frame;
    if (x.joint != y.joint) return x.joint < y.joint;
    return x.camera < y.camera;
  });

  ObservationSet set;
  set.observations.reserve(detections.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Detection2D& d = detections[order[k]];
    if (set.tracks.empty() || set.tracks.back().frame != d.frame || set.tracks.back().joint != d.joint) {
      set.tracks.push_back({d.frame, d.joint, static_cast<int>(set.observations.size()), 0});
    } else if (detections[order[k - 1]].camera == d.camera) {
      ThrowInputError("{}: frame {}, camera {}, joint {} is detected twice", origin, d.frame, d.camera,
                      d.joint);
    }
    set.observations.push_back({camera_index.at(d.camera), {d.x, d.y}, d.score});
    ++set.tracks.back().count;
  }
  if (!set.tracks.empty()) {
    set.first_frame = set.tracks.front().frame;
    set.last_frame = set.tracks.back().frame;
  }
  set.inlier.assign(set.observations.size(), 1);
  return set;
}

ObservationSet SelectFrames(const ObservationSet& set, int max_frames) {
  std::vector<int> frames;
  for (const Track& track : set.tracks) {
    if (frames.empty() || frames.back() != track.frame) frames.push_back(track.frame);
  }
  if (max_frames <= 0 || static_cast<int>(frames.size()) <= max_frames) return set;
  std::vector<char> chosen(frames.size(), 0);
  for (int k = 0; k < max_frames; ++k) {
    chosen[static_cast<std::size_t>((k + 0.5) * frames.size() / max_frames)] = 1;
  }
  ObservationSet subset;
  std::size_t f = 0;
  for (const Track& track : set.tracks) {
    while (frames[f] != track.frame) ++f;
    if (!chosen[f]) continue;
    Track copy = track;
    copy.begin = subset.num_observations();
    subset.tracks.push_back(copy);
    for (int i = track.begin; i < track.begin + track.count; ++i) {
      subset.observations.push_back(set.observations[i]);
      subset.inlier.push_back(set.inlier[i]);
    }
  }
  subset.first_frame = subset.tracks.front().frame;
  subset.last_frame = subset.tracks.back().frame;
  return subset;
}

std::vector<TriangulatedPoint> TriangulateTracks(const ObservationSet& set, const Triangulator& triangulator,
                                                 bool inliers_only, int threads) {
  std::vector<TriangulatedPoint> points(set.tracks.size());
  const std::size_t chunks = (set.tracks.size() + kChunk - 1) / kChunk;
  ParallelFor(chunks, threads, [&](std::size_t chunk) {
    PointObservation selected[kMaxTriangulationCameras];
    const std::size_t end = std::min(set.tracks.size(), (chunk + 1) * kChunk);
    for (std::size_t t = chunk * kChunk; t < end; ++t) {
      const Track& track = set.tracks[t];
      if (!inliers_only) {
        points[t] = triangulator.Triangulate(set.Of(track));
        continue;
      }
      int n = 0;
      std::uint32_t index_of[kMaxTriangulationCameras];
      for (int i = 0; i < track.count; ++i) {
        if (!set.inlier[track.begin + i]) continue;
        index_of[n] = static_cast<std::uint32_t>(i);
        selected[n++] = set.observations[track.begin + i];
      }
      TriangulatedPoint point = triangulator.Triangulate({selected, static_cast<std::size_t>(n)});
      // Report the cameras used as bits of the whole track.
      std::uint32_t used = 0;
      for (int i = 0; i < n; ++i) {
        if (point.used >> i & 1u) used |= 1u << index_of[i];
      }
      point.used = used;
      points[t] = point;
    }
  });
  return points;
}

ReprojectionStats ComputeReprojectionStats(const ObservationSet& set, const Triangulator& triangulator,
                                           std::span<const TriangulatedPoint> points, bool used_only) {
  DF3D_CHECK(points.size() == set.tracks.size());
  const std::size_t cameras = triangulator.cameras().cameras.size();
  ReprojectionStats stats;
  stats.mean_px.assign(cameras, 0.0);
  stats.count.assign(cameras, 0);
  std::vector<double> errors;
  errors.reserve(set.observations.size());
  double sum = 0.0, sum2 = 0.0;
  for (std::size_t t = 0; t < set.tracks.size(); ++t) {
    if (!points[t].ok) continue;
    const Track& track = set.tracks[t];
    for (int i = track.begin; i < track.begin + track.count; ++i) {
      if (used_only && !(points[t].used >> (i - track.begin) & 1u)) continue;
      const double e = triangulator.ReprojectionError(points[t].position, set.observations[i]);
      const int c = set.observations[i].camera;
      stats.mean_px[c] += e;
      ++stats.count[c];
      errors.push_back(e);
      sum += e;
      sum2 += e * e;
    }
  }
  for (std::size_t c = 0; c < cameras; ++c) {
    stats.mean_px[c] =
        stats.count[c] > 0 ? stats.mean_px[c] / stats.count[c] : std::numeric_limits<double>::quiet_NaN();
  }
  stats.total = static_cast<int>(errors.size());
  if (!errors.empty()) {
    stats.overall_mean_px = sum / errors.size();
    stats.overall_rmse_px = std::sqrt(sum2 / errors.size());
    stats.overall_median_px = Median(std::move(errors));
  }
  return stats;
}

}  // namespace df3d
