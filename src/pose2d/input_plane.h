// The network's input plane of an 8-bit grey image, as inference and training both build it.
// Private to the pose2d module.
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core/mat.hpp>

namespace df3d::pose2d {

// v / 255 - mean for every pixel of `grey` (CV_8UC1), row after row into dst (rows x cols floats).
inline void WriteInputPlane(const cv::Mat& grey, float mean, float* dst) {
  for (int r = 0; r < grey.rows; ++r) {
    const std::uint8_t* src = grey.ptr<std::uint8_t>(r);
    float* row = dst + static_cast<std::size_t>(r) * grey.cols;
    for (int c = 0; c < grey.cols; ++c) row[c] = src[c] * (1.0f / 255.0f) - mean;
  }
}

}  // namespace df3d::pose2d
