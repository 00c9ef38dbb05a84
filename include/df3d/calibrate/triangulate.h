// Triangulation of a whole recording: every (frame, joint) seen by two or more cameras becomes a
// row of points3d.csv, with its mean reprojection error, the cameras used and their mean score.
#pragma once

#include <string>
#include <vector>

#include "df3d/calibrate/observations.h"
#include "df3d/geometry/skeleton.h"
#include "df3d/io/points3d.h"

namespace df3d {

struct TriangulateOptions {
  TriangulationOptions triangulation;
  // Rows of the output: frames 0 .. frames - 1 when > 0, else the detections' first to last frame.
  int frames = 0;
  int threads = 0;  // 0 = every core
};

struct TriangulateResult {
  Points3D points;
  ReprojectionStats stats;  // of the detections used
  int tracks = 0;           // (frame, joint) pairs with detections
  int triangulated = 0;
  // Joints never triangulated in any frame, one line each.
  std::vector<std::string> warnings;
};

// Throws InputError if a detection's frame is outside the requested frames.
TriangulateResult TriangulateDetections(const ObservationSet& set, const CameraGroup& cameras,
                                        const Skeleton& skeleton, const TriangulateOptions& options);

}  // namespace df3d
