// The rig and skeleton descriptions of configs/, from a file or from the copies built into df3d.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "df3d/geometry/rig.h"
#include "df3d/geometry/skeleton.h"

namespace df3d {

// Contents of configs/NAME as it was when df3d was built, or nullopt.
std::optional<std::string_view> BuiltinConfig(std::string_view name);
std::vector<std::string> BuiltinConfigNames();

// A config file's text and where it came from ("configs/rig_deepfly3d.toml (built-in)").
struct ConfigText {
  std::string text;
  std::string origin;
  // Folder of the file, for names relative to it; empty for a built-in config.
  std::filesystem::path directory;
};

// `name` as a path (relative to `relative_to` if given and the file is there, else to the
// working folder), falling back to the built-in config of that file name. Throws InputError
// naming what was tried.
ConfigText ResolveConfig(const std::string& name, const std::filesystem::path& relative_to = {});

Skeleton ParseSkeleton(const ConfigText& config);
Rig ParseRig(const ConfigText& config);

// A rig and the skeleton it names, both checked, with the visibility of each joint per camera.
struct RigSetup {
  Rig rig;
  Skeleton skeleton;
  VisibilityMask visible;
};
RigSetup LoadRigSetup(const std::string& rig_name);

}  // namespace df3d
