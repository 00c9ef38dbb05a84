// 2D detections grouped by 3D point: one track per (frame, joint), holding the detections of
// that joint in that frame by every camera. What triangulation and bundle adjustment work on.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "df3d/geometry/camera.h"
#include "df3d/geometry/triangulation.h"
#include "df3d/io/points2d.h"

namespace df3d {

struct Track {
  int frame = 0;
  int joint = 0;
  // Range [begin, begin + count) of ObservationSet::observations, cameras ascending.
  int begin = 0;
  int count = 0;
};

struct ObservationSet {
  // Sorted by (frame, joint).
  std::vector<Track> tracks;
  // PointObservation::camera is an index into the calibration's cameras.
  std::vector<PointObservation> observations;
  // Per observation: still trusted (outlier tests clear it).
  std::vector<char> inlier;
  // Frames spanned: first and last frame of any track.
  int first_frame = 0;
  int last_frame = -1;

  std::span<const PointObservation> Of(const Track& track) const {
    return {observations.data() + track.begin, static_cast<std::size_t>(track.count)};
  }
  int num_observations() const { return static_cast<int>(observations.size()); }
};

// Groups detections by (frame, joint). Throws InputError naming `origin` (the detections' file)
// and the camera if a detection's camera is not in `cameras`; non-finite coordinates are
// rejected the same way, naming the frame and joint.
ObservationSet GroupObservations(std::span<const Detection2D> detections, const CameraGroup& cameras,
                                 const std::string& origin, const std::string& calibration_origin);

// The tracks of at most `max_frames` frames spread evenly over the recording (all if it has no
// more), with their observations and inlier flags.
ObservationSet SelectFrames(const ObservationSet& set, int max_frames);

// Triangulates every track (from its inlier observations when `inliers_only`), on `threads`
// threads (0 = every core).
std::vector<TriangulatedPoint> TriangulateTracks(const ObservationSet& set, const Triangulator& triangulator,
                                                 bool inliers_only, int threads);

// Reprojection error statistics of triangulated tracks, per camera and over all.
struct ReprojectionStats {
  // Per camera index: mean L2 error (pixels, NaN without detections), detections counted.
  std::vector<double> mean_px;
  std::vector<int> count;
  double overall_mean_px = std::numeric_limits<double>::quiet_NaN();
  double overall_median_px = std::numeric_limits<double>::quiet_NaN();
  double overall_rmse_px = std::numeric_limits<double>::quiet_NaN();
  int total = 0;
};

// Errors of every observation (or only those each point was triangulated from, its `used` bits)
// against the triangulated points; tracks that could not be triangulated count nowhere.
ReprojectionStats ComputeReprojectionStats(const ObservationSet& set, const Triangulator& triangulator,
                                           std::span<const TriangulatedPoint> points, bool used_only);

}  // namespace df3d
