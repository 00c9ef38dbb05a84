#include "df3d/synth/recording.h"

#include "df3d/util/error.h"

namespace df3d::synth {

std::vector<std::vector<Eigen::Vector3d>> WorldKeypoints(const FlyModel& fly, const BodyFrame& body,
                                                         const std::vector<FlyPose>& poses,
                                                         const Skeleton& skeleton) {
  std::vector<std::vector<Eigen::Vector3d>> keypoints(poses.size());
  for (std::size_t f = 0; f < poses.size(); ++f) {
    keypoints[f].assign(skeleton.num_joints(), Eigen::Vector3d::Zero());
    std::vector<bool> found(skeleton.num_joints(), false);
    for (const auto& [name, point] : fly.Keypoints(poses[f])) {
      const int j = skeleton.JointIndex(name);
      if (j >= 0) {
        keypoints[f][j] = body.ToWorld(point);
        found[j] = true;
      }
    }
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      if (!found[j]) {
        ThrowInputError(
            "synth: the synthetic fly has no joint '{}' of skeleton '{}' (it makes DeepFly3D's 38)",
            skeleton.joint_name(j), skeleton.name());
      }
    }
  }
  return keypoints;
}

std::vector<FlyPose> PosesOnBall(const FlyModel& fly, const std::vector<Bout>& bouts, double fps,
                                 std::uint64_t seed) {
  std::vector<FlyPose> poses = GeneratePoses(bouts, fps, seed);
  for (FlyPose& pose : poses) pose = fly.OnBall(pose);
  return poses;
}

Recording MakeRecording(const RigSetup& setup, Behaviour behaviour, int frames, std::uint64_t seed) {
  const Rig& rig = setup.rig;
  const FlyModel fly(seed);
  const std::vector<FlyPose> poses =
      PosesOnBall(fly, PlanBehaviour(behaviour, frames, rig.fps, seed), rig.fps, seed);
  Recording recording;
  recording.keypoints = WorldKeypoints(fly, AnimalFrame(rig), poses, setup.skeleton);
  recording.true_cameras = TrueCameras(rig, seed);
  recording.rough_cameras = RoughCameras(rig, recording.true_cameras, seed);
  const int n = static_cast<int>(poses.size());
  Truth2D& truth = recording.truth;
  truth = {n, rig.num_cameras(), setup.skeleton.num_joints(), {}, {}};
  truth.pixel.resize(static_cast<std::size_t>(n) * truth.cameras * truth.joints);
  truth.visible.assign(truth.pixel.size(), 0);
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < truth.cameras; ++c) {
      const Camera& camera = recording.true_cameras.cameras[c];
      for (int j = 0; j < truth.joints; ++j) {
        const std::size_t i = truth.Index(f, c, j);
        truth.pixel[i] = camera.Project(recording.keypoints[f][j]);
        const Eigen::Vector2d& p = truth.pixel[i];
        truth.visible[i] = setup.visible(c, j) && p.x() >= 0 && p.y() >= 0 && p.x() <= rig.image_width - 1 &&
                           p.y() <= rig.image_height - 1;
      }
    }
  }
  return recording;
}

}  // namespace df3d::synth
