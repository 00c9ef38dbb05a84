// DeepFly3D's rig and skeleton from the built-in configs, loaded once per test program.
#pragma once

#include "df3d/io/config_files.h"

namespace df3d::testing {

inline const RigSetup& FlyRig() {
  static const RigSetup setup = LoadRigSetup("rig_deepfly3d.toml");
  return setup;
}

}  // namespace df3d::testing
