#include "df3d/geometry/skeleton.h"

#include <algorithm>
#include <set>

#include "df3d/util/error.h"

namespace df3d {

Skeleton::Skeleton(std::string name, std::vector<std::string> joints, std::vector<Limb> limbs,
                   std::vector<std::pair<int, int>> extra_bones, std::vector<std::string> mirror_prefixes,
                   const std::string& origin)
    : name_(std::move(name)), joints_(std::move(joints)), limbs_(std::move(limbs)) {
  if (joints_.empty()) ThrowInputError("{}: the skeleton has no joints", origin);
  std::set<std::string> seen;
  for (const auto& joint : joints_) {
    if (joint.empty()) ThrowInputError("{}: a joint has an empty name", origin);
    if (!seen.insert(joint).second) ThrowInputError("{}: joint '{}' is listed twice", origin, joint);
  }
  const auto check_joint = [&](int joint, const std::string& where) {
    if (joint < 0 || joint >= num_joints()) {
      ThrowInputError("{}: {} refers to joint {}, but there are {} joints", origin, where, joint,
                      num_joints());
    }
  };
  std::set<std::string> limb_names;
  for (const auto& limb : limbs_) {
    if (!limb_names.insert(limb.name).second) {
      ThrowInputError("{}: limb '{}' is listed twice", origin, limb.name);
    }
    if (limb.joints.empty()) ThrowInputError("{}: limb '{}' has no joints", origin, limb.name);
    for (std::size_t i = 0; i < limb.joints.size(); ++i) {
      check_joint(limb.joints[i], "limb '" + limb.name + "'");
      if (i > 0) bones_.emplace_back(limb.joints[i - 1], limb.joints[i]);
    }
  }
  for (const auto& [a, b] : extra_bones) {
    check_joint(a, "extra_bones");
    check_joint(b, "extra_bones");
    if (a == b) ThrowInputError("{}: a bone joins joint '{}' to itself", origin, joints_[a]);
    bones_.emplace_back(a, b);
  }

  mirror_.resize(joints_.size());
  for (int j = 0; j < num_joints(); ++j) {
    mirror_[j] = j;
    if (mirror_prefixes.size() != 2) continue;
    for (int side = 0; side < 2; ++side) {
      const std::string& from = mirror_prefixes[side];
      const std::string& to = mirror_prefixes[1 - side];
      if (joints_[j].rfind(from, 0) == 0) {
        const int other = JointIndex(to + joints_[j].substr(from.size()));
        if (other >= 0) mirror_[j] = other;
      }
    }
  }
  if (!mirror_prefixes.empty() && mirror_prefixes.size() != 2) {
    ThrowInputError("{}: mirror_prefixes must name two prefixes, e.g. [\"R\", \"L\"]", origin);
  }
}

int Skeleton::JointIndex(std::string_view name) const {
  const auto it = std::find(joints_.begin(), joints_.end(), name);
  return it == joints_.end() ? -1 : static_cast<int>(it - joints_.begin());
}

int Skeleton::LimbIndex(std::string_view name) const {
  for (std::size_t i = 0; i < limbs_.size(); ++i) {
    if (limbs_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

// Whether `text` matches `pattern`, in which '*' stands for any run of characters.
bool GlobMatch(std::string_view pattern, std::string_view text) {
  if (pattern.empty()) return text.empty();
  if (pattern.front() == '*') {
    for (std::size_t skip = 0; skip <= text.size(); ++skip) {
      if (GlobMatch(pattern.substr(1), text.substr(skip))) return true;
    }
    return false;
  }
  return !text.empty() && pattern.front() == text.front() && GlobMatch(pattern.substr(1), text.substr(1));
}

}  // namespace

std::vector<int> MatchJoints(const Skeleton& skeleton, std::string_view patterns, const std::string& origin) {
  std::vector<char> chosen(skeleton.num_joints(), 0);
  std::size_t start = 0;
  while (start < patterns.size()) {
    std::size_t end = patterns.find(',', start);
    if (end == std::string_view::npos) end = patterns.size();
    std::string_view pattern = patterns.substr(start, end - start);
    while (!pattern.empty() && pattern.front() == ' ') pattern.remove_prefix(1);
    while (!pattern.empty() && pattern.back() == ' ') pattern.remove_suffix(1);
    start = end + 1;
    if (pattern.empty()) continue;
    bool any = false;
    for (int j = 0; j < skeleton.num_joints(); ++j) {
      if (GlobMatch(pattern, skeleton.joint_name(j))) chosen[j] = any = true;
    }
    if (!any) ThrowInputError("{}: '{}' matches no joint of skeleton '{}'", origin, pattern, skeleton.name());
  }
  std::vector<int> joints;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    if (chosen[j]) joints.push_back(j);
  }
  return joints;
}

}  // namespace df3d
