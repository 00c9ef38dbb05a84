// A synthetic recording without images: the fly's keypoints in the world, the true and the
// roughly measured cameras, and the 2D truth. For tests and benchmarks of the stages after
// pose2d, where rendering would only cost time.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "df3d/geometry/camera.h"
#include "df3d/io/config_files.h"
#include "df3d/synth/behaviour.h"
#include "df3d/synth/detections.h"
#include "df3d/synth/fly.h"
#include "df3d/synth/scene.h"

namespace df3d::synth {

// The poses the bouts' generators make (GeneratePoses), each put on the fly's ball
// (FlyModel::OnBall): the poses of every synthetic experiment, rendered or not.
std::vector<FlyPose> PosesOnBall(const FlyModel& fly, const std::vector<Bout>& bouts, double fps,
                                 std::uint64_t seed);

// Keypoints of `poses` in the world, frames x skeleton joints. Throws InputError if the skeleton
// names a joint the synthetic fly does not have.
std::vector<std::vector<Eigen::Vector3d>> WorldKeypoints(const FlyModel& fly, const BodyFrame& body,
                                                         const std::vector<FlyPose>& poses,
                                                         const Skeleton& skeleton);

struct Recording {
  std::vector<std::vector<Eigen::Vector3d>> keypoints;  // frames x joints, world
  CameraGroup true_cameras;
  CameraGroup rough_cameras;
  // Projections by the true cameras; visible where the rig's camera sees the joint's limb and it
  // lands inside the image (no depth test: that needs the renderer).
  Truth2D truth;
};

// `frames` frames of `behaviour` for fly and rig `seed`.
Recording MakeRecording(const RigSetup& setup, Behaviour behaviour, int frames, std::uint64_t seed);

}  // namespace df3d::synth
