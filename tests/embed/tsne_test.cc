// t-SNE on KL affinities: the interpolated kernel sums against direct sums, the perplexity
// calibration, and embeddings that keep clusters apart with a KL close to the exact one.
#include "df3d/embed/tsne.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <tuple>

#include "cross_products.h"
#include "df3d/embed/affinities.h"
#include "df3d/embed/reembed.h"
#include "df3d/util/error.h"
#include "kernel_sums.h"

namespace df3d {
namespace {

// `clusters` groups of spectra of `dims` values, each group a noisy copy of its own random
// distribution; row i belongs to cluster i % clusters.
Spectra ClusteredSpectra(int n, int dims, int clusters, double noise, std::uint64_t seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Eigen::VectorXd> centres(clusters);
  for (auto& c : centres) {
    c = Eigen::VectorXd::NullaryExpr(dims, [&] { return std::pow(uniform(random), 4.0); });
  }
  Spectra s(n, dims);
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < dims; ++d) {
      s(i, d) = static_cast<float>(centres[i % clusters](d) * (1.0 + noise * (uniform(random) - 0.5)) + 1e-3);
    }
  }
  NormaliseRows(s);
  return s;
}

// Relative errors of the interpolated sums against direct ones, over every 7th point of a
// Gaussian cloud of `sd` units.
struct SumErrors {
  double s0_median, s0_max, force_rms, z;
};
SumErrors InterpolationErrors(double sd, const InterpolationOptions& options = {}) {
  std::mt19937_64 random(3);
  std::normal_distribution<double> normal(0.0, sd);
  Points2 y(3000, 2);
  for (Eigen::Index i = 0; i < y.size(); ++i) y.data()[i] = normal(random);
  const KernelSums sums(y, options, 2);
  const Sums4 s = sums.AtSources();
  const Eigen::Vector2d c = sums.centre();
  std::vector<double> s0;
  double force_error = 0, force_norm = 0, z = 0, z_direct = 0;
  for (int i = 0; i < 3000; i += 7) {
    Eigen::Vector4d direct = Eigen::Vector4d::Zero();
    for (int j = 0; j < 3000; ++j) {
      const Eigen::Vector2d b = y.row(j).transpose() - c;
      const double k = 1.0 / (1.0 + (y.row(i) - y.row(j)).squaredNorm());
      direct += k * k * Eigen::Vector4d(1.0, b.x(), b.y(), b.squaredNorm());
      if (j != i) z_direct += k;
    }
    s0.push_back(std::abs(s(i, 0) - direct(0)) / direct(0));
    const Eigen::Vector2d u = y.row(i).transpose() - c;
    const Eigen::Vector2d force = u * s(i, 0) - s.row(i).segment<2>(1).transpose();
    force_error += (force - (u * direct(0) - direct.segment<2>(1))).squaredNorm();
    force_norm += (u * direct(0) - direct.segment<2>(1)).squaredNorm();
    z += (1 + u.squaredNorm()) * s(i, 0) - 2 * u.dot(s.row(i).segment<2>(1).transpose()) + s(i, 3) - 1.0;
  }
  std::sort(s0.begin(), s0.end());
  return {s0[s0.size() / 2], s0.back(), std::sqrt(force_error / force_norm),
          std::abs(z - z_direct) / z_direct};
}

// Each row's k nearest other rows by KL divergence.
Neighbours SelfNeighbours(const Spectra& s, int k) {
  NeighbourOptions options;
  options.k = k;
  options.exclude_self = true;
  return KlNeighbours(s, s, options);
}

// t-SNE's joint P of `s` over k neighbours at `perplexity`.
SparseAffinities JointP(const Spectra& s, int k, double perplexity) {
  const Neighbours nn = SelfNeighbours(s, k);
  return JointAffinities(nn, ConditionalAffinities(nn, perplexity));
}

TEST(KernelSums, InterpolationMatchesDirectSums) {
  // The grid alone, as FIt-SNE has it (boxes of at most 1 unit, at least 50, no near field).
  InterpolationOptions grid_only;
  grid_only.box_width = 1.0;
  grid_only.min_boxes = 50;
  grid_only.near_boxes = 0.0;
  // A compact cloud (boxes of 0.4 units): close to exact.
  const SumErrors compact = InterpolationErrors(3.0, grid_only);
  EXPECT_LT(compact.s0_max, 0.01);
  EXPECT_LT(compact.force_rms, 0.002);
  EXPECT_LT(compact.z, 1e-4);
  // A spread one (boxes of 1 unit): isolated points' own kernel is the worst.
  const SumErrors spread = InterpolationErrors(15.0, grid_only);
  EXPECT_LT(spread.s0_median, 0.03);
  EXPECT_LT(spread.force_rms, 0.06);
  EXPECT_LT(spread.z, 0.01);
  // The defaults: boxes up to 3 units wide, the kernel's peak within 2 boxes summed exactly.
  // Coarser, and yet within 0.5 % everywhere.
  for (const auto& [sd, grid] : {std::pair{3.0, compact}, {15.0, spread}}) {
    const SumErrors split = InterpolationErrors(sd);
    EXPECT_LT(split.s0_max, 0.005) << sd;
    EXPECT_LT(split.s0_max, grid.s0_max) << sd;
    EXPECT_LT(split.force_rms, 0.005) << sd;
    EXPECT_LT(split.z, 5e-4) << sd;
  }
}

TEST(KernelSums, OffGridQueriesAreSummedDirectly) {
  Points2 y(3, 2);
  y << 0.0, 0.0, 1.0, 0.0, 0.0, 2.0;
  const KernelSums sums(y, {}, 1);
  EXPECT_FALSE(sums.Inside(40.0, -7.0));
  const Eigen::Vector4d at = sums.At(40.0, -7.0);
  double s0 = 0.0;
  for (int j = 0; j < 3; ++j)
    s0 += std::pow(1.0 + (Eigen::Vector2d(40.0, -7.0) - y.row(j).transpose()).squaredNorm(), -2.0);
  EXPECT_NEAR(at(0), s0, 1e-12 * s0);
}

TEST(CrossProducts, MatchNaiveProductsAtEverySizeTheKernelSplits) {
  // 3 x 4 tiles, part-filled tiles of queries and of references, a chunk boundary (64
  // references) and values padded to a multiple of 8 all occur.
  std::mt19937_64 random(5);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  for (const auto& [queries, references, dims] :
       {std::tuple{7, 70, 19}, {3, 4, 8}, {1, 1, 3}, {9, 131, 850}}) {
    Spectra a(queries + 2, dims), b(references, dims);
    for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = uniform(random);
    for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = uniform(random);
    std::vector<float> out(static_cast<std::size_t>(queries * references), std::nanf(""));
    PackedRows packed_a(kQueryTile), packed_b(kReferenceTile);
    packed_a.Pack(a, 1, queries);
    packed_b.Pack(b, 0, references);
    CrossProducts(packed_a, packed_b, out.data());
    for (int q = 0; q < queries; ++q) {
      for (int r = 0; r < references; ++r) {
        double direct = 0.0;
        for (int d = 0; d < dims; ++d) direct += double{a(q + 1, d)} * double{b(r, d)};
        ASSERT_NEAR(out[static_cast<std::size_t>(q * references + r)], direct, 1e-5 * std::sqrt(dims))
            << queries << " x " << references << " x " << dims << ": query " << q << ", reference " << r;
      }
    }
  }
}

TEST(KlNeighbours, MatchesDirectDivergencesInBits) {
  const Spectra s = ClusteredSpectra(300, 40, 3, 0.5, 5);
  const Neighbours nn = SelfNeighbours(s, 10);
  ASSERT_EQ(nn.index.rows(), 300);
  ASSERT_EQ(nn.index.cols(), 10);
  for (int i = 0; i < 300; i += 29) {
    std::vector<std::pair<double, int>> all;
    for (int j = 0; j < 300; ++j) {
      if (j == i) continue;
      double kl = 0.0;
      for (int d = 0; d < 40; ++d) kl += s(i, d) * std::log2(double{s(i, d)} / double{s(j, d)});
      all.emplace_back(kl, j);
    }
    std::sort(all.begin(), all.end());
    for (int n = 0; n < 10; ++n) {
      EXPECT_NEAR(nn.distance(i, n), all[n].first, 1e-4 + 1e-4 * all[n].first);
      EXPECT_NE(nn.index(i, n), i);
    }
    EXPECT_EQ(nn.index(i, 0), all[0].second);
  }
}

TEST(KlNeighbours, TiesGoToEarlierReferencesAndNeverToTheQueryItself) {
  // 203 rows, copies of 5 spectra (row j is spectrum j % 5): each query's nearest are the other
  // copies of its own, all at the same distance, so the 10 kept must be the 10 earliest of them.
  // 203 = 12 chunks of 16 and a tail of 11, so the self row falls in chunks and in the tail.
  const Spectra prototypes = ClusteredSpectra(5, 40, 5, 0.5, 9);
  Spectra s(203, 40);
  for (int i = 0; i < 203; ++i) s.row(i) = prototypes.row(i % 5);
  const Neighbours nn = SelfNeighbours(s, 10);
  for (int i = 0; i < 203; ++i) {
    std::vector<int> expected;
    for (int j = i % 5; static_cast<int>(expected.size()) < 10; j += 5) {
      if (j != i) expected.push_back(j);
    }
    for (int n = 0; n < 10; ++n) {
      ASSERT_EQ(nn.index(i, n), expected[n]) << "query " << i << ", neighbour " << n;
      ASSERT_NEAR(nn.distance(i, n), 0.0, 1e-5);
    }
  }
}

TEST(Affinities, PerplexityIsReachedAndJointIsSymmetric) {
  const Spectra s = ClusteredSpectra(400, 30, 4, 0.8, 7);
  const Neighbours nn = SelfNeighbours(s, 45);
  const auto conditional = ConditionalAffinities(nn, 15.0);
  for (Eigen::Index i = 0; i < conditional.rows(); ++i) {
    const Eigen::ArrayXd p = conditional.row(i).transpose().array();
    EXPECT_NEAR(p.sum(), 1.0, 1e-9);
    const double entropy = -(p * (p.max(1e-300)).log()).sum();
    EXPECT_NEAR(std::exp(entropy), 15.0, 1e-2) << "row " << i;
  }
  const SparseAffinities p = JointAffinities(nn, conditional);
  double total = 0.0;
  for (int i = 0; i < p.n; ++i) {
    for (std::int64_t e = p.row_start[i]; e < p.row_start[i + 1]; ++e) {
      total += p.value[e];
      const int j = p.col[e];
      const auto begin = p.col.begin() + p.row_start[j], end = p.col.begin() + p.row_start[j + 1];
      const auto it = std::lower_bound(begin, end, i);
      ASSERT_TRUE(it != end && *it == i);
      EXPECT_DOUBLE_EQ(p.value[it - p.col.begin()], p.value[e]);
    }
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
  EXPECT_THROW(ConditionalAffinities(nn, 0.0), InputError);
}

TEST(Tsne, SeparatesClustersWithKlCloseToExact) {
  const int n = 1000, clusters = 5;
  const Spectra s = ClusteredSpectra(n, 60, clusters, 0.6, 11);
  const SparseAffinities p = JointP(s, 90, 30.0);
  TsneOptions tsne;
  tsne.iterations = 400;
  TsneReport report;
  const Embedding y = RunTsne(p, tsne, {}, &report);
  ASSERT_TRUE(y.allFinite());
  EXPECT_EQ(report.iterations, 400);
  // Each point's 10 nearest neighbours in the embedding belong to its own cluster.
  int same = 0, total = 0;
  for (int i = 0; i < n; i += 7) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j) {
      if (j != i) d.emplace_back((y.row(i) - y.row(j)).squaredNorm(), j);
    }
    std::partial_sort(d.begin(), d.begin() + 10, d.end());
    for (int m = 0; m < 10; ++m, ++total) same += d[m].second % clusters == i % clusters;
  }
  EXPECT_GT(static_cast<double>(same) / total, 0.98);
  const double exact = ExactKlDivergence(p, y);
  EXPECT_NEAR(report.kl_divergence, exact, 0.01 * exact);
  EXPECT_LT(exact, 2.0);
}

TEST(Tsne, IsDeterministicForASeed) {
  const Spectra s = ClusteredSpectra(200, 20, 2, 0.5, 13);
  const SparseAffinities p = JointP(s, 30, 10.0);
  TsneOptions tsne;
  tsne.iterations = 200;
  tsne.min_boxes = 20;  // a small grid for a small test
  tsne.threads = 1;
  const Embedding a = RunTsne(p, tsne);
  tsne.threads = 2;
  const Embedding b = RunTsne(p, tsne);
  EXPECT_EQ(a, b);
  EXPECT_THROW(RunTsne(SparseAffinities{1, {0, 0}, {}, {}}, tsne), InputError);
}

TEST(Reembedder, PlacesNewFramesAmongTheirOwnCluster) {
  const int clusters = 4;
  const Spectra all = ClusteredSpectra(1400, 50, clusters, 0.6, 17);
  const Spectra training = all.topRows(1000), held_out = all.bottomRows(400);
  TsneOptions tsne;
  tsne.iterations = 400;
  const Embedding map = RunTsne(JointP(training, 90, 30.0), tsne);
  ReembedOptions reembed;
  reembed.perplexity = 30.0;
  reembed.neighbours = 90;
  const Reembedder reembedder(training, map, reembed);
  const Embedding placed = reembedder.Place(held_out);
  ASSERT_EQ(placed.rows(), 400);
  ASSERT_TRUE(placed.allFinite());
  int right = 0;
  for (int i = 0; i < 400; ++i) {
    Eigen::Index nearest;
    (map.rowwise() - placed.row(i)).rowwise().squaredNorm().minCoeff(&nearest);
    right += nearest % clusters == (1000 + i) % clusters;
  }
  EXPECT_GE(right, 390);
  // A training frame placed again lands near where t-SNE put it, relative to the map's size.
  const Embedding again = reembedder.Place(training.topRows(100));
  const double extent = (map.colwise().maxCoeff() - map.colwise().minCoeff()).maxCoeff();
  std::vector<double> moved;
  for (int i = 0; i < 100; ++i) moved.push_back((again.row(i) - map.row(i)).norm());
  std::sort(moved.begin(), moved.end());
  EXPECT_LT(moved[50], 0.05 * extent);
}

}  // namespace
}  // namespace df3d
