#include "df3d/pose2d/self_labels.h"

#include <cmath>

#include "df3d/util/error.h"

namespace df3d {

SelfLabels MakeSelfLabels(const Points3D& points, const CameraGroup& cameras, const RigSetup& setup,
                          const SelfLabelOptions& options) {
  SelfLabels out;
  out.frames = points.num_frames();
  const int joints = setup.skeleton.num_joints();
  for (int row = 0; row < points.num_frames(); ++row) {
    bool good = true;
    for (int j = 0; j < joints && good; ++j) {
      good = std::isfinite(points.x(row, j)) && points.error(row, j) <= options.max_error_px &&
             points.ncams(row, j) >= options.min_cameras;
    }
    if (!good) continue;
    ++out.frames_kept;
    for (std::size_t c = 0; c < setup.rig.cameras.size(); ++c) {
      const int id = setup.rig.cameras[c].id;
      const Camera* camera = cameras.Find(id);
      if (camera == nullptr) ThrowInputError("labels: the calibration has no camera {} (the rig has it)", id);
      for (int j = 0; j < joints; ++j) {
        if (!setup.visible(static_cast<int>(c), j)) continue;
        const Eigen::Vector2d p = camera->Project(points.Position(row, j));
        if (!(p.x() >= 0 && p.y() >= 0 && p.x() <= setup.rig.image_width - 1 &&
              p.y() <= setup.rig.image_height - 1)) {
          continue;
        }
        out.labels.push_back({points.fnum[row], id, j, p.x(), p.y(), 1.0});
      }
    }
  }
  return out;
}

}  // namespace df3d
