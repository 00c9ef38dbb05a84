// The paper's self-supervision: frames whose corrected 3D pose reprojects well become 2D labels
// for the next round of training (`df3d labels`, then `df3d train`).
#pragma once

#include <vector>

#include "df3d/geometry/camera.h"
#include "df3d/io/config_files.h"
#include "df3d/io/points2d.h"
#include "df3d/io/points3d.h"

namespace df3d {

struct SelfLabelOptions {
  double max_error_px = 5.0;  // every joint's mean reprojection error must be within this
  int min_cameras = 2;        // and every joint seen by at least this many cameras
};

struct SelfLabels {
  std::vector<Detection2D> labels;  // each kept frame's 3D joints projected into the cameras that see them
  int frames_kept = 0;
  int frames = 0;
};

// Labels inside the image only; cameras by id from `cameras`, which must hold every rig camera.
SelfLabels MakeSelfLabels(const Points3D& points, const CameraGroup& cameras, const RigSetup& setup,
                          const SelfLabelOptions& options);

}  // namespace df3d
