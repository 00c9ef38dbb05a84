#include "df3d/io/config_files.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "builtin_configs.h"
#include "df3d/util/atomic_file.h"
#include "df3d/util/error.h"
#include "toml_table.h"

namespace df3d {
namespace fs = std::filesystem;
using io_internal::ParseToml;
using io_internal::TomlTable;

std::optional<std::string_view> BuiltinConfig(std::string_view name) {
  for (const auto& entry : io_internal::kBuiltinConfigs) {
    if (entry.name == name) return entry.text;
  }
  return std::nullopt;
}

std::vector<std::string> BuiltinConfigNames() {
  std::vector<std::string> names;
  for (const auto& entry : io_internal::kBuiltinConfigs) names.emplace_back(entry.name);
  return names;
}

ConfigText ResolveConfig(const std::string& name, const fs::path& relative_to) {
  if (name.empty()) ThrowInputError("an empty config file name was given");
  const fs::path path(name);
  std::vector<fs::path> tried;
  if (!relative_to.empty() && path.is_relative()) tried.push_back(relative_to / path);
  tried.push_back(path);
  for (const auto& candidate : tried) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) {
      return {ReadTextFile(candidate), candidate.string(), candidate.parent_path()};
    }
  }
  if (const auto builtin = BuiltinConfig(path.filename().string())) {
    return {std::string(*builtin), "configs/" + path.filename().string() + " (built-in)", {}};
  }
  std::string names;
  for (const auto& builtin : BuiltinConfigNames()) names += " " + builtin;
  ThrowInputError("config file '{}' not found (tried {}; built-in configs:{})", name, tried.front().string(),
                  names);
}

Skeleton ParseSkeleton(const ConfigText& config) {
  const TomlTable toml(ParseToml(config.text, config.origin), config.origin);
  std::vector<std::string> joints = toml.Strings("joints");
  const auto index_of = [&](const std::string& joint, const std::string& key) {
    const auto it = std::find(joints.begin(), joints.end(), joint);
    if (it == joints.end()) {
      ThrowInputError("{} names joint '{}', which is not in 'joints'", toml.Where(key), joint);
    }
    return static_cast<int>(it - joints.begin());
  };
  std::vector<Limb> limbs;
  if (toml.Has("limb")) {
    for (const auto& limb_table : toml.TableArray("limb")) {
      Limb limb{limb_table.String("name"), {}};
      for (const auto& joint : limb_table.Strings("joints")) {
        limb.joints.push_back(index_of(joint, "limb"));
      }
      limbs.push_back(std::move(limb));
    }
  }
  std::vector<std::pair<int, int>> extra_bones;
  if (toml.Has("extra_bones")) {
    const toml::array* bones = toml.table()["extra_bones"].as_array();
    if (bones == nullptr)
      ThrowInputError("{}: expected a list of [joint, joint] pairs", toml.Where("extra_bones"));
    for (const auto& bone : *bones) {
      const toml::array* pair = bone.as_array();
      if (pair == nullptr || pair->size() != 2 || !(*pair)[0].is_string() || !(*pair)[1].is_string()) {
        ThrowInputError("{}: expected a list of [joint, joint] pairs", toml.Where("extra_bones"));
      }
      extra_bones.emplace_back(index_of(*(*pair)[0].value<std::string>(), "extra_bones"),
                               index_of(*(*pair)[1].value<std::string>(), "extra_bones"));
    }
  }
  std::vector<std::string> mirror;
  if (toml.Has("mirror_prefixes")) mirror = toml.Strings("mirror_prefixes");
  return Skeleton(toml.String("name"), std::move(joints), std::move(limbs), std::move(extra_bones),
                  std::move(mirror), config.origin);
}

Rig ParseRig(const ConfigText& config) {
  const TomlTable toml(ParseToml(config.text, config.origin), config.origin);
  Rig rig;
  rig.name = toml.String("name");
  rig.skeleton_file = toml.String("skeleton");
  const std::vector<double> size = toml.Doubles("image_size", 2);
  rig.image_width = static_cast<int>(size[0]);
  rig.image_height = static_cast<int>(size[1]);
  if (rig.image_width <= 0 || rig.image_height <= 0 || size[0] != rig.image_width ||
      size[1] != rig.image_height) {
    ThrowInputError("{}: expected two positive integers [width, height]", toml.Where("image_size"));
  }
  rig.fps = toml.Double("fps");
  if (!(rig.fps > 0.0)) ThrowInputError("{}: expected a positive frame rate", toml.Where("fps"));
  rig.focal_length_px = toml.Has("focal_length_px") ? toml.Double("focal_length_px") : 0.0;
  if (toml.Has("principal_point")) {
    const auto pp = toml.Doubles("principal_point", 2);
    rig.principal_point = {pp[0], pp[1]};
  } else {
    rig.principal_point = {0.5 * (rig.image_width - 1), 0.5 * (rig.image_height - 1)};
  }
  const double unknown = std::nan("");
  rig.animal_forward_yaw_deg =
      toml.Has("animal_forward_yaw_deg") ? toml.Double("animal_forward_yaw_deg") : unknown;
  rig.animal_right_yaw_deg = toml.Has("animal_right_yaw_deg") ? toml.Double("animal_right_yaw_deg") : unknown;
  std::set<int> ids;
  for (const auto& camera_table : toml.TableArray("camera")) {
    RigCamera camera;
    camera.id = static_cast<int>(camera_table.Int("id"));
    if (camera.id < 0) ThrowInputError("{}: expected a camera id >= 0", camera_table.Where("id"));
    if (!ids.insert(camera.id).second) {
      ThrowInputError("{}: camera id {} is listed twice", camera_table.Where("id"), camera.id);
    }
    camera.serial = camera_table.Has("serial") ? camera_table.String("serial") : "";
    camera.mirrored = camera_table.Has("mirrored") && camera_table.Bool("mirrored");
    camera.sees = camera_table.Strings("sees");
    const double nan = std::nan("");
    camera.yaw_deg = camera_table.Has("yaw_deg") ? camera_table.Double("yaw_deg") : nan;
    camera.distance_mm = camera_table.Has("distance_mm") ? camera_table.Double("distance_mm") : nan;
    rig.cameras.push_back(std::move(camera));
  }
  if (rig.cameras.size() < 2)
    ThrowInputError("{}: a rig needs at least two [[camera]] tables", config.origin);
  std::sort(rig.cameras.begin(), rig.cameras.end(),
            [](const RigCamera& a, const RigCamera& b) { return a.id < b.id; });
  return rig;
}

RigSetup LoadRigSetup(const std::string& rig_name) {
  const ConfigText rig_text = ResolveConfig(rig_name);
  Rig rig = ParseRig(rig_text);
  Skeleton skeleton = ParseSkeleton(ResolveConfig(rig.skeleton_file, rig_text.directory));
  VisibilityMask visible;
  try {
    visible = ComputeVisibility(rig, skeleton);
  } catch (const InputError& error) {
    ThrowInputError("{}: {}", rig_text.origin, error.what());
  }
  return {std::move(rig), std::move(skeleton), std::move(visible)};
}

}  // namespace df3d
