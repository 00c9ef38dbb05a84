// A ray-casting renderer of the synthetic scene: grey images that look like the rig's infrared
// recordings, with a depth buffer for occlusion.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <optional>
#include <vector>

#include "df3d/geometry/camera.h"
#include "df3d/synth/defocus.h"
#include "df3d/synth/scene.h"
#include "df3d/synth/sensor.h"

namespace df3d::synth {

struct RenderOptions {
  // Gaussian blur of the optics, pixels (0: none). The sample's outlines rise from black within
  // 2 px where they are in focus.
  double blur_sigma_px = 1.0;
  // The sensor's noise, added as it reads the image out.
  SensorNoise noise;
  // Depth of field: the Gaussian blur added per unit of depth (the calibration's units) in front
  // of or behind the plane a camera is focused on, px (0: all in focus). Each camera is focused
  // where its ray through the thorax's centre meets the fly as the scene holds it. (At 3.0 the
  // upper outline, 0.6 units behind that plane, took 2 px more blur than the sample's shows.)
  double defocus_px_per_unit = 1.8;
  // The most defocus, px.
  double max_defocus_px = 6.0;
};

struct View {
  cv::Mat image;  // CV_8UC1
  cv::Mat
      depth;  // CV_32FC1: depth along the optical axis of the nearest fly or ball surface, +inf where none
};

// Images a render works in, kept between renders so that their memory is reused. A render
// restores only what the last one changed where that was by the same renderer, so their images
// must not be written by anyone else.
struct RenderBuffers {
  cv::Mat shade, depth, surface, ray_length, blurred, image;
  cv::Mat layers;            // how many of the body's ellipsoids each pixel's ray meets
  cv::Mat limb;              // a limb's most opaque segment per pixel: opacity, grey, depth
  std::vector<int> touched;  // the pixels (y * cols + x) a limb wrote in `limb`
  cv::Mat reflection;        // the fly mirrored in the holder, over the rows above the holder's edge
  DefocusBuffers defocus;
  // The renderer whose background shade, depth and blurred hold outside `dirty` (and surface
  // -1, layers 0): the last to render into them.
  std::weak_ptr<const int> background_of;
  cv::Rect dirty;
};

// The tether holder as a camera sees it.
struct HolderView {
  std::vector<double> edge;  // per column, the row above which the holder is
  double reflectance = 0.0;  // of the fly, at the edge
  // Over the rows above the edge's lowest point, where the fly is mirrored: the row each pixel
  // mirrors (CV_32SC1; -1 for none) and how much of it (CV_64FC1; reflectance and fade).
  cv::Mat mirrored_row, strength;
};

// One of the body's ellipsoids that does not move from frame to frame (a tethered fly's
// thorax), as a camera sees it, computed once: over its footprint, where each pixel's ray meets
// it (t > 0; -1 for a miss), the surface's opacity there and its grey (shading and texture).
struct StillEllipsoid {
  Ellipsoid ellipsoid;  // as the scene holds it: used only where a frame's is exactly this
  cv::Rect box;
  cv::Mat t, opacity, grey;  // CV_64FC1, the box's size
};

// Renders the views of one camera: the background (holder, ball), which does not move, is drawn
// once, and the thorax is shaded once; each frame draws the fly over a copy of the background.
class CameraRenderer {
 public:
  CameraRenderer(const Camera& camera, const Scene& scene, const RenderOptions& options);
  // `fly` in world coordinates; the noise is a function of `seed` only. The view's images live
  // in `buffers` until its next use.
  View Render(const FlyGeometry& fly, std::uint64_t seed, RenderBuffers* buffers) const;
  // Render(fly, ...).depth at the given pixels only (inside the image), without drawing: the
  // visibility test of a recording without images.
  std::vector<float> DepthAt(const FlyGeometry& fly, const std::vector<cv::Point>& pixels) const;
  // The holder as this camera sees it (where its edge is, in each column).
  const HolderView& Holder() const { return holder_; }

 private:
  Camera camera_;
  Eigen::Vector3d up_;
  RenderOptions options_;
  Lens lens_;
  cv::Mat background_shade_;
  cv::Mat background_depth_;
  cv::Mat background_blurred_;  // the background as the lens images it
  Sensor sensor_;
  HolderView holder_;
  std::vector<StillEllipsoid> still_;  // the scene's thorax
  // Who RenderBuffers::background_of names: shared by copies, which draw the same background.
  std::shared_ptr<const int> identity_ = std::make_shared<const int>(0);
};

// Renders the scene as `camera` sees it (its distortion is ignored: synthetic cameras have none).
// The noise is a function of `seed` only, so a frame renders the same on any thread.
View RenderView(const Camera& camera, const Scene& scene, const RenderOptions& options, std::uint64_t seed);

// A point is visible when it projects inside the image and no surface is more than `tolerance`
// (mm) in front of it.
bool IsVisible(const Camera& camera, const cv::Mat& depth, const Eigen::Vector3d& point, double tolerance);
// The same in two steps: the pixel a point is tested at (none when it is behind the camera or
// outside the image), and the test against the depth there.
std::optional<cv::Point> VisibilityPixel(const Camera& camera, const Eigen::Vector3d& point);
bool IsVisible(const Camera& camera, float depth, const Eigen::Vector3d& point, double tolerance);

}  // namespace df3d::synth
