#include "df3d/synth/defocus.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <utility>

namespace df3d::synth {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::infinity();
constexpr int kWidth = 200, kHeight = 120;

// The lens of the renderer's defaults: focused at depth 10, 3 px of blur per unit off it, at
// most 6 px, 1.5 px in focus.
Lens TestLens() { return {10.0, 3.0, 6.0, 1.5}; }

// An empty, black scene.
struct Scene2D {
  cv::Mat shade = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat depth = cv::Mat(kHeight, kWidth, CV_32FC1, cv::Scalar(kEmpty));
  // A bright vertical bar, `width` px wide from column x, over every row, at depth z.
  void Bar(int x, int width, float z, float grey = 1.0f) {
    shade.colRange(x, x + width).setTo(grey);
    depth.colRange(x, x + width).setTo(z);
  }
};

cv::Mat Blur(const Scene2D& scene, const Lens& lens, const cv::Rect& region, DefocusBuffers&& buffers = {}) {
  cv::Mat out(kHeight, kWidth, CV_32FC1, cv::Scalar(-1.0f));
  BlurOutOfFocus(scene.shade, scene.depth, lens, region, buffers, out);
  return out;
}

cv::Mat BlurAll(const Scene2D& scene, const Lens& lens) {
  return Blur(scene, lens, cv::Rect(0, 0, kWidth, kHeight));
}

// How many columns of row 60 are brighter than `grey`.
int ColumnsBrighter(const cv::Mat& image, float grey) {
  int count = 0;
  for (int x = 0; x < image.cols; ++x) count += image.at<float>(60, x) > grey;
  return count;
}

// The blur's standard deviation along row 60, px, measured from a bar's spread.
double Spread(const cv::Mat& image) {
  double sum = 0.0, first = 0.0, second = 0.0;
  for (int x = 0; x < image.cols; ++x) {
    const double v = image.at<float>(60, x);
    sum += v, first += v * x, second += v * x * x;
  }
  const double mean = first / sum;
  return std::sqrt(second / sum - mean * mean);
}

TEST(SynthDefocus, BlurGrowsWithDistanceFromTheFocalPlane) {
  // The same 2 px bar in focus, 1 unit behind the plane and 1 in front of it: in focus it keeps
  // the optics' blur alone; off the plane it is blurred by 3 px more (sigma adds in quadrature;
  // the bar itself is 0.58 px wide).
  const auto spread_at = [](float z) {
    Scene2D scene;
    scene.Bar(99, 2, z);
    return Spread(BlurAll(scene, TestLens()));
  };
  const double bar = 2.0 / std::sqrt(12.0);
  EXPECT_NEAR(spread_at(10.0f), std::hypot(1.5, bar), 0.15);
  EXPECT_NEAR(spread_at(11.0f), std::hypot(1.5, 3.0, bar), 0.35);
  EXPECT_NEAR(spread_at(9.0f), std::hypot(1.5, 3.0, bar), 0.35);
  // Far off the plane, the most defocus holds.
  EXPECT_NEAR(spread_at(30.0f), std::hypot(1.5, 6.0, bar), 0.6);
}

TEST(SynthDefocus, WithoutDepthOfFieldOnlyTheOpticsBlur) {
  Scene2D scene;
  scene.Bar(99, 2, 14.0f);
  Lens lens = TestLens();
  lens.sigma_per_unit = 0.0;
  EXPECT_NEAR(Spread(BlurAll(scene, lens)), std::hypot(1.5, 2.0 / std::sqrt(12.0)), 0.15);
}

TEST(SynthDefocus, AnInFocusEdgeStaysSharpBesideSomethingBehindIt) {
  // An in-focus bar with a defocused one right of it, further away: the in-focus bar's left
  // edge and core are as sharp as when it is alone (the far bar's blur spreads over empty
  // pixels only).
  Scene2D alone, beside;
  alone.Bar(60, 40, 10.0f);
  beside.Bar(60, 40, 10.0f);
  beside.Bar(100, 40, 12.0f, 0.5f);
  const cv::Mat sharp = BlurAll(alone, TestLens()), mixed = BlurAll(beside, TestLens());
  for (int x = 50; x < 94; ++x)
    EXPECT_NEAR(mixed.at<float>(60, x), sharp.at<float>(60, x), 2e-3f) << "column " << x;
  // The far bar is blurred into the black beyond its right edge, by its own defocus.
  EXPECT_GT(mixed.at<float>(60, 144), 0.08f);
  EXPECT_LT(sharp.at<float>(60, 144), 1e-3f);
}

TEST(SynthDefocus, SomethingInFrontBlursOverWhatIsBehind) {
  // A bar in front of the focal plane over an in-focus bright field: its dark edge is soft on
  // the field's pixels too, as a near leg's outline is over the body in the recordings.
  Scene2D scene;
  scene.shade.setTo(1.0f);
  scene.depth.setTo(10.0f);
  scene.Bar(90, 20, 8.0f, 0.0f);
  const cv::Mat out = BlurAll(scene, TestLens());
  // 4 px outside the bar, an in-focus edge (sigma 1.5) would be back at 0.996 of the field;
  // the near bar's 6 px of defocus keeps it well below.
  EXPECT_LT(out.at<float>(60, 85), 0.9f);
  EXPECT_LT(out.at<float>(60, 114), 0.9f);
  // Far from the bar, the field is as it was.
  EXPECT_NEAR(out.at<float>(60, 30), 1.0f, 1e-3f);
}

TEST(SynthDefocus, ARegionIsBlurredAsTheWholeImageIsAndNothingOutsideIsWritten) {
  Scene2D scene;
  scene.Bar(40, 6, 10.0f);
  scene.Bar(70, 3, 12.5f);
  scene.Bar(143, 10, 7.0f, 0.7f);            // in front, just outside the region: its blur spreads in
  scene.shade.rowRange(30, 50).setTo(0.4f);  // a horizontal band, empty: only the optics blur it
  const Lens lens = TestLens();
  const cv::Mat whole = BlurAll(scene, lens);
  const cv::Rect region(50, 20, 90, 70);
  const cv::Mat part = Blur(scene, lens, region);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      if (region.contains({x, y}))
        ASSERT_NEAR(part.at<float>(y, x), whole.at<float>(y, x), 2e-3f) << x << ", " << y;
      else
        ASSERT_EQ(part.at<float>(y, x), -1.0f) << x << ", " << y;
    }
  }
}

TEST(SynthDefocus, RegionsOfAnyParityAndWidthAreBlurredAsTheWholeImageIs) {
  // Columns are handled in SIMD lanes and by 2 x 2 blocks: odd starts, widths that are not a
  // multiple of the lanes, a single column.
  Scene2D scene;
  scene.Bar(40, 6, 10.0f);
  scene.Bar(71, 3, 12.5f);
  scene.Bar(101, 5, 7.5f, 0.8f);
  // Empty but not black: a pixel's blur, wrong by a block, would show against the structure.
  for (int y = 0; y < kHeight; ++y)
    scene.shade.row(y).setTo(y % 7 < 3 ? 0.5f : 0.1f, scene.depth.row(y) == kEmpty);
  const Lens lens = TestLens();
  const cv::Mat whole = BlurAll(scene, lens);
  for (const cv::Rect& region : {cv::Rect(51, 20, 87, 70), cv::Rect(37, 11, 3, 5), cv::Rect(72, 40, 1, 9),
                                 cv::Rect(0, 0, 13, 7), cv::Rect(187, 101, 13, 19)}) {
    const cv::Mat part = Blur(scene, lens, region);
    for (int y = 0; y < kHeight; ++y) {
      for (int x = 0; x < kWidth; ++x) {
        if (region.contains({x, y}))
          ASSERT_NEAR(part.at<float>(y, x), whole.at<float>(y, x), 2e-3f) << region << ": " << x << ", " << y;
        else
          ASSERT_EQ(part.at<float>(y, x), -1.0f) << region << ": " << x << ", " << y;
      }
    }
  }
}

TEST(SynthDefocus, BuffersLeftByAnotherImageChangeNothing) {
  // The buffers keep what an earlier call left beyond the part they now use; none of it may
  // leak into the result (OpenCV's filters read beyond a view unless told not to).
  Scene2D busy;
  busy.shade.setTo(0.9f);
  busy.depth.setTo(4.0f);  // everything far in front of the plane: every mask set
  Scene2D scene;
  scene.Bar(70, 3, 12.5f);
  scene.Bar(100, 4, 10.0f);
  const Lens lens = TestLens();
  const cv::Rect region(60, 30, 60, 40);
  DefocusBuffers used;
  cv::Mat scratch(kHeight, kWidth, CV_32FC1);
  BlurOutOfFocus(busy.shade, busy.depth, lens, cv::Rect(0, 0, kWidth, kHeight), used, scratch);
  const cv::Mat fresh = Blur(scene, lens, region), reused = Blur(scene, lens, region, std::move(used));
  EXPECT_EQ(cv::norm(fresh, reused, cv::NORM_INF), 0.0);
}

TEST(SynthDefocus, APixelBlendsOnlyTheLevelsAboutItsDefocus) {
  // The buffers first hold NaN at every level; then an even grey, empty on the left and on the
  // right at depths from in focus to beyond the most defocus, over a region whose width leaves a
  // tail beyond the SIMD lanes: every pixel must come out that grey, which a level it does not
  // need would make NaN.
  Scene2D poison;
  poison.shade.setTo(std::numeric_limits<float>::quiet_NaN());
  for (int x = 0; x < kWidth; ++x) poison.depth.col(x).setTo(10.0f + 2.0f * (x % 8) / 7.0f);  // every level
  DefocusBuffers buffers;
  cv::Mat scratch(kHeight, kWidth, CV_32FC1);
  const Lens lens = TestLens();
  BlurOutOfFocus(poison.shade, poison.depth, lens, cv::Rect(0, 0, kWidth, kHeight), buffers, scratch);
  Scene2D scene;
  scene.shade.setTo(0.5f);
  for (int x = kWidth / 2; x < kWidth; ++x) scene.depth.col(x).setTo(10.0f + 6.0f * x / kWidth - 3.0f);
  const cv::Rect region(3, 10, 193, 100);
  const cv::Mat out = Blur(scene, lens, region, std::move(buffers));
  for (int y = region.y; y < region.br().y; ++y) {
    for (int x = region.x; x < region.br().x; ++x) {
      ASSERT_NEAR(out.at<float>(y, x), 0.5f, 1e-5f) << "pixel " << x << ", " << y;
    }
  }
}

TEST(SynthDefocus, ReachBoundsHowFarAChangeIsFelt) {
  // Adding a bar changes the result no further from it than DefocusReach says.
  Scene2D before, after;
  before.Bar(20, 4, 10.0f);
  after.Bar(20, 4, 10.0f);
  after.Bar(100, 2, 20.0f);  // the most defocus
  const Lens lens = TestLens();
  const cv::Mat a = BlurAll(before, lens), b = BlurAll(after, lens);
  const int reach = DefocusReach(lens);
  int furthest = 0;
  for (int x = 0; x < kWidth; ++x)
    if (std::abs(a.at<float>(60, x) - b.at<float>(60, x)) > 1e-4f)
      furthest = std::max(furthest, std::max(100 - x, x - 101));
  EXPECT_GT(furthest, 5);
  EXPECT_LE(furthest, reach);
  EXPECT_GT(ColumnsBrighter(b, 0.05f), ColumnsBrighter(a, 0.05f) + 10);
}

}  // namespace
}  // namespace df3d::synth
