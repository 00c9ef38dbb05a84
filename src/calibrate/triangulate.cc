#include "df3d/calibrate/triangulate.h"

#include <fmt/core.h>

#include <numeric>

#include "df3d/util/error.h"

namespace df3d {

TriangulateResult TriangulateDetections(const ObservationSet& set, const CameraGroup& cameras,
                                        const Skeleton& skeleton, const TriangulateOptions& options) {
  const int first = options.frames > 0 ? 0 : set.first_frame;
  const int rows = options.frames > 0 ? options.frames : std::max(0, set.last_frame - set.first_frame + 1);
  if (options.frames > 0 && set.last_frame >= options.frames) {
    ThrowInputError("triangulate: detections of frame {}, but the experiment has frames 0..{}",
                    set.last_frame, options.frames - 1);
  }
  const Triangulator triangulator(cameras, options.triangulation);
  const std::vector<TriangulatedPoint> points = TriangulateTracks(set, triangulator, false, options.threads);

  TriangulateResult result;
  result.tracks = static_cast<int>(set.tracks.size());
  result.points = Points3D::Unknown(rows, skeleton.num_joints());
  std::iota(result.points.fnum.begin(), result.points.fnum.end(), first);
  std::vector<int> per_joint(skeleton.num_joints(), 0);
  for (std::size_t t = 0; t < set.tracks.size(); ++t) {
    const TriangulatedPoint& p = points[t];
    if (!p.ok) continue;
    const Track& track = set.tracks[t];
    const int row = track.frame - first;
    result.points.SetPosition(row, track.joint, p.position);
    result.points.error(row, track.joint) = p.error_px;
    result.points.score(row, track.joint) = p.score;
    result.points.ncams(row, track.joint) = p.num_used;
    ++per_joint[track.joint];
    ++result.triangulated;
  }
  result.stats = ComputeReprojectionStats(set, triangulator, points, true);
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (per_joint[j] == 0) {
      result.warnings.push_back(
          fmt::format("joint {} is never seen by two cameras that agree: it is NaN in every frame",
                      skeleton.joint_name(j)));
    }
  }
  return result;
}

}  // namespace df3d
