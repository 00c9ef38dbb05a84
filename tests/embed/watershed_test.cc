#include "df3d/embed/watershed.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "df3d/embed/density.h"
#include "df3d/io/npy.h"
#include "df3d/util/error.h"
#include "testing.h"

namespace df3d {
namespace {

// --- Density -------------------------------------------------------------------------------------

// Points in `clusters` Gaussian clusters of random size and spread inside the unit square.
Eigen::MatrixX2d ClusteredPoints(int count, int clusters, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Eigen::Vector3d> centres;  // x, y, spread
  for (int k = 0; k < clusters; ++k) {
    centres.emplace_back(uniform(rng), uniform(rng), 0.005 + 0.05 * uniform(rng));
  }
  std::uniform_int_distribution<int> pick(0, clusters - 1);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixX2d points(count, 2);
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d& centre = centres[pick(rng)];
    points(i, 0) = centre.x() + centre.z() * normal(rng);
    points(i, 1) = centre.y() + centre.z() * normal(rng);
  }
  return points;
}

Eigen::ArrayXXd Density(const Eigen::MatrixX2d& points, int grid, double sigma_px) {
  DensityOptions options;
  options.grid = grid;
  options.sigma_px = sigma_px;
  return PointDensity(points, FrameFor(points, options), options);
}

TEST(Density, SumsToOneAndIsExactlyZeroOutOfReach) {
  const Eigen::MatrixX2d points = ClusteredPoints(40, 3, 1);
  DensityOptions options;
  options.grid = 200;
  options.sigma_px = 2.5;
  const GridFrame frame = FrameFor(points, options);
  const Eigen::ArrayXXd density = PointDensity(points, frame, options);
  ASSERT_EQ(density.rows(), 200);
  ASSERT_EQ(density.cols(), 200);
  EXPECT_NEAR(density.sum(), 1.0, 1e-12);
  EXPECT_GE(density.minCoeff(), 0.0);

  // Zero beyond the kernel's radius plus the bilinear split's pixel, in x or in y, from every point.
  const double reach = std::ceil(4.0 * options.sigma_px) + 1.0;
  int zeros = 0;
  for (int r = 0; r < 200; ++r) {
    for (int c = 0; c < 200; ++c) {
      bool near = false;
      for (Eigen::Index i = 0; i < points.rows() && !near; ++i) {
        const double u = (points(i, 0) - frame.x0) / frame.cell, v = (points(i, 1) - frame.y0) / frame.cell;
        near = std::abs(c - u) <= reach && std::abs(r - v) <= reach;
      }
      if (near) continue;
      ++zeros;
      ASSERT_EQ(density(r, c), 0.0) << "row " << r << ", column " << c;
    }
  }
  EXPECT_GT(zeros, 10000) << "the layout leaves room far from every point";
}

TEST(Density, PeaksAtEachLonePointsPixel) {
  Eigen::MatrixX2d points(3, 2);
  points << 0.0, 0.0, 1.0, 1.0, 0.3, 0.8;
  DensityOptions options;
  options.grid = 101;
  options.sigma_px = 2.0;
  const GridFrame frame = FrameFor(points, options);
  const Eigen::ArrayXXd density = PointDensity(points, frame, options);
  for (int i = 0; i < 3; ++i) {
    const int r = frame.Row(points(i, 1)), c = frame.Column(points(i, 0));
    EXPECT_EQ(density.block(r - 5, c - 5, 11, 11).maxCoeff(), density(r, c)) << "point " << i;
  }
}

TEST(Density, SinglePointGetsAValidFrame) {
  Eigen::MatrixX2d points(4, 2);
  points.rowwise() = Eigen::RowVector2d(3.0, -2.0);  // all identical
  DensityOptions options;
  options.grid = 101;
  options.sigma_px = 3.0;
  const GridFrame frame = FrameFor(points, options);
  EXPECT_GT(frame.cell, 0.0);
  EXPECT_TRUE(std::isfinite(frame.cell));
  EXPECT_EQ(frame.Column(3.0), 50);
  EXPECT_EQ(frame.Row(-2.0), 50);
  const Eigen::ArrayXXd density = PointDensity(points, frame, options);
  EXPECT_NEAR(density.sum(), 1.0, 1e-12);
  Eigen::Index r = 0, c = 0;
  density.maxCoeff(&r, &c);
  EXPECT_EQ(r, 50);
  EXPECT_EQ(c, 50);
}

TEST(Density, MirroredLayoutGivesMirroredDensity) {
  Eigen::MatrixX2d half = ClusteredPoints(30, 2, 7);
  Eigen::MatrixX2d points(60, 2);
  points.topRows(30) = half;
  points.bottomRows(30) = half;
  points.bottomRows(30).col(0) = 1.0 - half.col(0).array();  // mirrored about x = 0.5
  const Eigen::ArrayXXd density = Density(points, 150, 3.0);
  const Eigen::ArrayXXd mirrored = density.rowwise().reverse();
  EXPECT_LE((density - mirrored).abs().maxCoeff(), 1e-9 * density.maxCoeff());
}

TEST(Density, ManyPointsOnALargeGrid) {
  const Eigen::MatrixX2d points = ClusteredPoints(1000000, 20, 3);
  const Eigen::ArrayXXd density = Density(points, 1000, 10.0);
  EXPECT_NEAR(density.sum(), 1.0, 1e-9);
  EXPECT_GT(density.maxCoeff(), 0.0);
}

TEST(Density, BadInputIsAnInputError) {
  const DensityOptions options;
  const auto expect_error = [&](const Eigen::MatrixX2d& points, const DensityOptions& o,
                                const std::string& what) {
    try {
      FrameFor(points, o);
      ADD_FAILURE() << "no error for " << what;
    } catch (const InputError& error) {
      EXPECT_NE(std::string(error.what()).find(what), std::string::npos) << error.what();
    }
  };
  expect_error(Eigen::MatrixX2d(0, 2), options, "no points");
  Eigen::MatrixX2d points(3, 2);
  points << 0.0, 0.0, std::numeric_limits<double>::quiet_NaN(), 1.0, 2.0, 2.0;
  expect_error(points, options, "point 1 has non-finite");
  points(1, 0) = 1.0;
  DensityOptions tiny = options;
  tiny.grid = 1;
  expect_error(points, tiny, "grid must be at least 2");
  DensityOptions negative = options;
  negative.sigma_px = -1.0;
  EXPECT_THROW(PointDensity(points, FrameFor(points, options), negative), InputError);
}

// --- Watershed on hand-made images -------------------------------------------------------------

TEST(Watershed, TwoBumpsSplitAtTheSaddle) {
  Eigen::ArrayXXd image(40, 60);
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 60; ++c) {
      const auto bump = [&](double cr, double cc) {
        return std::exp(-((r - cr) * (r - cr) + (c - cc) * (c - cc)) / (2.0 * 36.0));
      };
      image(r, c) = -(bump(20, 15) + bump(20, 45));
    }
  }
  const Eigen::ArrayXXi minima = RegionalMinima(image);
  EXPECT_EQ(minima.maxCoeff(), 2);
  EXPECT_EQ(minima(20, 15), 1);
  EXPECT_EQ(minima(20, 45), 2);
  EXPECT_EQ((minima > 0).count(), 2);
  const Eigen::ArrayXXi labels = Watershed(image);
  EXPECT_TRUE((labels.leftCols(29) == 1).all());
  EXPECT_TRUE((labels.rightCols(29) == 2).all());
}

TEST(Watershed, APlateauMinimumCountsOnce) {
  Eigen::ArrayXXd image = Eigen::ArrayXXd::Constant(10, 12, 5.0);
  image.block(0, 9, 2, 2) = 3.0;  // a plateau minimum on the edge, first in row-major order
  image.block(2, 3, 3, 4) = 1.0;  // a plateau minimum inside
  image(6, 0) = 3.5;              // a one-pixel minimum on the edge...
  image(6, 1) = 4.0;              // ...next to a plateau that is no minimum, as it is higher
  image(6, 2) = 4.0;
  image(8, 10) = 2.0;  // a one-pixel minimum, last
  const Eigen::ArrayXXi minima = RegionalMinima(image);
  EXPECT_EQ(minima.maxCoeff(), 4);
  EXPECT_TRUE((minima.block(0, 9, 2, 2) == 1).all());
  EXPECT_TRUE((minima.block(2, 3, 3, 4) == 2).all());
  EXPECT_EQ(minima(6, 0), 3);
  EXPECT_EQ(minima(6, 1), 0);
  EXPECT_EQ(minima(6, 2), 0);
  EXPECT_EQ(minima(8, 10), 4);
  EXPECT_EQ((minima > 0).count(), 4 + 12 + 1 + 1);
  const Eigen::ArrayXXi labels = Watershed(image);
  EXPECT_TRUE((labels.block(2, 3, 3, 4) == 2).all()) << "one region for the whole plateau";
  EXPECT_EQ(labels(6, 1), 3);
}

TEST(Watershed, EveryPixelGetsOneOfTheMinimasLabels) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::ArrayXXd image(50, 70);
  for (int c = 0; c < 70; ++c) {
    for (int r = 0; r < 50; ++r) image(r, c) = uniform(rng);
  }
  const Eigen::ArrayXXi minima = RegionalMinima(image);
  const Eigen::ArrayXXi labels = Watershed(image);
  const int count = minima.maxCoeff();
  EXPECT_GT(count, 50);
  EXPECT_EQ(labels.minCoeff(), 1);
  EXPECT_EQ(labels.maxCoeff(), count);
  std::set<int> present(labels.data(), labels.data() + labels.size());
  EXPECT_EQ(static_cast<int>(present.size()), count);
  EXPECT_TRUE(((minima == 0) || (labels == minima)).all()) << "each minimum keeps its label";
}

TEST(Watershed, ConstantImageHasNoMinimumAsInSkimage) {
  EXPECT_TRUE((Watershed(Eigen::ArrayXXd::Constant(4, 5, 2.0)) == 0).all());
  EXPECT_EQ(Watershed(Eigen::ArrayXXd(0, 3)).size(), 0);
}

TEST(Watershed, NaNIsAnInputError) {
  Eigen::ArrayXXd image = Eigen::ArrayXXd::Zero(3, 3);
  image(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Watershed(image), InputError);
}

// --- Exact agreement with skimage ----------------------------------------------------------------

constexpr int kSkip = 77;  // skimage_watershed.py's exit code without numpy or skimage

// skimage.segmentation.watershed(image) on each image, through tests/embed/skimage_watershed.py;
// nullopt if /usr/bin/python3 or skimage is missing.
std::optional<std::vector<Eigen::ArrayXXi>> SkimageWatershed(const std::vector<Eigen::ArrayXXd>& images,
                                                             const testing::TempDir& dir) {
  if (!std::filesystem::exists("/usr/bin/python3")) return std::nullopt;
  using RowMajorD = Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using RowMajorI = Eigen::Array<std::int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::string command = "/usr/bin/python3 " DF3D_SOURCE_DIR "/tests/embed/skimage_watershed.py";
  for (std::size_t i = 0; i < images.size(); ++i) {
    const RowMajorD image = images[i];
    const std::filesystem::path path = dir / fmt::format("image{}.npy", i);
    WriteNpy<double>(path, {static_cast<std::size_t>(image.rows()), static_cast<std::size_t>(image.cols())},
                     image.data());
    command += fmt::format(" {} {}", path.string(), (dir / fmt::format("labels{}.npy", i)).string());
  }
  const int status = std::system(command.c_str());
  if (WIFEXITED(status) && WEXITSTATUS(status) == kSkip) return std::nullopt;
  if (status != 0) ADD_FAILURE() << "failed (status " << status << "): " << command;
  std::vector<Eigen::ArrayXXi> labels;
  for (std::size_t i = 0; i < images.size() && status == 0; ++i) {
    const NpyArray array = ReadNpy(dir / fmt::format("labels{}.npy", i));
    const std::vector<std::size_t> shape = {static_cast<std::size_t>(images[i].rows()),
                                            static_cast<std::size_t>(images[i].cols())};
    EXPECT_EQ(array.shape, shape);
    if (array.shape != shape) break;
    labels.emplace_back(
        Eigen::Map<const RowMajorI>(array.data<std::int32_t>(), images[i].rows(), images[i].cols()));
  }
  return labels;
}

TEST(Watershed, AgreesWithSkimagePixelForPixel) {
  std::vector<Eigen::ArrayXXd> images;
  std::vector<std::string> names;
  // Negated densities: exact 0 plateaus far from the points, near-ties in the tails.
  images.push_back(-Density(ClusteredPoints(300, 5, 11), 200, 3.0));
  images.push_back(-Density(ClusteredPoints(2000, 12, 12), 200, 4.0));
  images.push_back(-Density(ClusteredPoints(60, 8, 13), 200, 2.0));
  images.push_back(-Density(ClusteredPoints(10000, 30, 14), 1000, 10.0));
  names = {"density 200 a", "density 200 b", "density 200 c", "density 1000"};
  // Small integers: plateaus and ties everywhere, so that the heap's tie order shows.
  std::mt19937_64 rng(15);
  std::uniform_int_distribution<int> level(0, 3);
  Eigen::ArrayXXd ties(120, 150);
  for (int r = 0; r < 120; ++r) {
    for (int c = 0; c < 150; ++c) ties(r, c) = level(rng);
  }
  images.push_back(ties);
  names.push_back("integer ties");
  // Thin images, and values whose 1 - v rounds to the same double (skimage's local_minima).
  images.push_back(ties.topRows(1));
  images.push_back(ties.leftCols(1));
  names.push_back("one row");
  names.push_back("one column");
  Eigen::ArrayXXd tiny = ties.topLeftCorner(30, 40) * 1e-17;
  images.push_back(tiny);
  names.push_back("ties below 1 - v's resolution");

  testing::TempDir dir;
  const auto reference = SkimageWatershed(images, dir);
  if (!reference) GTEST_SKIP() << "/usr/bin/python3 with skimage (Debian's python3-skimage) not installed";
  const std::vector<Eigen::ArrayXXi>& expected = *reference;
  ASSERT_EQ(expected.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const Eigen::ArrayXXi labels = Watershed(images[i]);
    const Eigen::Index differ = (labels != expected[i]).count();
    EXPECT_EQ(differ, 0) << names[i] << ": " << differ << " of " << labels.size() << " pixels differ";
    EXPECT_EQ(labels.maxCoeff(), expected[i].maxCoeff()) << names[i];
  }
}

}  // namespace
}  // namespace df3d
