// angles.csv: one row per frame, one column per named joint angle (degrees), then `fnum`.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace df3d {

struct Angles {
  std::vector<std::string> names;
  std::vector<int> fnum;
  // frames x angles, degrees; NaN where masked.
  Eigen::ArrayXXd values;
};

// Every column but `fnum` is an angle. Throws InputError naming file, line and column.
Angles ReadAngles(const std::filesystem::path& path);
void WriteAngles(const std::filesystem::path& path, const Angles& angles);

}  // namespace df3d
