// A ray-casting renderer of the synthetic scene: grey images that look like the rig's infrared
// recordings, with a depth buffer for occlusion.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "df3d/geometry/camera.h"
#include "df3d/synth/scene.h"

namespace df3d::synth {

struct RenderOptions {
  // Gaussian blur of the optics, pixels (0: none).
  double blur_sigma_px = 1.1;
  // Sensor noise, grey levels (0: none).
  double noise_sigma = 3.0;
};

struct View {
  cv::Mat image;  // CV_8UC1
  cv::Mat depth;  // CV_32FC1: depth along the optical axis of the nearest fly or ball surface, +inf where none
};

// Renders the scene as `camera` sees it (its distortion is ignored: synthetic cameras have none).
// The noise is a function of `seed` only, so a frame renders the same on any thread.
View RenderView(const Camera& camera, const Scene& scene, const RenderOptions& options, std::uint64_t seed);

// A point is visible when it projects inside the image and no surface is more than `tolerance`
// (mm) in front of it.
bool IsVisible(const Camera& camera, const cv::Mat& depth, const Eigen::Vector3d& point, double tolerance);

}  // namespace df3d::synth
