#include "df3d/geometry/rig.h"

#include "df3d/util/error.h"

namespace df3d {

std::vector<int> Rig::CameraIds() const {
  std::vector<int> ids;
  ids.reserve(cameras.size());
  for (const auto& camera : cameras) ids.push_back(camera.id);
  return ids;
}

int Rig::CameraIndex(int id) const {
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

VisibilityMask ComputeVisibility(const Rig& rig, const Skeleton& skeleton) {
  VisibilityMask visible = VisibilityMask::Constant(rig.num_cameras(), skeleton.num_joints(), false);
  for (int c = 0; c < rig.num_cameras(); ++c) {
    for (const auto& limb_name : rig.cameras[c].sees) {
      const int limb = skeleton.LimbIndex(limb_name);
      if (limb < 0) {
        ThrowInputError("rig '{}': camera {} sees limb '{}', which skeleton '{}' does not have", rig.name,
                        rig.cameras[c].id, limb_name, skeleton.name());
      }
      for (const int joint : skeleton.limbs()[limb].joints) visible(c, joint) = true;
    }
  }
  return visible;
}

}  // namespace df3d
