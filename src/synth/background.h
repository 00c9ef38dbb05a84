// What does not move in the synthetic scene, drawn once per camera: the tether holder above the
// fly and the ball below it; and the fly's reflection in the holder, drawn per frame.
#pragma once

#include <opencv2/core/mat.hpp>

#include "df3d/geometry/camera.h"
#include "df3d/synth/render.h"
#include "df3d/synth/scene.h"

namespace df3d::synth {

// Draws the holder and the ball into `shade` (grey, 0-1) and the ball's depth into `depth`.
// Returns the holder as the camera sees it.
HolderView DrawBackground(const Camera& camera, const Scene& scene, cv::Mat& shade, cv::Mat& depth);

// Adds the fly, as drawn in b.shade where b.surface holds a part of it (all inside the box
// `fly`), mirrored in the holder. Returns the box it drew in (empty when none).
cv::Rect ReflectFly(const HolderView& holder, const cv::Rect& fly, RenderBuffers& b);

}  // namespace df3d::synth
