// The lenses' depth of field: what lies in front of or behind the plane a camera is focused on
// is blurred, the more the further it is from that plane, as the rig's macro lenses blur the
// near legs and the ball's near side.
#pragma once

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>
#include <utility>
#include <vector>

namespace df3d::synth {

struct Lens {
  double focus = 0.0;           // depth of the focal plane along the optical axis
  double sigma_per_unit = 0.0;  // Gaussian sigma of the defocus, px, per unit of depth off that plane
  double max_sigma = 0.0;       // the most defocus, px
  double base_sigma = 0.0;      // the optics' blur in focus, px
};

// Images BlurOutOfFocus works in, kept between calls so that their memory is reused.
struct DefocusBuffers {
  cv::Mat own, spread, half, up;
  std::vector<float> block_front, block_back;  // per 2 x 2 block of a row, the defocus it spreads
  cv::Mat front, back, mask, dilated, front_halo, back_halo;  // at half resolution, levels of defocus
  std::vector<cv::Mat> levels;                                // the region blurred at each level of defocus
  std::vector<std::pair<float, float>> tile_defocus;  // per tile of the region, its least and most defocus
  std::vector<std::pair<int, int>> tile_levels;       // and the levels it needs
};

// Writes into `out` (the size of `shade`, CV_32FC1), at the pixels of `region` only, `shade` as
// the lens images it: each pixel blurred by the defocus of its depth (+inf: nothing there; the
// background takes no defocus of its own). The blur of what lies in front of the focal plane
// spreads over what is behind it, that of what lies behind over empty pixels only, so that a
// defocused leg has a soft edge everywhere and one behind the fly does not blur the fly's edge.
void BlurOutOfFocus(const cv::Mat& shade, const cv::Mat& depth, const Lens& lens, const cv::Rect& region,
                    DefocusBuffers& buffers, cv::Mat& out);

// How far from a pixel BlurOutOfFocus's result can change when that pixel changes, px.
int DefocusReach(const Lens& lens);

}  // namespace df3d::synth
