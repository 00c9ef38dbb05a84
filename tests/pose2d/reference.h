// The Python reference networks of the pose2d tests (make_reference.py), made once per build
// by the ctest fixture pose2d.reference, or here when a test binary runs on its own.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace df3d::testing {

// DF3D_POSE2D_REFERENCE/{a,b}: a = 2 stacks x 2 blocks, b = 1 stack x 1 block.
inline std::filesystem::path Pose2dReference(const std::string& which) {
  const std::filesystem::path dir = DF3D_POSE2D_REFERENCE;
  if (!std::filesystem::exists(dir / "b" / "model.pt")) {
    const std::string command =
        "/usr/bin/python3 " DF3D_SOURCE_DIR "/tests/pose2d/make_reference.py " + dir.string();
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
  }
  return dir / which;
}

}  // namespace df3d::testing
