// The keypoints of an animal and the bones between them, as read from configs/skeleton_*.toml.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace df3d {

// A chain of joints (a leg, the stripes of the abdomen); consecutive joints share a bone.
struct Limb {
  std::string name;
  std::vector<int> joints;
};

class Skeleton {
 public:
  // Builds and checks a skeleton; throws InputError (prefixed by `origin`, a file name) if a
  // joint is named twice, a limb or bone names an unknown joint, or a limb is named twice.
  Skeleton(std::string name, std::vector<std::string> joints, std::vector<Limb> limbs,
           std::vector<std::pair<int, int>> extra_bones, std::vector<std::string> mirror_prefixes,
           const std::string& origin = "skeleton");

  const std::string& name() const { return name_; }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<std::string>& joint_names() const { return joints_; }
  const std::string& joint_name(int joint) const { return joints_.at(joint); }
  // Index of the joint called `name`, or -1.
  int JointIndex(std::string_view name) const;

  const std::vector<Limb>& limbs() const { return limbs_; }
  // Index of the limb called `name`, or -1.
  int LimbIndex(std::string_view name) const;
  // Every bone: the chains of the limbs, then the extra bones.
  const std::vector<std::pair<int, int>>& bones() const { return bones_; }
  // The mirror image of each joint (RF_* <-> LF_*), or the joint itself if it has none.
  const std::vector<int>& mirror() const { return mirror_; }

 private:
  std::string name_;
  std::vector<std::string> joints_;
  std::vector<Limb> limbs_;
  std::vector<std::pair<int, int>> bones_;
  std::vector<int> mirror_;
};

// The joints named by `patterns`: comma-separated joint names, each may hold '*' for any text
// ("*_body_coxa"); empty text names none. Throws InputError naming `origin` and the pattern
// if a pattern matches no joint.
std::vector<int> MatchJoints(const Skeleton& skeleton, std::string_view patterns, const std::string& origin);

}  // namespace df3d
