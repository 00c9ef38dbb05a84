// Small statistics shared by the stages.
#pragma once

#include <algorithm>
#include <limits>
#include <vector>

namespace df3d {

// The median (the upper one of an even count); NaN for no values.
inline double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

}  // namespace df3d
