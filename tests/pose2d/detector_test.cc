// The libtorch network against the PyTorch reference (tools/hourglass_reference.py): a checkpoint
// saved by Python, converted by tools/convert_checkpoint.py, must give the same heatmaps in df3d.
#include "df3d/pose2d/detector.h"

#include <gtest/gtest.h>

#include <fmt/core.h>
#include <cmath>
#include <cstdlib>

#include <fstream>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "df3d/io/npy.h"
#include "df3d/util/error.h"
#include "reference.h"
#include "testing.h"

namespace df3d {
namespace {

namespace fs = std::filesystem;

void RunOrFail(const std::string& command) { ASSERT_EQ(std::system(command.c_str()), 0) << command; }

// A 2-stack, 2-block network saved by Python and converted by tools/convert_checkpoint.py.
class DetectorTest : public ::testing::Test {
 protected:
  static fs::path Path(const std::string& name) { return testing::Pose2dReference("a") / name; }

  static std::vector<cv::Mat> Inputs() {
    static const NpyArray input = ReadNpy(Path("input.npy"));
    std::vector<cv::Mat> images;
    for (std::size_t i = 0; i < input.shape[0]; ++i) {
      images.emplace_back(256, 512, CV_8UC1,
                          const_cast<std::uint8_t*>(input.data<std::uint8_t>()) + i * 256 * 512);
    }
    return images;
  }

  testing::TempDir tmp_;
};

// Max |df3d - python| over every heatmap value, and the largest |python| for scale.
std::pair<double, double> Compare(const Heatmaps& maps, const NpyArray& expected) {
  EXPECT_EQ(expected.shape, (std::vector<std::size_t>{2, 19, 64, 128}));
  EXPECT_EQ(maps.values.size(), expected.size());
  const float* e = expected.data<float>();
  double diff = 0, scale = 0;
  for (std::size_t i = 0; i < std::min(maps.values.size(), expected.size()); ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(maps.values[i] - e[i])));
    scale = std::max(scale, static_cast<double>(std::abs(e[i])));
  }
  return {diff, scale};
}

TEST_F(DetectorTest, ConvertedCheckpointGivesPythonsHeatmaps) {
  const NpyArray expected = ReadNpy(Path("expected.npy"));
  for (const bool fold : {false, true}) {
    for (const bool channels_last : {false, true}) {
      DetectorOptions options;
      options.threads = 2;
      options.fold_batch_norm = fold;
      options.channels_last = channels_last;
      Detector detector(Path("model.pt"), options);
      EXPECT_EQ(detector.info().shape.stacks, 2);
      EXPECT_EQ(detector.info().shape.blocks, 2);
      EXPECT_EQ(detector.info().shape.features, 32);
      EXPECT_EQ(detector.info().name, "test");
      const Heatmaps maps = detector.Run(Inputs());
      ASSERT_EQ(maps.count, 2);
      ASSERT_EQ(maps.joints, 19);
      ASSERT_EQ(maps.height, 64);
      ASSERT_EQ(maps.width, 128);
      const auto [diff, scale] = Compare(maps, expected);
      EXPECT_GT(scale, 0.1) << "the reference maps are degenerate";
      EXPECT_LT(diff, 1e-4) << "fold " << fold << ", channels-last " << channels_last << ", scale " << scale;
    }
  }
}

TEST_F(DetectorTest, BatchOfOneGivesTheSameMaps) {
  Detector detector(Path("model.pt"), {});
  const std::vector<cv::Mat> inputs = Inputs();
  const Heatmaps both = detector.Run(inputs);
  const Heatmaps second = detector.Run({inputs[1]});
  const std::size_t per_image = 19 * 64 * 128;
  double diff = 0;
  for (std::size_t i = 0; i < per_image; ++i) {
    diff = std::max(diff, static_cast<double>(std::abs(both.values[per_image + i] - second.values[i])));
  }
  EXPECT_LT(diff, 1e-4);
}

// The rms difference between `a` and `b` flipped left to right, map by map.
double RmsToFlipped(const Heatmaps& a, const Heatmaps& b) {
  EXPECT_EQ(a.values.size(), b.values.size());
  const int w = a.width;
  const std::size_t n = std::min(a.values.size(), b.values.size());
  double squared = 0;
  for (std::size_t row = 0; row < n / w; ++row) {
    for (int x = 0; x < w; ++x) {
      const double d = a.values[row * w + x] - b.values[row * w + (w - 1 - x)];
      squared += d * d;
    }
  }
  return std::sqrt(squared / n);
}

TEST_F(DetectorTest, MirroredNetworkGivesTheMirroredMapsOfTheMirroredImages) {
  // tools/mirror_model.py flips every kernel: on flipped images the maps must be the original
  // network's maps flipped, joint for joint, up to the first convolution's stride-2 grid (which
  // falls one pixel off on a flipped image): measured, an rms difference of 0.3 % of the maps'.
  const std::vector<cv::Mat> inputs = Inputs();
  std::vector<cv::Mat> flipped(inputs.size());
  for (std::size_t i = 0; i < inputs.size(); ++i) cv::flip(inputs[i], flipped[i], 1);
  const Heatmaps original = Detector(Path("model.pt"), {}).Run(inputs);
  const Heatmaps mirrored = Detector(Path("mirrored.pt"), {}).Run(flipped);
  const Eigen::Map<const Eigen::ArrayXf> values(original.values.data(), original.values.size());
  const double spread = std::sqrt((values.cast<double>() - values.cast<double>().mean()).square().mean());
  const double rms_diff = RmsToFlipped(original, mirrored);
  EXPECT_GT(spread, 0.1);
  EXPECT_LT(rms_diff, 0.01 * spread);
  // Without the flip of the kernels the maps are far apart: the test can tell.
  const Heatmaps unflipped = Detector(Path("model.pt"), {}).Run(flipped);
  EXPECT_GT(RmsToFlipped(original, unflipped), 10.0 * rms_diff);
}

TEST_F(DetectorTest, ImageOfTheWrongSizeIsRejected) {
  Detector detector(Path("model.pt"), {});
  EXPECT_THROW(detector.Run({cv::Mat(100, 200, CV_8UC1, cv::Scalar(0))}), InputError);
}

void ExpectLoadError(const fs::path& model, const std::string& needle) {
  try {
    Detector detector(model, {});
    FAIL() << "loaded " << model;
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(model.string()), std::string::npos) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
}

TEST_F(DetectorTest, UnconvertedCheckpointSaysToConvertIt) {
  ExpectLoadError(Path("checkpoint.pth.tar"), "convert_checkpoint.py");
}

TEST_F(DetectorTest, CorruptModelFileIsAClearError) {
  std::ifstream in(Path("model.pt"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  testing::WriteFile(tmp_ / "truncated.pt", bytes.substr(0, bytes.size() / 2));
  ExpectLoadError(tmp_ / "truncated.pt", "not a df3d model file");
  testing::WriteFile(tmp_ / "text.pt", "hello");
  ExpectLoadError(tmp_ / "text.pt", "not a df3d model file");
  ExpectLoadError(tmp_ / "missing.pt", "cannot open");
}

TEST_F(DetectorTest, MissingTensorIsNamed) {
  RunOrFail(fmt::format(
      "/usr/bin/python3 -c \"import torch; m = torch.load('{0}'); del m['state']['score.1.bias']; "
      "torch.save(m, '{1}')\"",
      Path("model.pt").string(), (tmp_ / "incomplete.pt").string()));
  ExpectLoadError(tmp_ / "incomplete.pt", "score.1.bias");
}

TEST_F(DetectorTest, UnknownDeviceIsRefused) {
  DetectorOptions options;
  options.device = "tpu";
  EXPECT_THROW(Detector(Path("model.pt"), options), InputError);
}

}  // namespace
}  // namespace df3d
